/* Downloads: the data of every panel shown, read back from the charts, as CSV or JSON. */
import { readState } from "./controls.js";
import { PANELS } from "./panels.js";
import { $ } from "./util.js";

/** The series drawn in every visible panel, read back from the charts themselves. */
export function shownData() {
  const s = readState();
  const panels = [];
  for (const panel of PANELS) {
    const gd = $(panel.id);
    if (!s[panel.section] || !gd.data || gd.closest("[hidden]")) continue;
    const L = gd.layout;
    const text = (t) => (typeof t === "string" ? t : t?.text ?? "").replace(/<[^>]+>/g, "");
    // Traces without hover are drawing aids (the selected-mass lines, legend and colour bar stand-ins).
    const series = gd.data.filter((t) => t.x && t.y && t.hoverinfo !== "skip").map((t) => {
      const xa = L[`xaxis${(t.xaxis ?? "x").slice(1)}`] ?? L.xaxis;
      const ya = L[`yaxis${(t.yaxis ?? "y").slice(1)}`] ?? L.yaxis;
      return { name: text(t.name), x_label: text(xa?.title), y_label: text(ya?.title), x: Array.from(t.x), y: Array.from(t.y) };
    });
    panels.push({ id: panel.id, title: text(L.title), series });
  }
  return { state: s, url: location.href, panels };
}

export function toCsv(shown) {
  const q = (v) => (/[",\n]/.test(String(v)) ? `"${String(v).replace(/"/g, '""')}"` : String(v));
  const lines = ["panel,series,x_label,x,y_label,y"];
  for (const p of shown.panels) {
    for (const t of p.series) {
      t.x.forEach((x, i) => lines.push([p.id, t.name, t.x_label, x ?? "", t.y_label, t.y[i] ?? ""].map(q).join(",")));
    }
  }
  return `${lines.join("\n")}\n`;
}

export function download(format) {
  const shown = shownData();
  const body = format === "csv" ? toCsv(shown) : JSON.stringify(shown, null, 1);
  const blob = new Blob([body], { type: format === "csv" ? "text/csv" : "application/json" });
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = `bsb-explorer.${format}`;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

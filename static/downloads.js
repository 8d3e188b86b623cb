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
    // A subplot's name is its annotation (Figs. 6 and 8: the step length), so series of the same
    // name in two subplots stay apart.
    const subplot = (t) => {
      const note = (L.annotations ?? []).find((a) => a.xref === `${t.xaxis ?? "x"} domain`);
      return note && L.xaxis2 ? ` · ${text(note.text)}` : "";
    };
    // Traces without hover are drawing aids (the selected-mass lines, legend and colour bar stand-ins).
    const series = gd.data.filter((t) => t.x && t.y && t.hoverinfo !== "skip").flatMap((t) => {
      const xa = L[`xaxis${(t.xaxis ?? "x").slice(1)}`] ?? L.xaxis;
      const ya = L[`yaxis${(t.yaxis ?? "y").slice(1)}`] ?? L.yaxis;
      if (t.type === "bar") return bandRows(t, text);
      // A subplot beside the first shares its y title; the bands' rows are conditions on a category axis.
      const yLabel = text(ya?.title) || (ya?.type === "category" ? "condition" : text(L.yaxis?.title));
      return [{ name: text(t.name) + subplot(t), x_label: text(xa?.title), y_label: yLabel, x: Array.from(t.x), y: Array.from(t.y) }];
    });
    panels.push({ id: panel.id, title: text(L.title), series });
  }
  return { state: s, url: location.href, panels };
}

/** A band chart's bars (horizontal, from `base` over `x`) as one series per row: each run of one limit
 * from its start mass to its end mass. */
function bandRows(t, text) {
  const rows = new Map();
  t.y.forEach((row, i) => {
    if (!rows.has(row)) rows.set(row, { name: `${text(t.name)} · ${text(row)}`, x_label: "object mass from (kg)",
      y_label: "object mass to (kg)", x: [], y: [] });
    rows.get(row).x.push(t.base[i]);
    rows.get(row).y.push(t.base[i] + t.x[i]);
  });
  return [...rows.values()];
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
  a.download = `bsb-explorer_${fileName("page", shown.state).replace(/^bsb-explorer_page_/, "")}.${format}`;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

/** What a file exported from panel `id` is called: the panel and the condition it shows. */
export function fileName(id, s = readState()) {
  const panel = PANELS.find((p) => p.id === id);
  const f = (x, n = 2) => Number(x).toFixed(n);
  const mass = s.op3_mass ?? s.mass;
  const cond = {
    show_reduced: `reduced_tau${f(s.torque_scale)}_bos${f(s.bos_scale)}_m${f(s.mass)}kg_${s.direction}`,
    show_op3: `op3_m${f(mass, 1)}kg_hip${f(s.hip_height, 4)}_sl${f(s.step_length, 4)}_${s.direction}`,
    show_lifting: "lifting_0.6kg",
  }[panel?.section] ?? `reduced_tau${f(s.torque_scale)}_bos${f(s.bos_scale)}_m${f(s.mass)}kg_${s.direction}`;
  return `bsb-explorer_${id}_${cond}`;
}

/** Download one panel as a PNG (at twice its size on screen) or an SVG, named after its condition. */
export function exportImage(gd, format) {
  return Plotly.downloadImage(gd, { format, filename: fileName(gd.id), scale: format === "png" ? 2 : 1,
    width: gd._fullLayout.width, height: gd._fullLayout.height });
}

let config = null;
/** The plotly config of panel charts: PNG and SVG buttons named after the condition replace plotly's
 * own image button (whose file is always newplot.png). One object for every draw: Plotly.react
 * replots a chart from scratch when its config changes. */
export const exportConfig = () => (config ??= {
  modeBarButtonsToRemove: ["select2d", "lasso2d", "autoScale2d", "toImage"],
  modeBarButtonsToAdd: ["png", "svg"].map((format) => ({
    name: `download_${format}`, title: `Download this chart as ${format.toUpperCase()}`,
    icon: format === "png" ? Plotly.Icons.camera : Plotly.Icons.disk, click: (gd) => exportImage(gd, format),
  })),
});

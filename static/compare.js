/* Compare: a pinned condition drawn beside the current one. Pinning keeps the inputs of the moment;
 * every panel then also draws what stands for the pinned condition in it (its selected curve, point,
 * motion, basin), dashed in one colour, and the 3D view plays the pinned motion in a second frame. */
import { $, fmt } from "./util.js";

export const PIN_COLOR = "#bf3989";
export const pin = { state: null }; // the pinned inputs (readState), or null

export const pinLabel = (s) => `τ ${fmt(s.torque_scale)}·τref, BoS ${fmt(s.bos_scale)}·BoSref, ${fmt(s.mass)} kg`
  + `${s.op3_mass != null && s.op3_mass !== s.mass ? ` (OP3 ${fmt(s.op3_mass, 1)} kg)` : ""}, ${s.direction}`;

/** A trace of the pinned condition's figure restyled as the pinned one: dashed, in PIN_COLOR. */
function asPinned(t, first) {
  const name = (t.name ?? "").replace(/^selected:\s*/, "").replace(/\s*\(selected\)$/, "");
  const out = { ...t, name: `pinned: ${name}`, legendgroup: "pinned", showlegend: first,
    opacity: 1, line: { ...(t.line ?? {}), color: PIN_COLOR, dash: "dash", width: Math.max(t.line?.width ?? 1.5, 2) } };
  if (t.marker) out.marker = { ...t.marker, color: PIN_COLOR, line: { color: PIN_COLOR, width: 2 }, symbol: "diamond-open" };
  if (t.fill) out.fillcolor = "rgba(0,0,0,0)";
  if (t.hovertemplate) out.hovertemplate = `pinned · ${t.hovertemplate}`;
  return out;
}

/** `fig` with the pinned figure's condition traces inserted before its marks (so that a slider move
 * still only moves the marks). `pinnedFig` is the same panel built from the pinned data. */
export function withPinned(fig, pinnedFig) {
  const own = pinnedFig.pinned ?? pinnedFig.data.slice(pinnedFig.data.length - (pinnedFig.marks ?? 0));
  if (!own.length) return fig;
  const first = fig.data.length - (fig.marks ?? 0);
  const named = own.findIndex((t) => t.hoverinfo !== "skip"); // one legend entry names them all
  const traces = own.map((t, i) => asPinned(t, i === named));
  return { ...fig, data: [...fig.data.slice(0, first), ...traces, ...fig.data.slice(first)] };
}

/** Pin the inputs `s`, or unpin with null; the button and the note say which. */
export function setPin(s) {
  pin.state = s;
  $("compare").setAttribute("aria-pressed", String(Boolean(s)));
  $("compare").textContent = s ? "Unpin" : "Pin to compare";
  $("compare_state").hidden = !s;
  if (s) $("compare_state").innerHTML = `<i class="pin-swatch"></i>Pinned (dashed): ${pinLabel(s)}. Move the sliders to compare; the 3D view plays both.`;
}

/* Building blocks of the figures: colours, layout and axes, marks, and the BSB-vs-mass chart. */
import { fmt } from "./util.js";

/* Categorical colours from the Okabe-Ito set (told apart with the common colour-vision deficiencies);
 * the limits keep one colour each on every chart. */
export const COLORS = {
  cop: "#0072b2", both: "#cc79a7", torque: "#d55e00", speed: "#e69f00", other: "#8c959f", infeasible: "#e6e8eb",
  lipm: "#222", copMargin: "#8c564b", selected: "#111", basin0: "#0072b2", basin: "#d55e00", limit: "#8c959f",
  simBalanced: "#009e73", simOther: "#000000",
};
/** Colours for a few unordered series (joints, step lengths). */
export const SERIES = ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000"];
export const ACTIVE_LABEL = {
  cop: "CoP bound", both: "CoP + torque", torque: "torque limit", speed: "joint speed limit", other: "other limit",
  infeasible: "infeasible",
};

/* A viridis-like ramp that stops short of viridis' pale yellow, which is unreadable on white. */
const RAMP = [[0, [68, 1, 84]], [0.28, [59, 82, 139]], [0.56, [33, 145, 140]], [0.83, [94, 201, 98]], [1, [181, 222, 43]]];
export const RAMP_SCALE = RAMP.map(([t, c]) => [t, `rgb(${c.join(",")})`]);

/** The ramp's colour at t in [0, 1]. */
function ramp(t) {
  const x = Math.min(Math.max(t, 0), 1);
  const i = Math.max(RAMP.findIndex(([s]) => s >= x), 1);
  const [[s0, c0], [s1, c1]] = [RAMP[i - 1], RAMP[i]];
  const f = (x - s0) / (s1 - s0);
  return `rgb(${c0.map((v, k) => Math.round(v + f * (c1[k] - v))).join(",")})`;
}
/** Colours for the members of a family ordered by a parameter value, evenly spaced along the ramp
 * by rank: by value, 0.2 and 0.3 tau_ref of the family 0.2 to 2 got nearly the same purple. */
export const rampOf = (values) => {
  const sorted = [...new Set(values)].sort((a, b) => a - b);
  return (v) => ramp(sorted.length > 1 ? sorted.indexOf(v) / (sorted.length - 1) : 0.4);
};

export const BASE_LAYOUT = {
  font: { family: "Inter, system-ui, -apple-system, Segoe UI, sans-serif", size: 12, color: "#24292f" },
  // Margins that already hold the tick labels, axis titles and legends: automargin stays as a safety
  // net, but where it has to grow a margin it draws the whole chart a second time.
  margin: { l: 68, r: 14, t: 44, b: 54 },
  paper_bgcolor: "#fff",
  plot_bgcolor: "#fff",
  hovermode: "closest",
  hoverlabel: { font: { size: 12 } },
  legend: { font: { size: 11 }, bgcolor: "rgba(255,255,255,0.85)", bordercolor: "#e1e4e8", borderwidth: 1 },
  title: { x: 0.01, xanchor: "left", font: { size: 14 } },
};
// Tick labels may overflow the chart's div ("allow"): automargin keeps them inside anyway, and the
// default check measures every label, a forced layout each, which took a fifth of the first render.
const AXIS = { gridcolor: "#eef0f3", zerolinecolor: "#c9ced6", linecolor: "#c9ced6", ticks: "outside", automargin: true,
  ticklabeloverflow: "allow" };
export const axis = (title, extra = {}) => ({ ...AXIS, title: { text: title, standoff: 6 }, ...extra });
/** A horizontal legend under the x axis title, so it never hides the curves. */
export const LEGEND_BELOW = { ...BASE_LAYOUT.legend, orientation: "h", x: 0, xanchor: "left", y: -0.2, yanchor: "top", borderwidth: 0,
  entrywidth: 0.25, entrywidthmode: "fraction" };
/** The same for entries of long names, each as wide as its text. */
export const LEGEND_BELOW_WIDE = { ...LEGEND_BELOW, entrywidth: 0, entrywidthmode: "pixels" };

export function layout(title, extra = {}) {
  return { ...BASE_LAYOUT, title: { ...BASE_LAYOUT.title, text: title }, ...extra };
}

/** A vertical marker line at x across the plot (paper coordinates in y). */
export const vline = (x, color = COLORS.selected, dash = "dot", xref = "x") => ({
  type: "line", xref, yref: "paper", x0: x, x1: x, y0: 0, y1: 1, line: { color, width: 1.2, dash },
});

/* Marks: what follows the selection within unchanged data (the selected point, the selected mass, the
 * selected curve). They are the last `marks` traces of a figure, so that a slider move only moves them
 * (moveMarks): plotly replots a whole chart for any edit of a shape, and a chart takes 20-60 ms to
 * replot. Plotly.animate clears what it is given no trace of: whole subplots, and traces of other
 * types than those given. So a chart with several subplots has a mark in each, and moveMarks hands
 * over the traces that are not scatter traces. */

/** [min, max] of values, or nulls (nothing drawn) when there are none. */
export function extent(values) {
  const v = values.filter((x) => x !== null && x !== undefined && Number.isFinite(x));
  return v.length ? [Math.min(...v), Math.max(...v)] : [null, null];
}

/** The selected mass as a dotted line over the plotted values of one y axis; spanning the data, not
 * the axis, it leaves the axis range as it is. No hover: a drawing aid, not data (see shownData). */
export const massLine = (x, [y0, y1], yaxis = "y") => ({
  type: "scatter", mode: "lines", x: [x, x], y: [y0, y1], yaxis, showlegend: false, hoverinfo: "skip",
  line: { color: COLORS.selected, width: 1.2, dash: "dot" },
});

export function emptyFigure(title, message) {
  return {
    data: [],
    layout: layout(title, {
      xaxis: { visible: false }, yaxis: { visible: false },
      annotations: [{ text: message, showarrow: false, xref: "paper", yref: "paper", x: 0.5, y: 0.5, font: { color: "#6a737d" } }],
    }),
  };
}

/** Which limit binds at the onset (t = 0) of a point, in the terms of the paper's Table I. */
export function classify(p) {
  if (!p.success || p.velocity === null) return "infeasible";
  const cop = p.active?.cop;
  const torque = p.active?.torque_t0;
  if (cop && torque) return "both";
  if (cop) return "cop";
  if (torque) return "torque";
  return p.active?.velocity_limit ? "speed" : "other";
}

export const bsbAxisTitle = (dir) => (dir === "forward" ? "BSB: max CoM X velocity (m/s)" : "BSB: min CoM X velocity (m/s)");
// The axis pads its range for markers (rangemode "tozero" would cut a marker at 0 kg in half).
export const massAxis = () => axis("object mass m<sub>object</sub> (kg)");

/** A chart of the BSB against the object mass; its last trace is a selection mark (a caller with more
 * marks says how many). */
export function bsbVsMass(title, traces, direction, extra) {
  return { data: traces, marks: 1, layout: layout(title, { xaxis: massAxis(), yaxis: axis(bsbAxisTitle(direction)), ...extra }) };
}
export const scaleLabel = (c) => `τ<sub>UB</sub> ${fmt(c.ts)}·τ<sub>ref</sub>, BoS ${fmt(c.bs)}·BoS<sub>ref</sub>`;

/** A figure for a projector: large type, black ink, darker grid, thicker lines and bigger markers. */
export function projectorTheme(fig) {
  const L = fig.layout;
  const ink = (f, size) => ({ ...(f ?? {}), size, color: "#000" });
  // Titles over two lines (the large type no longer fits one) and legend entries as wide as their text.
  const layoutOut = { ...L, font: ink(L.font, 16),
    title: { ...L.title, text: L.title?.text?.replace(" · ", "<br>"), font: ink(L.title?.font, 18) },
    margin: { ...BASE_LAYOUT.margin, ...L.margin } };
  layoutOut.margin = { ...layoutOut.margin, l: layoutOut.margin.l + 14, b: layoutOut.margin.b + 30, t: layoutOut.margin.t + 26 };
  if (L.legend) layoutOut.legend = { ...L.legend, font: ink(L.legend.font, 14), ...(L.legend.orientation === "h" ? { entrywidth: 0, entrywidthmode: "pixels" } : {}) };
  if (L.annotations) layoutOut.annotations = L.annotations.map((a) => ({ ...a, font: ink(a.font, Math.max(a.font?.size ?? 12, 14)) }));
  for (const k of Object.keys(L).filter((k) => /^[xy]axis\d*$/.test(k))) {
    layoutOut[k] = { ...L[k], gridcolor: "#b9bec6", linecolor: "#000", zerolinecolor: "#6e7781", tickfont: ink(L[k].tickfont, 14) };
    if (L[k].title) layoutOut[k].title = { ...L[k].title, font: ink(L[k].title.font, 16) };
  }
  const data = fig.data.map((t) => {
    const out = { ...t };
    if (t.line) out.line = { ...t.line, width: Math.max(2.4, 1.6 * (t.line.width ?? 1.6)) };
    if (t.marker && t.type !== "bar" && typeof t.marker.size === "number") out.marker = { ...t.marker, size: t.marker.size * 1.3 };
    if (t.opacity) out.opacity = Math.max(t.opacity, 0.9);
    return out;
  });
  return { ...fig, data, layout: layoutOut };
}

/** Highlight the line trace under the pointer (drawn twice as wide) so that a click's curve is seen
 * before the click; the width goes back when the pointer leaves it or the chart is redrawn. */
export function highlightOnHover(gd) {
  let lit = null; // {i, trace, width} of the highlighted trace
  const restore = () => {
    if (lit && gd.data[lit.i] === lit.trace) Plotly.restyle(gd, { "line.width": lit.width }, [lit.i]);
    lit = null;
  };
  gd.on("plotly_hover", (ev) => {
    const p = ev.points?.[0];
    if (!p || !String(p.data.mode ?? "").includes("lines") || p.data.type !== "scatter" || p.data.fill === "toself") return;
    if (lit?.i === p.curveNumber && gd.data[lit.i] === lit.trace) return;
    restore();
    const trace = gd.data[p.curveNumber];
    lit = { i: p.curveNumber, trace, width: trace.line?.width ?? 2 };
    Plotly.restyle(gd, { "line.width": lit.width * 2 + 1.5 }, [lit.i]);
  });
  gd.on("plotly_unhover", restore);
}

/** A figure for a phone's width: its title over two lines, legends under the axes with entries as wide
 * as their text (fixed-width entries overlapped), smaller type. */
export function narrowLayout(fig) {
  const L = fig.layout;
  const title = L.title?.text ? { ...L.title, text: L.title.text.replace(" · ", "<br>"), font: { ...L.title.font, size: 13 } } : L.title;
  const margin = { ...BASE_LAYOUT.margin, ...L.margin };
  margin.t += title?.text?.includes("<br>") ? 16 : 0;
  let legend = L.legend;
  if (legend && legend.x > 1) {
    legend = { ...LEGEND_BELOW_WIDE, y: -0.2 };
    margin.r = 14;
    margin.b = Math.max(margin.b ?? 54, 150);
  } else if (legend?.orientation === "h") legend = { ...legend, entrywidth: 0, entrywidthmode: "pixels" };
  const out = { ...L, title, margin, font: { ...L.font, size: 11 } };
  if (legend) out.legend = legend;
  return { ...fig, layout: out };
}

/** MuJoCo's verdict on each push of k x BSB of stored validation rows (issue 14), at (xOf(row), k x the
 * row's BSB): a circle where the simulated robot balanced, a triangle where it did not (tipped, slipped
 * or fell: the hover says which). `axes` names the
 * subplot; the legend entries come once (`showlegend`), and not at all where no row has a push. */
export function simulatedPushes(rows, xOf, axes = {}, showlegend = true) {
  const sets = { balanced: { x: [], y: [], text: [] }, other: { x: [], y: [], text: [] } };
  for (const r of rows) {
    const x = xOf(r);
    if (x === null || x === undefined || r.bsb_velocity === null) continue;
    for (const p of r.pushes) {
      const set = p.balanced ? sets.balanced : sets.other;
      set.x.push(x);
      set.y.push(p.k * r.bsb_velocity);
      set.text.push(`${fmt(p.k, 3)} × BSB: ${p.outcome}`);
    }
  }
  return [["balanced", "sim. balanced", "circle-open", COLORS.simBalanced],
    ["other", "sim. failed", "triangle-down-open", COLORS.simOther]]
    .filter(([key]) => sets[key].x.length)
    .map(([key, name, symbol, color]) => ({
      type: "scatter", mode: "markers", name, legendgroup: name, showlegend, ...axes, ...sets[key],
      marker: { symbol, size: 7, color, line: { color, width: 1.5 } }, cliponaxis: false,
      hovertemplate: "%{text}<br>push %{y:.3f} m/s<extra>MuJoCo, ideal servos</extra>",
    }));
}

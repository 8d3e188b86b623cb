/* Drawing the registered panels with plotly: a rebuilt figure is compared with the drawn one, and only
 * what changed is drawn (moved marks, a new title, or a full Plotly.react); plots out of sight wait. */
import { data } from "./data.js";
import { PANELS } from "./panels.js";
import { $ } from "./util.js";

const PLOT_CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["select2d", "lasso2d", "autoScale2d"] };
const drawnWith = new Map(); // panel id -> {inputs, base, marks} signatures it was drawn from
const configs = new Map(); // panel id -> its plotly config, the same object at every draw (see exportConfig)
const configOf = (id, hooks) => configs.get(id) ?? configs.set(id, { ...PLOT_CONFIG, ...hooks.config(id) }).get(id);

// An animation of no duration that redraws only the traces it is given: no axes, legend or margins.
const MOVE_NOW = { mode: "immediate", transition: { duration: 0 }, frame: { duration: 0, redraw: false } };

/** Whether fig's marks lie within the axis ranges the chart is drawn with (plotly's axis objects, as
 * Fig. 9's clicks use them): a mark beyond them takes a redraw, which ranges the axes over it. */
function marksInside(id, fig) {
  const L = $(id)._fullLayout;
  const inside = (ax, values) => {
    const [lo, hi] = ax.range.map(ax.r2l).sort((a, b) => a - b);
    return values.every((v) => v === null || (ax.d2l(v) >= lo && ax.d2l(v) <= hi));
  };
  return fig.data.slice(fig.data.length - fig.marks).every((t) => inside(L[`xaxis${(t.xaxis ?? "x").slice(1)}`], t.x)
    && inside(L[`yaxis${(t.yaxis ?? "y").slice(1)}`], t.y));
}

/** Bring a drawn chart's marks (its last fig.marks traces, see "Marks" in figures.js) to those of `fig`. The marks
 * are scatter traces; the traces of other types (the bars of "bands") go along unchanged. */
function moveMarks(id, fig) {
  const gd = $(id);
  const first = fig.data.length - fig.marks;
  const traces = fig.data.flatMap((t, i) => (i >= first || t.type !== "scatter" ? [i] : []));
  // The marks are drawn when the transition ends; the animation's promise waits one more frame.
  const moved = new Promise((done) => gd.once("plotly_transitioned", done));
  return Promise.race([moved, Plotly.animate(gd, { data: traces.map((i) => fig.data[i]), traces }, MOVE_NOW)]);
}

/* Panels out of sight do not follow a moving slider: they are brought up to date once they come near
 * the viewport, or once the inputs have rested for CATCH_UP_MS, so a drag costs only the charts seen. */
export const CATCH_UP_MS = 250;
const NEAR_VIEW = "150px 0px"; // how far above and below the viewport a plot counts as in sight
const nearView = new Set(); // ids of the plots within NEAR_VIEW of the viewport
export const stale = new Set(); // ids of the plots left behind by a redraw of the plots in view

/** Watch the plots come near the viewport; `onBehind` runs when one a redraw left behind does. */
export function watchPanels(onBehind) {
  const sight = new IntersectionObserver((entries) => {
    let behind = false;
    for (const e of entries) {
      if (e.isIntersecting) nearView.add(e.target.id);
      else nearView.delete(e.target.id);
      behind ||= e.isIntersecting && stale.has(e.target.id);
    }
    if (behind) onBehind();
  }, { rootMargin: NEAR_VIEW });
  for (const panel of PANELS) sight.observe($(panel.id));
}

/** Draw the panels from `d`: those near the viewport, or with `everything` all of them. `hooks`:
 * `bind(id, gd)` once a plot is first drawn (its event handlers); `decorate(id, fig, d)` the figure
 * as drawn (the pinned condition, lesson notes, the theme) and `key(id, d)` what that depends on;
 * `config(id)` the plot's plotly config (asked once). */
export async function render(d, everything, hooks) {
  const s = d.state;
  const draws = [];
  for (const panel of PANELS) {
    if (!s[panel.section] || $(panel.id).closest("[hidden]")) continue;
    const inputs = JSON.stringify([data.version[panel.section], panel.inputs(d), hooks.key(panel.id, d)]);
    const prev = drawnWith.get(panel.id);
    if (prev?.inputs === inputs) {
      stale.delete(panel.id);
      continue;
    }
    if (!everything && prev && !nearView.has(panel.id)) {
      stale.add(panel.id);
      continue;
    }
    stale.delete(panel.id);
    const fig = hooks.decorate(panel.id, panel.fig(d), d);
    const first = fig.data.length - (fig.marks ?? 0);
    const { title, ...rest } = fig.layout;
    const sig = { inputs, base: JSON.stringify([fig.data.length, fig.data.slice(0, first), rest]),
      marks: JSON.stringify(fig.data.slice(first)), title: JSON.stringify(title) };
    drawnWith.set(panel.id, sig);
    if (prev?.base === sig.base && (prev.marks === sig.marks || marksInside(panel.id, fig))) {
      // A title is redrawn on its own (plotly's cheapest layout edit), marks are moved.
      if (prev.title !== sig.title) draws.push(Plotly.relayout(panel.id, { title }));
      if (prev.marks !== sig.marks) draws.push(moveMarks(panel.id, fig));
      continue;
    }
    draws.push(Plotly.react(panel.id, fig.data, fig.layout, configOf(panel.id, hooks)).then((gd) => {
      // Plotly adds its event API to a div on the first draw, so handlers are bound then.
      if (!prev) hooks.bind(panel.id, gd);
    }));
  }
  await Promise.all(draws);
  return draws.length;
}

/* The panel registry: which figure each plot shows, under which section, built from which inputs. */
import { fig10, fig11, fig13 } from "./panels-lifting.js";
import { clicked, fig6, fig7, fig8, fig9 } from "./panels-op3.js";
import { bands, fig4, fig5, motion } from "./panels-reduced.js";

/** Panels: element id, section toggle, figure function, and the inputs the figure is built from. When
 * an input changes the figure is rebuilt and compared with the drawn one: a chart whose traces and
 * layout are unchanged apart from its marks only moves the marks, which is far cheaper than a redraw. */
const keys = (...names) => (d) => names.map((k) => d.state[k]);
const REDUCED = ["torque_scale", "bos_scale", "direction", "all_curves"];
const OVERLAYS = ["overlay_lipm", "overlay_cop", "cop_margin"];
const op3Mass = (d) => d.op3?.mass ?? null;
export const PANELS = [
  { id: "fig4_torque", section: "show_reduced", fig: (d) => fig4(d, "torque"), inputs: keys(...REDUCED, "mass") },
  { id: "fig4_bos", section: "show_reduced", fig: (d) => fig4(d, "bos"), inputs: keys(...REDUCED, "mass") },
  { id: "fig5", section: "show_reduced", fig: fig5, inputs: keys(...REDUCED, "family", "mass") },
  { id: "bands", section: "show_reduced", fig: bands, inputs: keys(...REDUCED, "family", "mass") },
  { id: "motion", section: "show_reduced", fig: motion, inputs: keys(...REDUCED, "mass") },
  { id: "fig6", section: "show_op3", fig: fig6, inputs: (d) => [op3Mass(d), ...keys("direction", ...OVERLAYS)(d)] },
  { id: "fig7", section: "show_op3", fig: fig7, inputs: (d) => [op3Mass(d), ...keys("direction", "com_y")(d)] },
  { id: "fig9", section: "show_op3", fig: fig9,
    inputs: (d) => [op3Mass(d), clicked.basin, d.op3?.basinJob?.done, ...keys("hip_height", "step_length", "direction", ...OVERLAYS)(d)] },
  { id: "fig8", section: "show_op3", fig: fig8, inputs: (d) => [op3Mass(d), ...keys("direction")(d)] },
  { id: "fig10", section: "show_lifting", fig: fig10, inputs: keys(...OVERLAYS) },
  { id: "fig13", section: "show_lifting", fig: fig13, inputs: () => [] },
  { id: "fig11", section: "show_lifting", fig: fig11, inputs: () => [] },
];

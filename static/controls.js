/* The inputs: their state, its mirror in the URL, and the sliders' ranges from what is stored. */
import { catalogue, FOOT_LENGTH } from "./catalogue.js";
import { $ } from "./util.js";

// op3_mass is the mass an OP3 click chose for the OP3 panels alone; empty, they follow the mass slider.
export const PARAMS = ["mass", "torque_scale", "bos_scale", "step_length", "hip_height", "direction", "com_y",
  "family", "cop_margin", "op3_mass"];
export const TOGGLES = ["show_reduced", "show_op3", "show_lifting", "show_viewer", "overlay_lipm", "overlay_cop", "all_curves",
  "projector"];

// Sliders move in steps finer than the stored grids, so a condition between grid values can be asked for.
const SLIDER_STEP = { torque_scale: 0.05, bos_scale: 0.05, mass: 0.05 };
const NUMERIC = new Set(["mass", "torque_scale", "bos_scale", "step_length", "hip_height", "com_y", "cop_margin"]);

export function readState() {
  const s = {};
  for (const k of PARAMS) s[k] = NUMERIC.has(k) ? Number($(k).value) : $(k).value;
  s.op3_mass = s.op3_mass === "" ? null : Number(s.op3_mass);
  s.narrow = matchMedia("(max-width: 600px)").matches; // a phone: charts lay out their subplots for it
  for (const k of TOGGLES) s[k] = $(k).checked;
  return s;
}

let urlTimer = null;

/** Mirror the state in the URL, at most every 200 ms: browsers throttle (and warn about) faster
 * history updates, which a dragged slider would otherwise cause. */
export function writeUrl(state) {
  clearTimeout(urlTimer);
  urlTimer = setTimeout(() => {
    const q = new URLSearchParams();
    for (const k of PARAMS) if (state[k] !== null) q.set(k, String(state[k]));
    for (const k of TOGGLES) q.set(k, state[k] ? "1" : "0");
    history.replaceState(null, "", `${location.pathname}?${q}${location.hash}`);
  }, 200);
}

export function applyUrl() {
  const q = new URLSearchParams(location.search);
  for (const k of PARAMS) if (q.has(k)) $(k).value = q.get(k);
  for (const k of TOGGLES) if (q.has(k)) $(k).checked = q.get(k) === "1";
}

/** Set the sliders' ranges and tick marks from /api/models and what is stored. */
export function configureInputs() {
  const setRange = (id, min, max, step, ticks = []) => {
    const el = $(id);
    Object.assign(el, { min, max, step });
    $(`${id}_ticks`).replaceChildren(...ticks.map((v) => new Option("", v)));
  };
  const red = catalogue.models.reduced ?? {};
  const op3 = catalogue.models.op3 ?? {};
  for (const id of ["torque_scale", "bos_scale"]) {
    // The stored grid spans the paper's range; the validation limits of the API are wider.
    const grid = red[id]?.grid ?? [id === "torque_scale" ? 0.2 : 0.5, 2];
    setRange(id, grid[0], grid[grid.length - 1], SLIDER_STEP[id], red[id]?.grid ?? []);
  }
  // The mass axis ends a little past the heaviest feasible object of any stored sweep.
  const heaviest = Math.max(0, ...[...catalogue.reduced.values()].map((r) => r.max_feasible_mass ?? 0));
  setRange("mass", 0, heaviest > 0 ? Math.ceil((heaviest + 0.1) * 10) / 10 : 3, SLIDER_STEP.mass);
  const sl = op3.step_length?.grid ?? [0, 0.5 * FOOT_LENGTH];
  setRange("step_length", sl[0], sl[sl.length - 1], op3.step_length?.step ?? 0.5 * FOOT_LENGTH, sl);
  // Without a stored grid the hip heights are the paper's: 0.12 to 0.19 m in 21 steps (Sec. 7.2).
  const hips = op3.hip_height?.grid ?? [0.12, 0.19];
  setRange("hip_height", hips[0], hips[hips.length - 1], op3.hip_height?.step ?? 0.0035, op3.hip_height?.grid ?? []);
}

/** Set inputs by id: booleans tick checkboxes, anything else is a value. */
export function setInputs(values) {
  for (const [k, v] of Object.entries(values)) {
    if (typeof v === "boolean") $(k).checked = v;
    else $(k).value = v;
  }
}

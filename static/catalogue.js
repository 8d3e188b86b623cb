/* What the server stores (/api/models, /api/summary, /api/health), and the models' physical constants. */
import { getJSON } from "./api.js";
import { round } from "./util.js";

// Physical constants of the paper (Sec. 3.1, 4.1, 4.2) used to draw bounds and normalise limits.
// The physical constants come from /api/models (`loadCatalogue`), so the page repeats none of the models'.
export let G; // m/s^2
export let TAU_REF; // N m, servo stall torque
export let BOS_REF; // m, the reduced mechanism's reference BoS
export let FOOT_LENGTH; // m, the OP3 foot length fl
export let QDOT_MAX; // rad/s, the reduced mechanism's joint speed limit (servo no-load speed)
export let LIFT_HIP; // m, hip height of the lifting tasks' standing pose (paper Sec. 8)
export let MECH = {}; // the reduced mechanism's constants (masses, lengths, bos_ref, gravity), for eq. 10's bounds

export const catalogue = {
  models: {}, // name -> parameters from /api/models
  reduced: new Map(), // "ts|bs|dir" -> summary row
  op3: new Map(), // "sl|dir" -> summary row
  lifting: false,
  results: 0,
};
export const reducedKey = (ts, bs, dir) => `${round(ts)}|${round(bs)}|${dir}`;
export const op3Key = (sl, dir) => `${round(sl)}|${dir}`;

/** What is stored: finished sweeps from /api/summary, results per model from /api/health. Asking
 * only for stored things keeps the page free of 404s (which browsers log as console errors). */
export async function loadCatalogue(fresh = false) {
  const [models, summary, health] = await Promise.all([getJSON("/api/models", {}, { fresh }),
    getJSON("/api/summary", {}, { fresh }), getJSON("/api/health", {}, { fresh })]);
  for (const m of models.models) catalogue.models[m.name] = m.parameters;
  const constants = Object.fromEntries(models.models.map((m) => [m.name, m.constants]));
  MECH = constants.reduced;
  ({ gravity: G, tau_ref: TAU_REF, bos_ref: BOS_REF, qdot_max: QDOT_MAX } = MECH);
  FOOT_LENGTH = constants.op3.foot_length;
  LIFT_HIP = constants.lifting.stand_hip_height;
  catalogue.reduced.clear();
  catalogue.op3.clear();
  for (const row of summary.rows) {
    if (row.model === "reduced") catalogue.reduced.set(reducedKey(row.torque_scale, row.bos_scale, row.direction), row);
    else if (row.model === "op3") catalogue.op3.set(op3Key(row.step_length ?? 0, row.direction), row);
  }
  catalogue.lifting = (health.models?.lifting ?? 0) > 0;
  catalogue.results = health.results;
}

/** Stored reduced conditions as [{ts, bs}] for a direction. */
export function reducedStored(dir) {
  return [...catalogue.reduced.keys()].map((k) => k.split("|")).filter((p) => p[2] === dir)
    .map((p) => ({ ts: Number(p[0]), bs: Number(p[1]) }));
}

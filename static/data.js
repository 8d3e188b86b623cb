/* The data the panels are drawn from, for one state, loaded through the REST client's cache. */
import { getJSON } from "./api.js";
import { catalogue, FOOT_LENGTH, LIFT_HIP, op3Key, reducedKey, reducedStored } from "./catalogue.js";
import { basinJob } from "./jobs.js";
import { round, sameValue } from "./util.js";

// The families of the paper's Fig. 4 (left: torque limits at BoS_ref; right: BoS sizes at tau_ref).
const PAPER_TORQUE_SCALES = [0.2, 0.3, 0.5, 1, 2];
const PAPER_BOS_SCALES = [0.5, 1, 2];

/* What was stored since the page loaded, by section (a panel's `section`): a new reduced sweep redraws
 * the reduced panels only, a basin's new point the OP3 ones. */
export const data = { version: { show_reduced: 0, show_op3: 0, show_lifting: 0 } };

function reducedCurve(ts, bs, dir) {
  if (!catalogue.reduced.has(reducedKey(ts, bs, dir))) return Promise.resolve(null);
  return getJSON("/api/bsb/curve", { model: "reduced", torque_scale: round(ts), bos_scale: round(bs), direction: dir });
}

export function pointAt(curve, mass) {
  return curve?.points.find((p) => sameValue(p.mass, mass)) ?? null;
}

function reducedPoint(ts, bs, dir, mass, curve) {
  const p = pointAt(curve, mass);
  if (!p || !p.success) return Promise.resolve(null);
  return getJSON("/api/bsb/point", {
    model: "reduced", torque_scale: round(ts), bos_scale: round(bs), direction: dir, mass: round(mass),
  });
}

/** OP3 masses with stored results for (step length, direction): read off the mass curve. */
async function op3Masses(sl, dir) {
  if (!catalogue.op3.has(op3Key(sl, dir))) return [];
  const c = await getJSON("/api/op3/mass-curve", { com_y: 0.22, step_length: sl, direction: dir, description: "paper" });
  return c.points.map((p) => p.mass);
}

function op3StepLengths(dir) {
  return (catalogue.models.op3?.step_length?.grid ?? [0, 0.5 * FOOT_LENGTH])
    .filter((sl) => catalogue.op3.has(op3Key(sl, dir)));
}

const heightCurve = (mass, sl, dir) => getJSON("/api/op3/height-curve",
  { mass: round(mass), step_length: sl, direction: dir, description: "paper" });
const basin = (mass, hip, sl) => getJSON("/api/op3/basin",
  { mass: round(mass), hip_height: round(hip), step_length: sl, description: "paper" });
/** The stored MuJoCo validation rows of a model (ideal servos: the NLP's own dynamics), [] before the
 * simulation suite is built. */
const simulated = (model) => getJSON("/api/simulations", { model, variant: "ideal" }).then((r) => r.rows);
const lifting = (task, constraint, mass = 0.6) => getJSON("/api/lifting", { task, constraint, mass });

/** The onset CoM height of a height curve's point nearest a hip height. */
function comHeight(curve, hip) {
  const pts = curve?.points ?? [];
  return pts.length ? pts.reduce((a, b) => (Math.abs(b.hip_height - hip) < Math.abs(a.hip_height - hip) ? b : a)).com_y : null;
}

/** Nearest value of a list. */
const nearest = (values, x) => values.reduce((a, b) => (Math.abs(b - x) < Math.abs(a - x) ? b : a), values[0]);

/** Everything the panels need for a state; each piece resolves from the cache when stored. */
export async function loadData(s) {
  const d = { state: s };
  const dir = s.direction;
  const stored = reducedStored(dir);
  d.selectedStored = catalogue.reduced.has(reducedKey(s.torque_scale, s.bos_scale, dir));
  if (s.show_reduced) {
    const shown = (c) => s.all_curves || (sameValue(c.bs, s.bos_scale) && sameValue(c.ts, s.torque_scale))
      || (sameValue(c.bs, s.bos_scale) && PAPER_TORQUE_SCALES.some((v) => sameValue(v, c.ts)))
      || (sameValue(c.ts, s.torque_scale) && PAPER_BOS_SCALES.some((v) => sameValue(v, c.bs)));
    const wanted = stored.filter((c) => (sameValue(c.bs, s.bos_scale) || sameValue(c.ts, s.torque_scale)) && shown(c));
    const curves = await Promise.all(wanted.map((c) => reducedCurve(c.ts, c.bs, dir)));
    d.curves = wanted.map((c, i) => ({ ...c, curve: curves[i] }));
    d.selectedCurve = d.curves.find((c) => sameValue(c.ts, s.torque_scale) && sameValue(c.bs, s.bos_scale))?.curve ?? null;
    d.point = await reducedPoint(s.torque_scale, s.bos_scale, dir, s.mass, d.selectedCurve);
    d.simulated = (await simulated("reduced")).filter((r) => r.direction === dir);
  }
  const sls = op3StepLengths(dir);
  d.op3 = { stepLengths: sls, curves: {}, masses: [] };
  if (s.show_op3 && sls.length) {
    d.op3.masses = await op3Masses(sls[0], dir);
    d.op3.mass = nearest(d.op3.masses, s.op3_mass ?? s.mass);
    await Promise.all(sls.map(async (sl) => {
      d.op3.curves[sl] = await Promise.all(d.op3.masses.map((m) => heightCurve(m, sl, dir)));
    }));
    d.op3.massCurves = await Promise.all(sls.map((sl) => getJSON("/api/op3/mass-curve",
      { com_y: s.com_y, step_length: sl, direction: dir, description: "paper" })));
    const sl = nearest(sls, s.step_length);
    d.op3.basinStep = sl;
    d.op3.basinZ = comHeight(d.op3.curves[sl][d.op3.masses.indexOf(d.op3.mass)], s.hip_height);
    d.op3.basins = await Promise.all([0, d.op3.mass].map((m) => basin(nearest(d.op3.masses, m), s.hip_height, sl)));
    d.op3.basinJob = basinJob(d.op3.mass, s.hip_height, sl);
    d.op3.simulated = (await simulated("op3")).filter((r) => r.direction === dir || r.com_x !== null);
  }
  if (s.show_lifting && catalogue.lifting) {
    const [hold, holdCop, release] = await Promise.all([lifting("hold", "bsb"), lifting("hold", "cop-margin"),
      lifting("release", "bsb")]);
    // The lifting tasks' basins: sl = 0, the standing pose's hip height (paper Sec. 8).
    const withBasins = op3StepLengths("forward").includes(0);
    const [b0, b6, standing] = withBasins
      ? await Promise.all([basin(0, LIFT_HIP, 0), basin(0.6, LIFT_HIP, 0), heightCurve(0.6, 0, "forward")])
      : [null, null, null];
    d.lifting = { hold, holdCop, release, basin0: b0, basin6: b6, z: standing && comHeight(standing, LIFT_HIP) };
  }
  return d;
}

/* Lesson mode: a guided sequence of conditions for teaching with the page. Each step sets the inputs,
 * points at the markers that matter with notes on the charts, and says in words which constraint
 * limits balance there and why, read from the stored results (nothing here is a result). Reached by
 * a link (#lesson=N, N from 1) and driven by the buttons or the keyboard (arrows, Page Up/Down, as a
 * presenter's clicker sends; Escape leaves). */
import { catalogue, MECH, reducedKey, TAU_REF } from "./catalogue.js";
import { setInputs } from "./controls.js";
import { pointAt } from "./data.js";
import { ACTIVE_LABEL, classify } from "./figures.js";
import { $, fmt } from "./util.js";

// Why each limit binds, in the words a lecturer would use.
const WHY = {
  cop: "the centre of pressure reaches the edge of the foot before any motor is at its torque limit: the foot, not the motors, limits the push, so a bigger foot would raise the BSB",
  both: "the centre of pressure is at the edge of the foot and a joint is at its torque limit at once: the limit is handing over from the foot to the motors",
  torque: "a joint reaches its torque limit at the onset while the centre of pressure is still inside the foot: the motors limit the push, so a bigger foot would not help",
  speed: "a joint reaches its speed limit: the motors cannot swing the links fast enough",
  other: "neither the foot edge nor a torque or speed limit binds at the onset; a later-time limit does",
  infeasible: "no motion of the stored kind brings the robot to rest: it cannot even hold this object",
};

/** Why eq. 10's dashed line is or is not drawn for a reduced curve's summary. */
export function eq10Note(summary, torqueScale, bosScale) {
  const a = summary?.analytic_transition_mass;
  const tau = torqueScale * TAU_REF;
  if (a > 0) return `The dashed line is eq. 10's estimate of the transition mass, ${fmt(a)} kg (solved: ${fmt(summary.transition_mass)} kg).`;
  if (a === 0) {
    const need = 0.5 * bosScale * MECH.bos_ref * (MECH.m1 + MECH.m2) * MECH.gravity;
    return `Eq. 10 is not drawn: τ<sub>UB</sub> = ${fmt(tau)} N·m is below the ${fmt(need)} N·m that puts the CoP at the foot's`
      + " edge with no object, so the torque limit governs from 0 kg and there is no transition to estimate.";
  }
  const hold = tau / (MECH.l2 * MECH.gravity) - MECH.m2;
  return `Eq. 10 is not drawn: the mass it gives exceeds ${fmt(hold)} kg, the most joint 2 can hold still with link 2`
    + " horizontal (τ<sub>UB</sub>/(l<sub>2</sub>g) − m<sub>2</sub>), beyond which its derivation does not hold.";
}

/** The stored reduced summary of (ts, bs) forward, or null. */
/** What Fig. 7 says of one step length's mass curve, read at CoM Y = 0.22 m (the fit over the hip heights). */
function op3Trade(curve) {
  const r = curve?.com_y_reading;
  if (r?.critical_mass === null || r?.critical_mass === undefined) return "not stored";
  const v0 = r.mass_curve.find((p) => p.mass === 0)?.velocity;
  const gain = v0 ? ` (${fmt(100 * (r.peak_velocity / v0 - 1), 0)} % above its value at 0 kg)` : "";
  const [lo, hi] = r.critical_mass_interval;
  return r.critical_mass_interval_open[1]
    ? `still rising at the heaviest object solved, ${fmt(hi, 1)} kg${gain}`
    : `highest at ${fmt(r.critical_mass, 2)} kg${gain}, within 0.5 % of that from ${fmt(lo, 2)} to ${fmt(hi, 2)} kg`;
}

const summaryOf = (ts, bs) => catalogue.reduced.get(reducedKey(ts, bs, "forward")) ?? null;
// The slider moves in 0.05 kg steps: a lesson's mass is the stored sample nearest what it asks for.
const onSlider = (m) => Math.round(m / 0.05) * 0.05;
const REDUCED = { direction: "forward", family: "torque", show_reduced: true, all_curves: false, overlay_lipm: false, overlay_cop: false };

/** The limit that binds at the selected reduced point (figures.js `classify`), or null. */
function limitAt(d) {
  const p = pointAt(d.selectedCurve, d.state.mass);
  return p ? classify(p) : null;
}

/** What the selected reduced point says: its limit and why. */
function reducedLimit(d) {
  const kind = limitAt(d);
  if (!kind) return "This condition is not stored yet; it is being solved.";
  return `At ${fmt(d.state.mass)} kg the limit is the <b>${ACTIVE_LABEL[kind]}</b>: ${WHY[kind]}.`;
}

const eq10 = (d) => eq10Note(d.selectedCurve?.summary, d.state.torque_scale, d.state.bos_scale);
const selected = (d) => {
  const p = pointAt(d.selectedCurve, d.state.mass);
  return p?.velocity == null ? null : { x: d.state.mass, y: p.velocity };
};
const critical = (d) => {
  const sm = d.selectedCurve?.summary;
  return sm?.critical_mass == null ? null : { x: sm.critical_mass, y: sm.peak_velocity };
};

/* The steps: the inputs they set (a function of what is stored where it reads a result), the panels
 * they point at, the notes drawn on those panels ({panel: [[where, text]]}) and their words. */
export const STEPS = [
  {
    title: "No object: the BSB of the bare robot",
    inputs: () => ({ ...REDUCED, mass: 0, torque_scale: 1, bos_scale: 1 }),
    focus: ["fig4_torque", "bands"],
    notes: { fig4_torque: [[selected, "0 kg: the BSB without an object"]] },
    text: (d) => `The reduced mechanism at the paper's reference torque and foot, empty-handed. The marked point is the`
      + ` largest forward push (CoM velocity) it can stop without stepping. ${reducedLimit(d)}`,
  },
  {
    title: "The critical mass: an object helps, up to a point",
    inputs: () => ({ ...REDUCED, mass: onSlider(summaryOf(1, 1)?.critical_mass ?? 1), torque_scale: 1, bos_scale: 1 }),
    focus: ["fig4_torque", "fig5"],
    notes: { fig4_torque: [[critical, "critical mass: the BSB peaks"]] },
    text: (d) => `Mass in the hands is mass the robot can swing backwards to brake a push, so the BSB first grows with it`
      + ` (Fig. 5: more angular momentum rate). It peaks at the critical mass, ${fmt(d.selectedCurve?.summary?.critical_mass)} kg`
      + ` here; heavier objects load the motors more than they help. ${reducedLimit(d)}`,
  },
  {
    title: "Torque-limited: weak motors",
    inputs: () => ({ ...REDUCED, mass: 0.5, torque_scale: 0.3, bos_scale: 1 }),
    focus: ["fig4_torque", "bands"],
    notes: { fig4_torque: [[selected, "0.3·τref: the motors limit"]] },
    text: (d) => `With 0.3 τ<sub>ref</sub>${limitAt(d) === "torque" ? " the motors are too weak to use the whole foot" : ""}.`
      + ` ${reducedLimit(d)} ${eq10(d)}`,
  },
  {
    title: "A bigger foot",
    inputs: () => ({ ...REDUCED, mass: 0.5, torque_scale: 1, bos_scale: 2 }),
    focus: ["fig4_bos", "bands"],
    notes: { fig4_bos: [[selected, "2·BoSref at τref"]] },
    text: (d) => `Doubling the base of support moves the foot's edge away, so the centre of pressure has more room: the`
      + ` stored transition to the torque limit is at ${fmt(summaryOf(1, 2)?.transition_mass)} kg here against`
      + ` ${fmt(summaryOf(1, 1)?.transition_mass)} kg with the reference foot. ${reducedLimit(d)} ${eq10(d)}`,
  },
  {
    title: "The humanoid: the same trade on the OP3",
    inputs: () => ({ mass: 0.6, direction: "forward", show_op3: true }),
    focus: ["fig6", "fig7"],
    scroll: "sec_op3",
    notes: {
      fig7: [[(d) => {
        const c = d.op3?.massCurves?.[0];
        return c?.critical_mass == null ? null : { x: c.critical_mass, y: c.peak_velocity ?? c.summary?.peak_velocity };
      }, "OP3 critical mass"]],
    },
    text: (d) => {
      const [together, step] = d.op3?.massCurves ?? [];
      return `The whole-body OP3: the BSB against CoM height for each object mass (Fig. 6, ${fmt(d.op3?.mass, 1)} kg`
        + ` drawn bold) and against the object mass at CoM Y = 0.22 m (Fig. 7). With the robot's own joint ranges`
        + ` the trade is weak: with the feet together the BSB is ${op3Trade(together)}; with a half-foot step (right`
        + ` subplot, a wider base of support) it is ${op3Trade(step)}.`;
    },
  },
  {
    title: "Lifting: a BSB constraint keeps the lift safe",
    inputs: () => ({ show_lifting: true, overlay_cop: true }),
    focus: ["fig10", "fig13"],
    scroll: "sec_lifting",
    notes: {
      fig10: [[(d) => {
        const st = d.lifting?.hold?.standing_state;
        return st ? { x: st.com_x, y: st.com_xdot } : null;
      }, "stands up inside the BSB"]],
    },
    text: () => "Lifting an object with the BSB as a constraint keeps every CoM state of the motion inside the region from"
      + " which the robot can still stop (Fig. 10, solid); the CoP-margin criterion (dashed) allows states the BSB"
      + " does not. Releasing the object (Fig. 13) shrinks the BSB back to the empty-handed one.",
  },
];

export const lesson = { step: null }; // index into STEPS while the lesson is open

/** The lesson step a URL's hash names (#lesson=N, from 1), or null. */
export function stepFromHash(hash = location.hash) {
  const n = Number(new URLSearchParams(hash.slice(1)).get("lesson"));
  return Number.isInteger(n) && n >= 1 ? Math.min(n, STEPS.length) - 1 : null;
}

function writeHash(step) {
  const q = new URLSearchParams(location.hash.slice(1));
  if (step === null) q.delete("lesson");
  else q.set("lesson", String(step + 1));
  const h = q.toString();
  history.replaceState(null, "", `${location.pathname}${location.search}${h ? `#${h}` : ""}`);
}

/** Annotations for panel `id` in the open step: an arrow at each note's point. */
export function lessonNotes(id, d) {
  const step = lesson.step === null ? null : STEPS[lesson.step];
  return (step?.notes?.[id] ?? []).map(([where, text]) => where(d) && { ...where(d), text }).filter(Boolean)
    .map(({ x, y, text }) => ({ x, y, xref: "x", yref: "y", text, showarrow: true, arrowhead: 2, arrowwidth: 1.6,
      arrowcolor: "#bf3989", ax: 40, ay: -46, bgcolor: "#fff8fb", bordercolor: "#bf3989", borderpad: 3,
      font: { size: 12, color: "#7d2457" } }));
}

/** Show the open step's words for data `d` (after each redraw). */
export function describeLesson(d) {
  if (lesson.step === null) return;
  $("lesson_text").innerHTML = STEPS[lesson.step].text(d);
}

/** Open step `i` (clamped), or close the lesson with null; `update` redraws the page. */
export async function goTo(i, update) {
  for (const el of document.querySelectorAll(".lesson-focus")) el.classList.remove("lesson-focus");
  if (i === null) {
    lesson.step = null;
    $("lesson").hidden = true;
    writeHash(null);
    return update(true);
  }
  lesson.step = Math.max(0, Math.min(i, STEPS.length - 1));
  const step = STEPS[lesson.step];
  $("lesson").hidden = false;
  $("lesson_count").textContent = `Step ${lesson.step + 1} of ${STEPS.length}`;
  $("lesson_title").textContent = step.title;
  $("lesson-back").disabled = lesson.step === 0;
  $("lesson-next").disabled = lesson.step === STEPS.length - 1;
  writeHash(lesson.step);
  setInputs(step.inputs());
  for (const id of step.focus) $(id).closest(".panel").classList.add("lesson-focus");
  await update(true);
  if (STEPS[lesson.step] !== step) return; // a later step was asked for meanwhile
  // On a phone the lesson is a sheet along the bottom: the chart goes to the top, above it.
  const phone = matchMedia("(max-width: 600px)").matches;
  $(step.scroll ?? step.focus[0]).scrollIntoView({ block: step.scroll || phone ? "start" : "center" });
  $("lesson").dataset.drawn = String(lesson.step + 1); // the step whose charts are drawn (for tests and scripts)
}

/** The lesson's buttons, keys and link. */
export function bindLesson(update) {
  $("lesson_start").addEventListener("click", () => goTo(lesson.step ?? 0, update));
  $("lesson_close").addEventListener("click", () => goTo(null, update));
  $("lesson-next").addEventListener("click", () => goTo(lesson.step + 1, update));
  $("lesson-back").addEventListener("click", () => goTo(lesson.step - 1, update));
  document.addEventListener("keydown", (e) => {
    // Arrows move a focused slider or field; the lesson takes them only elsewhere.
    if (lesson.step === null || e.target.closest?.("input, select, textarea") || e.altKey || e.ctrlKey || e.metaKey) return;
    const move = { ArrowRight: 1, PageDown: 1, ArrowLeft: -1, PageUp: -1 }[e.key];
    if (move) {
      e.preventDefault();
      goTo(lesson.step + move, update);
    } else if (e.key === "Escape") goTo(null, update);
  });
  window.addEventListener("hashchange", () => {
    const i = stepFromHash();
    if (i !== lesson.step) goTo(i, update);
  });
}

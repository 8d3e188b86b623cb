/* Push and recover: the MuJoCo runs (docs/API.md, "MuJoCo simulations") of two pushes of the motion the
 * 3D view shows, one just inside its BSB and one just outside, played side by side: the first frame the
 * push of PUSHES[0] x BSB, the second PUSHES[1] x BSB, each with its plan as a ghost and the push
 * arrow. A run that is not stored is queued and its progress shown; the outcome under each frame is
 * the simulation's own verdict. */
import { getJSON, postJSON } from "./api.js";
import { $, fmt } from "./util.js";
import { VIEWS } from "./viewer.js";

export const PUSHES = [0.9, 1.1];
export const push = { active: false, runs: [] }; // runs: {k, outcome} of each frame once played
const POLL_MS = 300;
const VARIANT = "ideal";
const WORDS = { balanced: "recovered", tipped: "a foot tipped", slipped: "a foot slipped", fell: "fell",
  unsettled: "still moving at the end" };

const say = (state, text) => {
  $("push_state").dataset.state = state;
  $("push_state").textContent = text;
};

/** The stored run of a push of `k` x BSB of `shown` ({model, condition}), queued first when it is not
 * stored; `progress(f)` hears the job's progress. */
async function stored(shown, k, progress) {
  const body = { model: shown.model, condition: shown.condition, velocity_scale: k, variant: VARIANT };
  let job = await postJSON("/api/simulations", body);
  while (job.state === "queued" || job.state === "running") {
    progress(job.progress ?? 0);
    await new Promise((r) => setTimeout(r, POLL_MS));
    job = await getJSON(`/api/solves/${job.id}`, {}, { fresh: true });
  }
  if (job.state !== "done") throw new Error(job.error ?? `the run ended ${job.state}`);
  return body;
}

/** Play the two pushes of the main view's motion (`redraw` shows the second frame), or end the
 * pair and give the main view its motion back. */
export async function togglePush(redraw, restore) {
  if (push.active) return endPush(redraw, restore);
  const shown = VIEWS.main.selected;
  if (!shown || !["reduced", "op3"].includes(shown.model)) {
    say("unavailable", "Select a BSB point (a reduced or OP3 curve) first: a lift has no push to simulate.");
    return;
  }
  push.active = true;
  push.runs = [];
  $("push_recover").setAttribute("aria-pressed", "true");
  $("push_recover").textContent = "Back to the plan";
  redraw();
  try {
    const bodies = [];
    for (const [i, k] of PUSHES.entries()) {
      say("running", `Simulating a push of ${fmt(k, 1)} × BSB…`);
      bodies.push(await stored(shown, k, (f) => say("running", `Simulating a push of ${fmt(k, 1)} × BSB… ${Math.round((i + f) * 50)} %`)));
    }
    if (!push.active) return; // ended while it ran
    const views = [VIEWS.main, VIEWS.pinned];
    for (const [i, body] of bodies.entries()) {
      const r = await postJSON(`/api/viewer/simulation?view=${views[i].key}`, body);
      const outcome = r.selected?.simulation?.outcome;
      push.runs.push({ k: body.velocity_scale, outcome });
      const caption = `· pushed with ${fmt(body.velocity_scale, 1)} × BSB: ${WORDS[outcome] ?? outcome}`;
      $(i === 0 ? "viewer_selected" : "viewer_selected_pin").textContent = caption;
    }
    say("done", `MuJoCo (${VARIANT} servos): inside the BSB the robot ${WORDS[push.runs[0].outcome]}, `
      + `outside it ${WORDS[push.runs[1].outcome]}. The faint figure is the plan.`);
  } catch (err) {
    say("failed", `The simulation could not be shown: ${err.message}`);
  }
}

/** End the pair: the main view plays its selected motion again (`restore`), the second frame goes. */
export function endPush(redraw, restore) {
  if (!push.active) return;
  push.active = false;
  push.runs = [];
  $("push_recover").setAttribute("aria-pressed", "false");
  $("push_recover").textContent = "Push and recover";
  say("idle", "");
  redraw();
  restore();
}

/* The solve queue: conditions that are not stored are queued with POST /api/solves and polled. */
import { getJSON, postJSON } from "./api.js";
import { catalogue, reducedKey } from "./catalogue.js";
import { readState } from "./controls.js";
import { scaleLabel } from "./figures.js";
import { $, round } from "./util.js";

const jobs = new Map(); // id -> job row

/* What the page does when a job moves (`progress`), when its results are stored (`stored`) and on
 * failures (`error`): main.js owns the redraw these lead to and hands them in with onJobs. */
const on = { progress: () => {}, stored: async () => {}, error: () => {} };
export const onJobs = (handlers) => Object.assign(on, handlers);

export const reducedJobCondition = (s) => ({ torque_scale: round(s.torque_scale), bos_scale: round(s.bos_scale), direction: s.direction });
export const jobFor = (cond) => [...jobs.values()].find((j) => JSON.stringify(j.condition) === JSON.stringify(cond)
  && (j.state === "queued" || j.state === "running"));

/** Queue the selected reduced sweep when it is not stored (and not queued already). */
export async function queueIfMissing() {
  const s = readState();
  if (catalogue.reduced.has(reducedKey(s.torque_scale, s.bos_scale, s.direction))) return;
  const condition = reducedJobCondition(s);
  if (jobFor(condition)) return;
  try {
    const r = await postJSON("/api/solves", { model: "reduced", sweep: true, condition });
    if (r.id === null || r.state === "done") { await on.stored(); return; }
    if (r.state === "failed") { on.error(new Error(`that sweep failed before: ${r.error ?? ""}`)); return; }
    // A job another page queued first is shared, but only its owner may cancel it.
    jobs.set(r.id, { id: r.id, state: r.state, progress: 0, condition, mine: Boolean(r.owner_secret), label: scaleLabel({ ts: condition.torque_scale, bs: condition.bos_scale }) });
    drawJobs();
    pollJob(r.id);
  } catch (err) {
    on.error(err);
  }
}

async function pollJob(id) {
  const job = jobs.get(id);
  while (job.state === "queued" || job.state === "running") {
    await new Promise((r) => setTimeout(r, 400));
    const row = await getJSON(`/api/solves/${id}`, {}, { fresh: true }).catch(() => null);
    if (!row) continue;
    Object.assign(job, { state: row.state, progress: row.progress ?? 0, error: row.error });
    drawJobs();
    on.progress();
  }
  if (job.state === "done") await on.stored();
}

function drawJobs() {
  const list = $("jobs");
  list.replaceChildren(...[...jobs.values()].reverse().map((j) => {
    const li = document.createElement("li");
    li.className = `job ${j.state}`;
    li.dataset.state = j.state;
    const label = document.createElement("span");
    label.innerHTML = `#${j.id} reduced ${j.condition.direction}: ${j.label}`;
    const bar = document.createElement("progress");
    bar.max = 1;
    bar.value = j.progress ?? 0;
    const state = document.createElement("span");
    state.className = "state";
    state.textContent = j.state === "failed" ? `failed: ${j.error ?? ""}` : j.state;
    li.append(label, bar, state);
    if (j.mine && (j.state === "queued" || j.state === "running")) {
      const cancel = document.createElement("button");
      cancel.type = "button";
      cancel.className = "cancel";
      cancel.textContent = "cancel";
      cancel.addEventListener("click", () => postJSON(`/api/solves/${j.id}`, undefined, "DELETE")
        .then((row) => { j.state = row.state; drawJobs(); }).catch(on.error));
      li.append(cancel);
    }
    return li;
  }));
}

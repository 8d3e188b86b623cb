/* The solve queue: conditions that are not stored are queued with POST /api/solves and polled. */
import { getJSON, postJSON } from "./api.js";
import { catalogue, reducedKey } from "./catalogue.js";
import { readState } from "./controls.js";
import { scaleLabel } from "./figures.js";
import { $, round } from "./util.js";

const jobs = new Map(); // id -> job row
const POLL_MS = 150;

/* What the page does when a job moves (`progress`), when its results are stored (`stored`), when a
 * point of a queued basin lands (`basin`) and on failures (`error`): main.js owns the redraw these
 * lead to and hands them in with onJobs. */
const on = { progress: () => {}, stored: async () => {}, basin: async () => {}, error: () => {} };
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
    // A reduced sweep takes about a second on a warm worker: a short poll keeps the wait for its curve
    // to what the solve takes.
    await new Promise((r) => setTimeout(r, POLL_MS));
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
  }), ...[...basinJobs.values()].map((g) => {
    const li = document.createElement("li");
    const state = g.ids.size ? "running" : "done";
    li.className = `job ${state}`;
    li.dataset.state = state;
    const label = document.createElement("span");
    label.textContent = g.label;
    const bar = document.createElement("progress");
    bar.max = g.total;
    bar.value = g.done + g.failed;
    const counts = document.createElement("span");
    counts.className = "state";
    counts.textContent = `${g.done} of ${g.total} points solved${g.failed ? `, ${g.failed} infeasible or failed` : ""}`;
    li.append(label, bar, counts);
    return li;
  }));
}

/* Basins on demand (Fig. 9 at a mass or pose not stored): one OP3 point solve per sampled CoM X and
 * direction, queued together and followed as one group; each finished point is drawn as it lands. */
const basinJobs = new Map(); // "mass|hip|sl" -> {total, done, failed, ids}
const basinKey = (mass, hip, sl) => `${round(mass)}|${round(hip)}|${round(sl)}`;

/** The group of solves filling the basin of (mass, hip, sl), or undefined. */
export const basinJob = (mass, hip, sl) => basinJobs.get(basinKey(mass, hip, sl));

/** Queue the basin of (mass, hip, sl) at the CoM X values `comXs`, both directions. */
export async function queueBasin(mass, hip, sl, comXs) {
  const key = basinKey(mass, hip, sl);
  if (basinJobs.has(key)) return;
  const group = { total: 2 * comXs.length, done: 0, failed: 0, ids: new Set(), label: `OP3 basin ${round(mass, 2)} kg, hip ${round(hip, 4)} m, sl ${round(sl, 4)} m` };
  basinJobs.set(key, group);
  try {
    for (const direction of ["forward", "backward"]) {
      for (const comX of comXs) {
        const condition = { mass: round(mass), hip_height: round(hip), step_length: round(sl), com_x: round(comX, 9), direction, description: "paper" };
        const r = await postJSON("/api/solves", { model: "op3", condition });
        if (r.id === null || r.state === "done") group.done += 1;
        else if (r.state === "failed") group.failed += 1;
        else group.ids.add(r.id);
      }
    }
  } catch (err) {
    on.error(err);
  }
  drawJobs();
  followBasin(group);
}

async function followBasin(group) {
  while (group.ids.size) {
    await new Promise((r) => setTimeout(r, 1000));
    const rows = await postJSON(`/api/solves?limit=${Math.max(group.ids.size, 1) + 50}`, undefined, "GET").catch(() => null);
    let landed = 0;
    for (const row of rows?.jobs ?? []) {
      if (!group.ids.has(row.id) || (row.state !== "done" && row.state !== "failed" && row.state !== "cancelled")) continue;
      group.ids.delete(row.id);
      if (row.state === "done") { group.done += 1; landed += 1; } else group.failed += 1;
    }
    drawJobs();
    if (landed) await on.basin();
  }
  await on.basin();
}

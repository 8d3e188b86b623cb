/* BSB explorer page: reads stored results through the REST API (docs/CONTRACTS.md) and draws the
 * paper's figures 4-13 with plotly. No build step: native ES modules, this one the entry (index.html).
 *
 * Flow: inputs -> state (mirrored in the URL) -> data loaded through a cache -> panels. A panel is
 * redrawn only when the state or data it depends on changed, so a slider move touches few charts.
 * Conditions that are not stored are queued with POST /api/solves and drawn when their job is done.
 * This module owns that loop (update, redraw), the page's sections, the clicks and the start. */
import { cache, getJSON } from "./api.js";
import { BOS_REF, catalogue, LIFT_HIP, loadCatalogue, TAU_REF } from "./catalogue.js";
import { pin, setPin, withPinned } from "./compare.js";
import { applyUrl, configureInputs, PARAMS, readState, setInputs, TOGGLES, writeUrl } from "./controls.js";
import { data, loadData } from "./data.js";
import { download, exportConfig, fileName, shownData, toCsv } from "./downloads.js";
import { highlightOnHover, narrowLayout, projectorTheme } from "./figures.js";
import { jobFor, onJobs, queueBasin, queueIfMissing, reducedJobCondition } from "./jobs.js";
import { bindLesson, describeLesson, eq10Note, goTo, lesson, lessonNotes, stepFromHash } from "./lesson.js";
import { PANELS } from "./panels.js";
import { endPush, push, togglePush } from "./push.js";
import { basinSampled, clicked, criticalCaption, insideBasin } from "./panels-op3.js";
import { CATCH_UP_MS, render, stale, watchPanels } from "./render.js";
import { $, fmt, round, sameValue } from "./util.js";
import { fitFrames, PIN_VIEW_KEY, selectMotion, setupViewer, VIEW_KEY, viewerInfo, viewerUrl, VIEWS } from "./viewer.js";

// The 3D view starts loading once every panel is drawn: viser's start (its scripts, and WebGL shaders
// compiled on the CPU where there is no GPU) shares the page's main thread and held the charts back by
// seconds. Its panel keeps its place meanwhile.
let viewerMayLoad = false;

function showSections(s) {
  $("sec_reduced").hidden = !s.show_reduced;
  $("sec_op3").hidden = !s.show_op3;
  $("sec_lifting").hidden = !s.show_lifting;
  $("viewer_panel").hidden = !s.show_viewer || !viewerInfo;
  // A hidden 3D view is unloaded, so its WebGL loop stops costing the page; the pinned one lives
  // while a condition is pinned.
  const live = viewerInfo && s.show_viewer && viewerMayLoad;
  const src = live ? viewerUrl(VIEW_KEY) : "about:blank";
  if ($("viewer_frame").src !== src) $("viewer_frame").src = src;
  // The second frame plays the pinned motion, or the push outside the BSB of a push-and-recover pair.
  const second = Boolean(pin.state) || push.active;
  const pinSrc = live && second ? viewerUrl(PIN_VIEW_KEY) : "about:blank";
  if ($("viewer_frame_pin").src !== pinSrc) $("viewer_frame_pin").src = pinSrc;
  $("viewer_pin_box").hidden = !second;
  $("viewer_pin_word").textContent = push.active ? "outside the BSB" : "pinned";
  document.body.classList.toggle("projector", s.projector);
  // OP3 inputs mean nothing until OP3 results are stored.
  for (const id of ["step_length", "hip_height", "com_y"]) {
    $(id).disabled = catalogue.op3.size === 0;
    $(id).title = catalogue.op3.size === 0 ? "no OP3 results are stored yet" : "";
  }
  // A section with nothing stored shows its note instead of empty charts.
  $("op3_empty").hidden = catalogue.op3.size > 0;
  $("op3_grid").hidden = catalogue.op3.size === 0;
  $("lifting_empty").hidden = catalogue.lifting;
  $("lifting_grid").hidden = !catalogue.lifting;
}

function describe(s, d) {
  for (const k of ["mass", "torque_scale", "bos_scale", "step_length", "hip_height"]) {
    const v = s[k];
    $(`${k}_out`).textContent = {
      mass: `${fmt(v)} kg`, torque_scale: `${fmt(v)}·τref = ${fmt(v * TAU_REF)} N·m`,
      bos_scale: `${fmt(v)}·BoSref = ${fmt(v * BOS_REF, 3)} m`, step_length: `${fmt(v, 4)} m`, hip_height: `${fmt(v, 4)} m`,
    }[k];
  }
  const parts = [];
  const job = jobFor(reducedJobCondition(s));
  if (!d.selectedStored) {
    parts.push(job ? `This reduced condition is being solved (${job.state}, ${Math.round(100 * (job.progress ?? 0))} %).`
      : "This reduced condition is not stored; release the slider to queue it.");
  } else {
    const sm = d.selectedCurve?.summary;
    if (sm) {
      parts.push(`Critical mass ${fmt(sm.critical_mass)} kg, peak BSB ${fmt(sm.peak_velocity, 3)} m/s; transition mass`
        + ` ${fmt(sm.transition_mass)} kg; feasible up to ${fmt(sm.max_feasible_mass)} kg.`, eq10Note(sm, s.torque_scale, s.bos_scale));
    }
  }
  $("fig7_critical").textContent = criticalCaption(d);
  if (d.op3?.masses.length && s.op3_mass === null && !sameValue(d.op3.mass, s.mass)) {
    parts.push(`OP3 panels show the nearest stored mass, ${fmt(d.op3.mass, 2)} kg.`);
  }
  $("op3_state").hidden = s.op3_mass === null;
  // Fig. 9's basin at this mass and pose, when it is not solved and not being solved, can be asked for.
  const o = d.op3;
  const unsolved = o?.basins && !o.basinJob && o.mass > 0 && !basinSampled(o.basins[1]);
  $("basin_solve").hidden = !unsolved;
  if (unsolved) $("basin_solve").textContent = `Solve this basin: ${fmt(o.mass, 1)} kg at hip ${fmt(s.hip_height, 4)} m (about 30 OP3 solves, minutes)`;
  $("op3_mass_out").textContent = `${fmt(d.op3?.mass ?? s.op3_mass, 1)} kg`;
  $("condition_state").innerHTML = parts.join(" ");
}

let lastData = null;
let catchUp = null;
let chain = Promise.resolve();
let queued = null;
let queuedEverything = false;

/** Redraw from the current inputs: the panels in view, or with `everything` all of them. Calls made
 * while a redraw runs share one more redraw after it, so a dragged slider never stacks up work and
 * every returned promise sees its own input values. */
function update(everything = false) {
  clearTimeout(catchUp);
  queuedEverything ||= everything;
  if (!queued) {
    queued = chain.then(() => {
      const all = queuedEverything;
      queued = null;
      queuedEverything = false;
      return redraw(all);
    }).catch(reportError);
    chain = queued;
  }
  return queued;
}

async function redraw(everything) {
  const t0 = performance.now();
  const s = readState();
  writeUrl(s);
  showSections(s);
  const d = await loadData(s);
  // The pinned condition's data, for the panels it changes (the lifting tasks do not depend on it).
  if (pin.state) d.pinned = await loadData({ ...pin.state, show_reduced: s.show_reduced, show_op3: s.show_op3, show_lifting: false });
  lastData = d;
  describe(s, d);
  describeLesson(d);
  const drawn = await render(d, everything, HOOKS);
  const ms = performance.now() - t0;
  document.body.dataset.renders = String(Number(document.body.dataset.renders ?? 0) + 1);
  document.body.dataset.stale = String(stale.size);
  if (stale.size) catchUp = setTimeout(() => update(true), CATCH_UP_MS);
  document.dispatchEvent(new CustomEvent("bsb:rendered", { detail: { ms, drawn, stale: stale.size } }));
}

function reportError(err) {
  $("condition_state").textContent = `Could not load data: ${err.message}`;
  console.warn(err);
}

/** A reduced sweep was stored: re-read the catalogue (what is stored) and redraw the reduced panels,
 * which now find the new curve. Curves fetched before stay valid: only unstored ones were never asked. */
async function refreshStored() {
  await loadCatalogue(true);
  data.version.show_reduced += 1;
  // The 3D view follows: a solve that just finished plays its motion.
  await update();
  selectReduced();
}

const reducedCondition = (s) => ({ model: "reduced", torque_scale: round(s.torque_scale), bos_scale: round(s.bos_scale),
  mass: round(s.mass), direction: s.direction });

/** Play the selected reduced motion: that of the state the panels were last drawn from (the inputs
 * may have moved on since; a stored motion of that state is known to exist). */
function selectReduced() {
  if (!lastData?.point) return;
  showMotion("reduced", reducedCondition(lastData.state));
}

/** Play a stored motion in the main view, ending a push-and-recover pair that showed another. */
function showMotion(model, condition) {
  endPush(() => showSections(readState()), () => {});
  return selectMotion(model, condition);
}

/** Clicks on drawn points: reduced curves select that condition and mass, OP3 curves that pose. */
function onReducedClick(ev) {
  const p = ev.points?.[0];
  if (!p || !Array.isArray(p.customdata) || p.customdata.length < 2) return;
  setInputs({ torque_scale: p.customdata[0], bos_scale: p.customdata[1], mass: round(p.x, 4), op3_mass: "" });
  update().then(selectReduced);
}

/** A click on an OP3 point selects its mass for the OP3 panels only (the reduced panels keep the
 * slider's mass unless the OP3 mass is linked to it) and plays its motion. */
function onOp3Click(ev) {
  const p = ev.points?.[0];
  if (!p || !Array.isArray(p.customdata) || p.customdata.length < 3) return;
  const [mass, hip, sl] = p.customdata;
  setInputs({ op3_mass: mass, hip_height: hip, step_length: sl });
  update();
  showMotion("op3", { model: "op3", mass, hip_height: hip, step_length: sl, direction: readState().direction });
}
function onLiftingClick(ev) {
  const condition = ev.points?.[0]?.data?.meta;
  if (condition?.model === "lifting") showMotion("lifting", condition);
}
const CLICKS = { fig4_torque: onReducedClick, fig4_bos: onReducedClick, fig5: onReducedClick, fig6: onOp3Click, fig7: onOp3Click,
  fig8: onOp3Click, fig10: onLiftingClick, fig13: onLiftingClick };

/** What render() asks of the page: handlers, and the figure as this page draws it (the pinned
 * condition beside the current one, the lesson's notes, the projector theme). */
const HOOKS = {
  bind(id, gd) {
    if (CLICKS[id]) gd.on("plotly_click", CLICKS[id]);
    if (CLICKS[id] && id !== "fig9") highlightOnHover(gd);
  },
  key: (id, d) => [d.pinned ? PANELS.find((p) => p.id === id).inputs(d.pinned) : null, lesson.step, d.state.projector, d.state.narrow],
  decorate(id, fig, d) {
    let out = fig;
    if (d.pinned && fig.data.length) out = withPinned(out, PANELS.find((p) => p.id === id).fig(d.pinned));
    const notes = lessonNotes(id, d);
    if (notes.length) out = { ...out, layout: { ...out.layout, annotations: [...(out.layout.annotations ?? []), ...notes] } };
    if (d.state.narrow) out = narrowLayout(out);
    return d.state.projector ? projectorTheme(out) : out;
  },
  config: exportConfig,
};

function bindBasinClicks() {
  // A press anywhere in Fig. 9's plot area tests that CoM state, not only presses on drawn points.
  // Capture phase on mousedown: plotly's drag layer takes the pointer, so no click reaches the chart.
  $("fig9").addEventListener("mousedown", (e) => {
    const gd = $("fig9");
    const area = gd.querySelector(".nsewdrag");
    const o = lastData?.op3;
    if (!area || !o?.basins || !gd._fullLayout) return;
    const box = area.getBoundingClientRect();
    if (e.clientX < box.left || e.clientX > box.right || e.clientY < box.top || e.clientY > box.bottom) return;
    const x = gd._fullLayout.xaxis.p2d(e.clientX - box.left);
    const v = gd._fullLayout.yaxis.p2d(e.clientY - box.top);
    if (!basinSampled(o.basins[1])) {
      $("basin_answer").textContent = `BSB(${fmt(o.mass, 1)} kg) is not solved at this pose yet.`;
      return;
    }
    const inside = insideBasin(o.basins[1], x, v);
    clicked.basin = { x, v, inside };
    $("basin_answer").textContent = inside === null
      ? `(${fmt(x, 3)} m, ${fmt(v, 3)} m/s) is beyond the sampled CoM positions.`
      : `(${fmt(x, 3)} m, ${fmt(v, 3)} m/s) is ${inside ? "inside" : "outside"} BSB(${fmt(o.mass, 1)} kg): `
        + (inside ? "the robot can stop without changing its contacts." : "a step or a fall cannot be avoided.");
    $("basin_answer").className = `answer ${inside ? "inside" : "outside"}`;
    update();
  }, true);
}

/** Queue Fig. 9's basin for the OP3 mass and pose shown, at the CoM X samples of the stored ones. */
async function solveBasin() {
  const o = lastData?.op3;
  const s = readState();
  if (!o) return;
  const ref = await getJSON("/api/op3/basin", { mass: 0, hip_height: LIFT_HIP, step_length: 0, description: "paper" });
  const xs = [...new Set([...ref.forward, ...ref.backward].map((p) => round(p.com_x, 6)))].sort((a, b) => a - b);
  $("basin_solve").hidden = true;
  await queueBasin(o.mass, s.hip_height, o.basinStep, xs);
  update();
}

/** A point of a queued basin landed: drop the cached basins and redraw Fig. 9 with it. */
async function basinLanded() {
  for (const url of [...cache.keys()]) if (url.startsWith("/api/op3/basin")) cache.delete(url);
  data.version.show_op3 += 1;
  await update();
}

/** Pin the current condition (its motion in the second 3D view), or unpin. */
function togglePin() {
  endPush(() => {}, () => {});
  setPin(pin.state ? null : readState());
  showSections(readState());
  const shown = VIEWS.main.selected;
  if (pin.state && shown) selectMotion(shown.model, shown.condition, "pinned");
  return update(true);
}

function bindInputs() {
  for (const k of [...PARAMS, ...TOGGLES]) $(k).addEventListener("input", () => update());
  // The mass slider drives the OP3 panels again once it moves.
  $("mass").addEventListener("input", () => setInputs({ op3_mass: "" }));
  $("op3_follow").addEventListener("click", () => { setInputs({ op3_mass: "" }); update(); });
  $("compare").addEventListener("click", togglePin);
  $("push_recover").addEventListener("click", () => {
    if (!push.active && pin.state) setPin(null); // the second frame is the pair's while it plays
    const shown = VIEWS.main.selected;
    togglePush(() => { showSections(readState()); update(true); }, () => shown && selectMotion(shown.model, shown.condition));
  });
  $("basin_solve").addEventListener("click", solveBasin);
  for (const k of ["torque_scale", "bos_scale", "direction"]) {
    $(k).addEventListener("change", () => { queueIfMissing(); update().then(selectReduced); });
  }
  $("mass").addEventListener("change", () => update().then(selectReduced));
  for (const format of ["csv", "json"]) {
    // The panels out of sight may not follow the inputs yet.
    $(`download_${format}`).addEventListener("click", () => update(true).then(() => download(format)));
  }
}

async function start() {
  // A reload gives the frame back the address it last showed, at once; it waits like a first visit.
  $("viewer_frame").src = "about:blank";
  applyUrl();
  bindInputs();
  fitFrames();
  try {
    await Promise.all([loadCatalogue(), setupViewer()]);
    $("db_status").textContent = `${catalogue.results} stored results`;
    $("db_status").classList.add("ok");
  } catch (err) {
    $("db_status").textContent = "API unavailable";
    reportError(err);
    return;
  }
  configureInputs();
  applyUrl(); // the ranges are known now, so values from a link are no longer clamped to the defaults
  bindBasinClicks();
  watchPanels(() => update());
  bindLesson(update);
  const step = stepFromHash();
  if (step !== null) await goTo(step, update);
  else await update(true);
  viewerMayLoad = true;
  showSections(readState());
  queueIfMissing();
  selectReduced();
  document.body.dataset.ready = "1";
  document.dispatchEvent(new CustomEvent("bsb:ready"));
}

onJobs({ progress: () => describe(readState(), lastData ?? { state: readState() }), stored: refreshStored, basin: basinLanded,
  error: reportError });
// Module bindings are not globals: these are what tests, benchmarks and the console reach.
window.bsb = { update, shownData, toCsv, insideBasin, readState, fileName, lesson, selectMotion };
window.VIEW_KEY = VIEW_KEY;
document.addEventListener("DOMContentLoaded", start);

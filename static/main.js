/* BSB explorer page: reads stored results through the REST API (docs/CONTRACTS.md) and draws the
 * paper's figures 4-13 with plotly. No build step: native ES modules, this one the entry (index.html).
 *
 * Flow: inputs -> state (mirrored in the URL) -> data loaded through a cache -> panels. A panel is
 * redrawn only when the state or data it depends on changed, so a slider move touches few charts.
 * Conditions that are not stored are queued with POST /api/solves and drawn when their job is done.
 * This module owns that loop (update, redraw), the page's sections, the clicks and the start. */
import { cache } from "./api.js";
import { BOS_REF, catalogue, loadCatalogue, TAU_REF } from "./catalogue.js";
import { applyUrl, configureInputs, PARAMS, readState, setInputs, TOGGLES, writeUrl } from "./controls.js";
import { data, loadData } from "./data.js";
import { download, shownData, toCsv } from "./downloads.js";
import { jobFor, onJobs, queueIfMissing, reducedJobCondition } from "./jobs.js";
import { clicked, criticalCaption, insideBasin } from "./panels-op3.js";
import { CATCH_UP_MS, render, stale, watchPanels } from "./render.js";
import { $, fmt, round, sameValue } from "./util.js";
import { selectMotion, setupViewer, VIEW_KEY, viewerInfo, viewerUrl } from "./viewer.js";

// The 3D view starts loading once every panel is drawn: viser's start (its scripts, and WebGL shaders
// compiled on the CPU where there is no GPU) shares the page's main thread and held the charts back by
// seconds. Its panel keeps its place meanwhile.
let viewerMayLoad = false;

function showSections(s) {
  $("sec_reduced").hidden = !s.show_reduced;
  $("sec_op3").hidden = !s.show_op3;
  $("sec_lifting").hidden = !s.show_lifting;
  $("viewer_panel").hidden = !s.show_viewer || !viewerInfo;
  // A hidden 3D view is unloaded, so its WebGL loop stops costing the page.
  const src = viewerInfo && s.show_viewer && viewerMayLoad ? viewerUrl() : "about:blank";
  if ($("viewer_frame").src !== src) $("viewer_frame").src = src;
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
      const analytic = sm.analytic_transition_mass > 0 ? ` (eq. 10: ${fmt(sm.analytic_transition_mass)} kg)` : "";
      parts.push(`Critical mass ${fmt(sm.critical_mass)} kg, peak BSB ${fmt(sm.peak_velocity, 3)} m/s; transition mass`
        + ` ${fmt(sm.transition_mass)} kg${analytic}; feasible up to ${fmt(sm.max_feasible_mass)} kg.`);
    }
  }
  $("fig7_critical").textContent = criticalCaption(d);
  if (d.op3?.masses.length && !sameValue(d.op3.mass, s.mass)) parts.push(`OP3 panels show the nearest stored mass, ${fmt(d.op3.mass, 2)} kg.`);
  $("condition_state").textContent = parts.join(" ");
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
  lastData = d;
  describe(s, d);
  const drawn = await render(d, everything, CLICKS);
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

/** New results exist: re-read the catalogue and drop cached curves so panels redraw with them. */
async function refreshStored() {
  for (const url of [...cache.keys()]) if (!url.startsWith("/api/bsb/point")) cache.delete(url);
  await loadCatalogue(true);
  data.version += 1;
  update();
}

function selectReduced() {
  const s = readState();
  if (!lastData?.point) return;
  selectMotion("reduced", { model: "reduced", torque_scale: round(s.torque_scale), bos_scale: round(s.bos_scale), mass: round(s.mass), direction: s.direction });
}

/** Clicks on drawn points: reduced curves select that condition and mass, OP3 curves that pose. */
function onReducedClick(ev) {
  const p = ev.points?.[0];
  if (!p || !Array.isArray(p.customdata) || p.customdata.length < 2) return;
  setInputs({ torque_scale: p.customdata[0], bos_scale: p.customdata[1], mass: round(p.x, 4) });
  update().then(selectReduced);
}

function onOp3Click(ev) {
  const p = ev.points?.[0];
  if (!p || !Array.isArray(p.customdata) || p.customdata.length < 3) return;
  const [mass, hip, sl] = p.customdata;
  setInputs({ mass, hip_height: hip, step_length: sl });
  update();
  selectMotion("op3", { model: "op3", mass, hip_height: hip, step_length: sl, direction: readState().direction });
}
function onLiftingClick(ev) {
  const condition = ev.points?.[0]?.data?.meta;
  if (condition?.model === "lifting") selectMotion("lifting", condition);
}
const CLICKS = { fig4_torque: onReducedClick, fig4_bos: onReducedClick, fig5: onReducedClick, fig6: onOp3Click, fig8: onOp3Click,
  fig10: onLiftingClick, fig13: onLiftingClick };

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

function bindInputs() {
  for (const k of [...PARAMS, ...TOGGLES]) $(k).addEventListener("input", () => update());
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
  await update(true);
  viewerMayLoad = true;
  showSections(readState());
  queueIfMissing();
  selectReduced();
  document.body.dataset.ready = "1";
  document.dispatchEvent(new CustomEvent("bsb:ready"));
}

onJobs({ progress: () => describe(readState(), lastData ?? { state: readState() }), stored: refreshStored, error: reportError });
// Module bindings are not globals: these are what tests, benchmarks and the console reach.
window.bsb = { update, shownData, toCsv, insideBasin, readState };
window.VIEW_KEY = VIEW_KEY;
document.addEventListener("DOMContentLoaded", start);

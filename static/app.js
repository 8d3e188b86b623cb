/* BSB explorer page: reads stored results through the REST API (docs/CONTRACTS.md) and draws the
 * paper's figures 4-13 with plotly. No build step: plain ES2020 in one file.
 *
 * Flow: inputs -> state (mirrored in the URL) -> data loaded through a cache -> panels. A panel is
 * redrawn only when the state or data it depends on changed, so a slider move touches few charts.
 * Conditions that are not stored are queued with POST /api/solves and drawn when their job is done.
 */
"use strict";

// Physical constants of the paper (Sec. 3.1, 4.1, 4.2) used to draw bounds and normalise limits.
// The physical constants come from /api/models (`loadCatalogue`), so the page repeats none of the models'.
let G; // m/s^2
let TAU_REF; // N m, servo stall torque
let BOS_REF; // m, the reduced mechanism's reference BoS
let FOOT_LENGTH; // m, the OP3 foot length fl
let QDOT_MAX; // rad/s, the reduced mechanism's joint speed limit (servo no-load speed)
let LIFT_HIP; // m, hip height of the lifting tasks' standing pose (paper Sec. 8)

const PARAMS = ["mass", "torque_scale", "bos_scale", "step_length", "hip_height", "direction", "com_y",
  "family", "cop_margin"];
const TOGGLES = ["show_reduced", "show_op3", "show_lifting", "show_viewer", "overlay_lipm", "overlay_cop", "all_curves"];
// The families of the paper's Fig. 4 (left: torque limits at BoS_ref; right: BoS sizes at tau_ref).
const PAPER_TORQUE_SCALES = [0.2, 0.3, 0.5, 1, 2];
const PAPER_BOS_SCALES = [0.5, 1, 2];
// Sliders move in steps finer than the stored grids, so a condition between grid values can be asked for.
const SLIDER_STEP = { torque_scale: 0.05, bos_scale: 0.05, mass: 0.05 };
const NUMERIC = new Set(["mass", "torque_scale", "bos_scale", "step_length", "hip_height", "com_y", "cop_margin"]);

const COLORS = {
  cop: "#4c78a8", both: "#9d6bb0", torque: "#e45756", speed: "#f2b447", other: "#9aa3ad", infeasible: "#e6e8eb",
  lipm: "#222", copMargin: "#8c564b", selected: "#111", basin0: "#9ecae1", basin: "#fdae6b",
};
const ACTIVE_LABEL = {
  cop: "CoP bound", both: "CoP + torque", torque: "torque limit", speed: "joint speed limit", other: "other limit",
  infeasible: "infeasible",
};

/* ---------------------------------------------------------------- small helpers */
const $ = (id) => document.getElementById(id);
const round = (x, digits = 6) => Math.round(x * 10 ** digits) / 10 ** digits;
const fmt = (x, digits = 2) => (x === null || x === undefined || Number.isNaN(x) ? "–" : Number(x).toFixed(digits));
const sameValue = (a, b) => Math.abs(a - b) < 1e-6;

/* A viridis-like ramp that stops short of viridis' pale yellow, which is unreadable on white. */
const RAMP = [[0, [68, 1, 84]], [0.28, [59, 82, 139]], [0.56, [33, 145, 140]], [0.83, [94, 201, 98]], [1, [181, 222, 43]]];
const RAMP_SCALE = RAMP.map(([t, c]) => [t, `rgb(${c.join(",")})`]);

/** The ramp's colour at t in [0, 1]. */
function ramp(t) {
  const x = Math.min(Math.max(t, 0), 1);
  const i = Math.max(RAMP.findIndex(([s]) => s >= x), 1);
  const [[s0, c0], [s1, c1]] = [RAMP[i - 1], RAMP[i]];
  const f = (x - s0) / (s1 - s0);
  return `rgb(${c0.map((v, k) => Math.round(v + f * (c1[k] - v))).join(",")})`;
}
/** Colours for the members of a family ordered by a parameter value. */
const rampOf = (values) => {
  const lo = Math.min(...values);
  const span = Math.max(...values) - lo;
  return (v) => ramp(span > 0 ? (v - lo) / span : 0.4);
};

/** Linear interpolation of y(x) on sorted xs; null outside the samples. */
function interp(xs, ys, x) {
  if (!xs.length || x < xs[0] - 1e-12 || x > xs[xs.length - 1] + 1e-12) return null;
  for (let i = 1; i < xs.length; i++) {
    if (x <= xs[i]) {
      const f = (x - xs[i - 1]) / (xs[i] - xs[i - 1] || 1);
      return ys[i - 1] + f * (ys[i] - ys[i - 1]);
    }
  }
  return ys[ys.length - 1];
}

/* ---------------------------------------------------------------- REST access */
const cache = new Map();

function apiUrl(path, params = {}) {
  const q = new URLSearchParams();
  for (const k of Object.keys(params).sort()) q.set(k, String(params[k]));
  const s = q.toString();
  return s ? `${path}?${s}` : path;
}

/** GET a JSON document once; concurrent and later calls share the same promise. */
function getJSON(path, params, { fresh = false } = {}) {
  const url = apiUrl(path, params);
  if (!fresh && cache.has(url)) return cache.get(url);
  const p = fetch(url, { headers: { Accept: "application/json" } }).then(async (r) => {
    if (!r.ok) throw new Error(`${r.status} ${url}`);
    return r.json();
  });
  cache.set(url, p);
  p.catch(() => cache.delete(url));
  return p;
}

/* A server reachable beyond loopback wants a token for writes; a link may carry it as #token=... */
const TOKEN = new URLSearchParams(location.hash.slice(1)).get("token");

/* The owner secret the first POST /api/solves returned: later POSTs send it, so every job this page
 * queues is one owner's, which its cancel buttons (DELETE) must show. Kept for the tab's life. */
let ownerSecret = sessionStorage.getItem("bsb-owner-secret");

/** POST (or another write) with the token and owner secret when there are; throws with the API's
 * detail on failure. */
async function postJSON(path, body, method = "POST") {
  const headers = { "Content-Type": "application/json" };
  if (TOKEN) headers.Authorization = `Bearer ${TOKEN}`;
  if (ownerSecret) headers["X-Owner-Secret"] = ownerSecret;
  const r = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const data = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(`${r.status} ${path}: ${JSON.stringify(data.detail ?? data)}`);
  if (data.owner_secret && data.owner_secret !== ownerSecret) {
    ownerSecret = data.owner_secret;
    sessionStorage.setItem("bsb-owner-secret", ownerSecret);
  }
  return data;
}

/* ---------------------------------------------------------------- state and URL */
function readState() {
  const s = {};
  for (const k of PARAMS) s[k] = NUMERIC.has(k) ? Number($(k).value) : $(k).value;
  for (const k of TOGGLES) s[k] = $(k).checked;
  return s;
}

let urlTimer = null;

/** Mirror the state in the URL, at most every 200 ms: browsers throttle (and warn about) faster
 * history updates, which a dragged slider would otherwise cause. */
function writeUrl(state) {
  clearTimeout(urlTimer);
  urlTimer = setTimeout(() => {
    const q = new URLSearchParams();
    for (const k of PARAMS) q.set(k, String(state[k]));
    for (const k of TOGGLES) q.set(k, state[k] ? "1" : "0");
    history.replaceState(null, "", `${location.pathname}?${q}${location.hash}`);
  }, 200);
}

function applyUrl() {
  const q = new URLSearchParams(location.search);
  for (const k of PARAMS) if (q.has(k)) $(k).value = q.get(k);
  for (const k of TOGGLES) if (q.has(k)) $(k).checked = q.get(k) === "1";
}

/* ---------------------------------------------------------------- what is stored */
const catalogue = {
  models: {}, // name -> parameters from /api/models
  reduced: new Map(), // "ts|bs|dir" -> summary row
  op3: new Map(), // "sl|dir" -> summary row
  lifting: false,
  results: 0,
};
const reducedKey = (ts, bs, dir) => `${round(ts)}|${round(bs)}|${dir}`;
const op3Key = (sl, dir) => `${round(sl)}|${dir}`;

/** What is stored: finished sweeps from /api/summary, results per model from /api/health. Asking
 * only for stored things keeps the page free of 404s (which browsers log as console errors). */
async function loadCatalogue(fresh = false) {
  const [models, summary, health] = await Promise.all([getJSON("/api/models", {}, { fresh }),
    getJSON("/api/summary", {}, { fresh }), getJSON("/api/health", {}, { fresh })]);
  for (const m of models.models) catalogue.models[m.name] = m.parameters;
  const constants = Object.fromEntries(models.models.map((m) => [m.name, m.constants]));
  ({ gravity: G, tau_ref: TAU_REF, bos_ref: BOS_REF, qdot_max: QDOT_MAX } = constants.reduced);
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
function reducedStored(dir) {
  return [...catalogue.reduced.keys()].map((k) => k.split("|")).filter((p) => p[2] === dir)
    .map((p) => ({ ts: Number(p[0]), bs: Number(p[1]) }));
}

/** Set the sliders' ranges and tick marks from /api/models and what is stored. */
function configureInputs() {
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

/* ---------------------------------------------------------------- data loaders */
const data = { version: 0 };

function reducedCurve(ts, bs, dir) {
  if (!catalogue.reduced.has(reducedKey(ts, bs, dir))) return Promise.resolve(null);
  return getJSON("/api/bsb/curve", { model: "reduced", torque_scale: round(ts), bos_scale: round(bs), direction: dir });
}

function pointAt(curve, mass) {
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
  const c = await getJSON("/api/op3/mass-curve", { com_y: 0.22, step_length: sl, direction: dir, masses: "paper" });
  return c.points.map((p) => p.mass);
}

function op3StepLengths(dir) {
  return (catalogue.models.op3?.step_length?.grid ?? [0, 0.5 * FOOT_LENGTH])
    .filter((sl) => catalogue.op3.has(op3Key(sl, dir)));
}

const heightCurve = (mass, sl, dir) => getJSON("/api/op3/height-curve",
  { mass: round(mass), step_length: sl, direction: dir, masses: "paper" });
const basin = (mass, hip, sl) => getJSON("/api/op3/basin",
  { mass: round(mass), hip_height: round(hip), step_length: sl, masses: "paper" });
const lifting = (task, constraint, mass = 0.6) => getJSON("/api/lifting", { task, constraint, mass });

/** The onset CoM height of a height curve's point nearest a hip height. */
function comHeight(curve, hip) {
  const pts = curve?.points ?? [];
  return pts.length ? pts.reduce((a, b) => (Math.abs(b.hip_height - hip) < Math.abs(a.hip_height - hip) ? b : a)).com_y : null;
}

/** Nearest value of a list. */
const nearest = (values, x) => values.reduce((a, b) => (Math.abs(b - x) < Math.abs(a - x) ? b : a), values[0]);

/** Everything the panels need for a state; each piece resolves from the cache when stored. */
async function loadData(s) {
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
  }
  const sls = op3StepLengths(dir);
  d.op3 = { stepLengths: sls, curves: {}, masses: [] };
  if (s.show_op3 && sls.length) {
    d.op3.masses = await op3Masses(sls[0], dir);
    d.op3.mass = nearest(d.op3.masses, s.mass);
    await Promise.all(sls.map(async (sl) => {
      d.op3.curves[sl] = await Promise.all(d.op3.masses.map((m) => heightCurve(m, sl, dir)));
    }));
    d.op3.massCurves = await Promise.all(sls.map((sl) => getJSON("/api/op3/mass-curve",
      { com_y: s.com_y, step_length: sl, direction: dir, masses: "paper" })));
    const sl = nearest(sls, s.step_length);
    d.op3.basinStep = sl;
    d.op3.basinZ = comHeight(d.op3.curves[sl][d.op3.masses.indexOf(d.op3.mass)], s.hip_height);
    d.op3.basins = await Promise.all([0, d.op3.mass].map((m) => basin(nearest(d.op3.masses, m), s.hip_height, sl)));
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

/* ---------------------------------------------------------------- figure building blocks */
const BASE_LAYOUT = {
  font: { family: "Inter, system-ui, -apple-system, Segoe UI, sans-serif", size: 12, color: "#24292f" },
  // Margins that already hold the tick labels, axis titles and legends: automargin stays as a safety
  // net, but where it has to grow a margin it draws the whole chart a second time.
  margin: { l: 68, r: 14, t: 44, b: 54 },
  paper_bgcolor: "#fff",
  plot_bgcolor: "#fff",
  hovermode: "closest",
  hoverlabel: { font: { size: 12 } },
  legend: { font: { size: 11 }, bgcolor: "rgba(255,255,255,0.85)", bordercolor: "#e1e4e8", borderwidth: 1 },
  title: { x: 0.01, xanchor: "left", font: { size: 14 } },
};
// Tick labels may overflow the chart's div ("allow"): automargin keeps them inside anyway, and the
// default check measures every label, a forced layout each, which took a fifth of the first render.
const AXIS = { gridcolor: "#eef0f3", zerolinecolor: "#c9ced6", linecolor: "#c9ced6", ticks: "outside", automargin: true,
  ticklabeloverflow: "allow" };
const axis = (title, extra = {}) => ({ ...AXIS, title: { text: title, standoff: 6 }, ...extra });
/** A horizontal legend under the x axis title, so it never hides the curves. */
const LEGEND_BELOW = { ...BASE_LAYOUT.legend, orientation: "h", x: 0, xanchor: "left", y: -0.2, yanchor: "top", borderwidth: 0,
  entrywidth: 0.25, entrywidthmode: "fraction" };

function layout(title, extra = {}) {
  return { ...BASE_LAYOUT, title: { ...BASE_LAYOUT.title, text: title }, ...extra };
}

/** A vertical marker line at x across the plot (paper coordinates in y). */
const vline = (x, color = COLORS.selected, dash = "dot", xref = "x") => ({
  type: "line", xref, yref: "paper", x0: x, x1: x, y0: 0, y1: 1, line: { color, width: 1.2, dash },
});

/* Marks: what follows the selection within unchanged data (the selected point, the selected mass, the
 * selected curve). They are the last `marks` traces of a figure, so that a slider move only moves them
 * (moveMarks): plotly replots a whole chart for any edit of a shape, and a chart takes 20-60 ms to
 * replot. Plotly.animate clears what it is given no trace of: whole subplots, and traces of other
 * types than those given. So a chart with several subplots has a mark in each, and moveMarks hands
 * over the traces that are not scatter traces. */

/** [min, max] of values, or nulls (nothing drawn) when there are none. */
function extent(values) {
  const v = values.filter((x) => x !== null && x !== undefined && Number.isFinite(x));
  return v.length ? [Math.min(...v), Math.max(...v)] : [null, null];
}

/** The selected mass as a dotted line over the plotted values of one y axis; spanning the data, not
 * the axis, it leaves the axis range as it is. No hover: a drawing aid, not data (see shownData). */
const massLine = (x, [y0, y1], yaxis = "y") => ({
  type: "scatter", mode: "lines", x: [x, x], y: [y0, y1], yaxis, showlegend: false, hoverinfo: "skip",
  line: { color: COLORS.selected, width: 1.2, dash: "dot" },
});

function emptyFigure(title, message) {
  return {
    data: [],
    layout: layout(title, {
      xaxis: { visible: false }, yaxis: { visible: false },
      annotations: [{ text: message, showarrow: false, xref: "paper", yref: "paper", x: 0.5, y: 0.5, font: { color: "#6a737d" } }],
    }),
  };
}

/** Which limit binds at the onset (t = 0) of a point, in the terms of the paper's Table I. */
function classify(p) {
  if (!p.success || p.velocity === null) return "infeasible";
  const cop = p.active?.cop;
  const torque = p.active?.torque_t0;
  if (cop && torque) return "both";
  if (cop) return "cop";
  if (torque) return "torque";
  return p.active?.velocity_limit ? "speed" : "other";
}

const bsbAxisTitle = (dir) => (dir === "forward" ? "BSB: max CoM X velocity (m/s)" : "BSB: min CoM X velocity (m/s)");
const massAxis = () => axis("object mass m<sub>object</sub> (kg)", { rangemode: "tozero" });

/** A chart of the BSB against the object mass; its last trace is a selection mark (a caller with more
 * marks says how many). */
function bsbVsMass(title, traces, direction, extra) {
  return { data: traces, marks: 1, layout: layout(title, { xaxis: massAxis(), yaxis: axis(bsbAxisTitle(direction)), ...extra }) };
}
const scaleLabel = (c) => `τ<sub>UB</sub> ${fmt(c.ts)}·τ<sub>ref</sub>, BoS ${fmt(c.bs)}·BoS<sub>ref</sub>`;

/* ---------------------------------------------------------------- reduced-order panels */
/** Fig. 4: BSB vs object mass for a family of conditions, with critical/transition markers. */
function fig4(d, family) {
  const s = d.state;
  const fixedBos = family === "torque";
  const members = d.curves.filter((c) => (fixedBos ? sameValue(c.bs, s.bos_scale) : sameValue(c.ts, s.torque_scale)));
  const title = fixedBos
    ? `Fig. 4 · BSB vs object mass, torque limits at BoS ${fmt(s.bos_scale)}·BoS<sub>ref</sub>`
    : `Fig. 4 · BSB vs object mass, BoS sizes at τ<sub>UB</sub> ${fmt(s.torque_scale)}·τ<sub>ref</sub>`;
  if (!members.length) return emptyFigure(title, "no stored curve for this condition yet");
  const values = members.map((c) => (fixedBos ? c.ts : c.bs)).sort((a, b) => a - b);
  const color = rampOf(values);
  const traces = [];
  const crit = { x: [], y: [], text: [] };
  const trans = { x: [], y: [], text: [] };
  const marks = [];
  for (const m of members.sort((a, b) => (fixedBos ? a.ts - b.ts : a.bs - b.bs))) {
    const isSel = sameValue(m.ts, s.torque_scale) && sameValue(m.bs, s.bos_scale);
    const pts = m.curve.points.filter((p) => p.success && p.velocity !== null);
    const c = color(fixedBos ? m.ts : m.bs);
    const curve = {
      type: "scatter", mode: "lines", name: fixedBos ? `${fmt(m.ts)}·τ<sub>ref</sub>` : `${fmt(m.bs)}·BoS<sub>ref</sub>`,
      x: pts.map((p) => p.mass), y: pts.map((p) => p.velocity),
      customdata: pts.map((p) => [m.ts, m.bs, ACTIVE_LABEL[classify(p)]]),
      hovertemplate: "m<sub>object</sub> %{x:.2f} kg<br>BSB %{y:.3f} m/s<br>limit: %{customdata[2]}<extra>%{fullData.name}</extra>",
      line: { color: c, width: 1.6 }, opacity: 0.8,
    };
    traces.push(curve);
    const sm = m.curve.summary ?? {};
    const at = (mass) => pointAt(m.curve, mass)?.velocity ?? interp(pts.map((p) => p.mass), pts.map((p) => p.velocity), mass);
    if (sm.critical_mass !== null && sm.critical_mass !== undefined) {
      crit.x.push(sm.critical_mass); crit.y.push(sm.peak_velocity ?? at(sm.critical_mass)); crit.text.push(scaleLabel(m));
    }
    if (sm.transition_mass !== null && sm.transition_mass !== undefined) {
      trans.x.push(sm.transition_mass); trans.y.push(at(sm.transition_mass)); trans.text.push(scaleLabel(m));
    }
    if (!isSel) continue;
    // Marks: the selected condition's curve drawn over the family with its samples, and its eq. 10 mass.
    marks.push({ ...curve, name: `${curve.name} (selected)`, mode: "lines+markers", showlegend: false, opacity: 1,
      line: { color: c, width: 3 }, marker: { size: 5, color: c } });
    if (sm.analytic_transition_mass > 0) {
      marks.push({ ...massLine(sm.analytic_transition_mass, extent(members.flatMap((o) => o.curve.points.map((p) => p.velocity)))),
        name: "m<sub>trans</sub>, eq. 10", showlegend: true, line: { color: c, dash: "dash", width: 1.2 } });
    }
  }
  traces.push({
    type: "scatter", mode: "markers", name: "critical", x: crit.x, y: crit.y, text: crit.text,
    marker: { symbol: "circle-open", size: 11, color: "#111", line: { width: 2 } },
    hovertemplate: "critical mass %{x:.3f} kg<br>peak BSB %{y:.3f} m/s<br>%{text}<extra></extra>",
  }, {
    type: "scatter", mode: "markers", name: "transition", x: trans.x, y: trans.y, text: trans.text,
    marker: { symbol: "square-open", size: 10, color: "#111", line: { width: 2 } },
    hovertemplate: "transition mass %{x:.3f} kg<br>%{text}<extra></extra>",
  });
  traces.push(...marks, selectedPoint(s.mass, d.selectedCurve && pointAt(d.selectedCurve, s.mass)?.velocity));
  return { ...bsbVsMass(title, traces, s.direction, { legend: LEGEND_BELOW, margin: { ...BASE_LAYOUT.margin, b: 110 } }),
    marks: marks.length + 1 };
}

/** The selected point, a mark: a diamond on its curve, or a cross on the axis where it is infeasible
 * or not stored. */
function selectedPoint(mass, velocity) {
  const ok = velocity !== null && velocity !== undefined;
  return {
    type: "scatter", mode: "markers", name: "selected", x: [mass], y: [ok ? velocity : 0],
    marker: ok ? { symbol: "diamond", size: 15, color: COLORS.selected, line: { color: "#fff", width: 1.5 } }
      : { symbol: "x-thin-open", size: 12, color: COLORS.selected, line: { color: COLORS.selected, width: 2.5 } },
    hovertemplate: ok ? "selected: m<sub>object</sub> %{x:.2f} kg<br>BSB %{y:.3f} m/s<extra></extra>"
      : "selected: m<sub>object</sub> %{x:.2f} kg<br>no feasible motion stored<extra></extra>",
  };
}

/** The family shown by Fig. 5 and the bands: torque limits at the current BoS, or the reverse. */
function familyOf(d) {
  const s = d.state;
  const byTorque = s.family === "torque";
  return d.curves
    .filter((c) => (byTorque ? sameValue(c.bs, s.bos_scale) : sameValue(c.ts, s.torque_scale)))
    .sort((a, b) => (byTorque ? a.ts - b.ts : a.bs - b.bs));
}

/** Fig. 5: centroidal angular and linear momentum rates at the onset vs object mass. */
function fig5(d) {
  const s = d.state;
  const title = "Fig. 5 · momentum rates at the onset (t = 0) vs object mass";
  const members = familyOf(d);
  if (!members.length) return emptyFigure(title, "no stored curve for this family");
  const byTorque = s.family === "torque";
  const color = rampOf(members.map((c) => (byTorque ? c.ts : c.bs)));
  const traces = [];
  const hdot = [];
  const ldot = [];
  const marks = []; // the selected condition's two curves drawn over the family
  for (const m of members) {
    const pts = m.curve.points.filter((p) => p.success && p.momentum_rates);
    const c = color(byTorque ? m.ts : m.bs);
    const name = byTorque ? `τ<sub>UB</sub> ${fmt(m.ts)}·τ<sub>ref</sub>` : `BoS ${fmt(m.bs)}·BoS<sub>ref</sub>`;
    const common = { type: "scatter", mode: "lines", name, legendgroup: name, line: { color: c, width: 1.6 },
      x: pts.map((p) => p.mass), customdata: pts.map(() => [m.ts, m.bs]) };
    const h = pts.map((p) => p.momentum_rates.Hdot);
    const l = pts.map((p) => p.momentum_rates.Ldot_x);
    hdot.push(...h);
    ldot.push(...l);
    const pair = [{ ...common, y: h, yaxis: "y",
      hovertemplate: "m %{x:.2f} kg<br>dH<sub>c</sub>/dt %{y:.3f} N·m<extra>%{fullData.name}</extra>" },
    { ...common, y: l, yaxis: "y2", showlegend: false,
      hovertemplate: "m %{x:.2f} kg<br>dL<sub>x</sub>/dt %{y:.3f} N<extra>%{fullData.name}</extra>" }];
    traces.push(...pair);
    if (sameValue(m.ts, s.torque_scale) && sameValue(m.bs, s.bos_scale)) {
      marks.push(...pair.map((t) => ({ ...t, name: `${name} (selected)`, showlegend: false, line: { color: c, width: 3 } })));
    }
  }
  traces.push(...marks, massLine(s.mass, extent(hdot)), massLine(s.mass, extent(ldot), "y2"));
  return {
    data: traces,
    marks: marks.length + 2,
    layout: layout(title, {
      grid: { rows: 2, columns: 1, roworder: "top to bottom" },
      xaxis: axis("object mass m<sub>object</sub> (kg)", { anchor: "y2", rangemode: "tozero" }),
      yaxis: axis("dH<sub>c</sub>/dt(0) (N·m)", { domain: [0.54, 1] }),
      yaxis2: axis("dL<sub>x</sub>/dt(0) (N)", { domain: [0, 0.44] }),
      legend: LEGEND_BELOW,
      margin: { ...BASE_LAYOUT.margin, b: 118 },
    }),
  };
}

/** Which constraint limits balance at each mass, as coloured bands along the mass axis (Table I). */
function bands(d) {
  const s = d.state;
  const title = "Limiting constraint at the onset along the mass axis";
  const members = familyOf(d);
  if (!members.length) return emptyFigure(title, "no stored curve for this family");
  const byTorque = s.family === "torque";
  const rows = members.map((m) => (byTorque ? `τ ${fmt(m.ts)}·τref` : `BoS ${fmt(m.bs)}·ref`));
  const traces = Object.keys(ACTIVE_LABEL).map((kind) => ({
    type: "bar", orientation: "h", name: ACTIVE_LABEL[kind], x: [], y: [], base: [], customdata: [],
    marker: { color: COLORS[kind], line: { width: 0 } },
    hovertemplate: "m %{customdata[0]:.2f} to %{customdata[1]:.2f} kg<br>%{fullData.name}<extra>%{y}</extra>",
  }));
  const kinds = Object.keys(ACTIVE_LABEL);
  members.forEach((m, r) => {
    // One bar per run of samples that the same limit binds, reaching halfway to the neighbouring
    // samples: a few bars a row rather than one a sample, each of which plotly styles on every redraw.
    const pts = [...m.curve.points].sort((a, b) => a.mass - b.mass);
    const mass = pts.map((p) => p.mass);
    const first = (mass[1] - mass[0] || 0.05) / 2;
    const last = (mass.at(-1) - mass.at(-2) || 0.05) / 2;
    // edges[i] is where sample i's share of the axis starts; edges[n] ends the last one.
    const edges = [mass[0] - first, ...mass.slice(1).map((x, i) => (mass[i] + x) / 2), mass.at(-1) + last];
    for (let i = 0, j; i < pts.length; i = j) {
      const kind = classify(pts[i]);
      for (j = i + 1; j < pts.length && classify(pts[j]) === kind;) j++;
      const t = traces[kinds.indexOf(kind)];
      t.base.push(edges[i]); t.x.push(edges[j] - edges[i]); t.y.push(rows[r]); t.customdata.push([mass[i], mass[j - 1]]);
    }
  });
  const analytic = members.map((m, r) => ({ x: m.curve.summary?.analytic_transition_mass, y: rows[r] }))
    .filter((a) => a.x > 0);
  const shown = traces.filter((t) => t.x.length);
  shown.push({ type: "scatter", mode: "markers", name: "transition mass, eq. 10",
    x: analytic.map((a) => a.x), y: analytic.map((a) => a.y),
    marker: { symbol: "line-ns-open", size: 18, color: "#111", line: { width: 2 } },
    hovertemplate: "analytic transition %{x:.3f} kg<extra>%{y}</extra>" });
  shown.push(massLine(s.mass, [rows[0], rows[rows.length - 1]]));
  return {
    data: shown,
    marks: 1,
    layout: layout(title, {
      barmode: "overlay", bargap: 0.25,
      xaxis: massAxis(),
      yaxis: axis("", { type: "category", categoryorder: "array", categoryarray: rows, gridcolor: "rgba(0,0,0,0)" }),
      legend: LEGEND_BELOW,
      margin: { ...BASE_LAYOUT.margin, l: 106, b: 110 },
    }),
  };
}

/** The selected BSB motion: how much of each limit it uses over time. */
function motion(d) {
  const s = d.state;
  const title = `Selected motion · m<sub>object</sub> ${fmt(s.mass)} kg: share of each limit used`;
  const r = d.point;
  if (!r || !r.trajectory) {
    return emptyFigure(title, d.selectedStored ? "no feasible motion at this mass" : "this condition is not stored yet");
  }
  const tr = r.trajectory;
  const tauUb = TAU_REF * s.torque_scale;
  const halfBos = 0.5 * BOS_REF * s.bos_scale;
  const names = tr.tau_names ?? tr.joint_names;
  const traces = names.map((n, j) => ({
    type: "scatter", mode: "lines", name: `τ<sub>${j + 1}</sub> / τ<sub>UB</sub>`, x: tr.t, y: tr.tau.map((row) => row[j] / tauUb),
    hovertemplate: `t %{x:.3f} s<br>τ ${n} %{y:.2f} of the limit<extra></extra>`,
  }));
  for (const c of tr.contacts ?? []) {
    const cop = c.cop.map((v) => (Array.isArray(v) ? v[0] : v));
    traces.push({ type: "scatter", mode: "lines", name: "CoP / (BoS/2)", x: tr.t, y: cop.map((v) => v / halfBos),
      line: { dash: "dash" }, hovertemplate: "t %{x:.3f} s<br>CoP at %{y:.2f} of the half BoS<extra></extra>" });
  }
  if (tr.qdot) {
    names.forEach((n, j) => traces.push({ type: "scatter", mode: "lines", name: `q̇<sub>${j + 1}</sub> / q̇<sub>max</sub>`,
      x: tr.t, y: tr.qdot.map((row) => row[j] / QDOT_MAX), line: { dash: "dot", width: 1.2 },
      hovertemplate: `t %{x:.3f} s<br>speed ${n} %{y:.2f} of the limit<extra></extra>` }));
  }
  const limit = (y) => ({ type: "line", xref: "paper", x0: 0, x1: 1, y0: y, y1: y, line: { color: "#b31d28", width: 1, dash: "dot" } });
  // Every trace is a mark: the next mass's motion, on the same time span, moves the lines only.
  return {
    data: traces,
    marks: traces.length,
    layout: layout(title, {
      xaxis: axis("time t (s)", { range: [tr.t[0], tr.t[tr.t.length - 1]] }),
      yaxis: axis("value / its bound (–)", { range: [-1.15, 1.15] }),
      shapes: [limit(1), limit(-1)],
      legend: LEGEND_BELOW,
      margin: { ...BASE_LAYOUT.margin, r: 26, b: 102 },
    }),
  };
}

/* ---------------------------------------------------------------- OP3 panels */
const slLabel = (sl) => (sl > 0 ? `sl = ${fmt(sl / FOOT_LENGTH, 1)} fl (BoS ${fmt(1 + sl / FOOT_LENGTH, 1)} fl)` : "sl = 0 (BoS = fl)");

/** The LIPM capture bound and its CoP-margin variant for a pose: v = sqrt(g/z) (x_edge - x). */
function pendulumBound(z, xEdge, x) {
  return Math.sqrt(G / z) * (xEdge - x);
}

/** The reduced-order criteria switched on: [name, share of the half BoS the CoP may use, colour, dash]. */
function criteria(s) {
  const out = [];
  if (s.overlay_lipm) out.push(["LIPM capture bound", 1, COLORS.lipm, "dash"]);
  if (s.overlay_cop) out.push([`CoP margin ${fmt(s.cop_margin, 1)} %`, s.cop_margin / 100, COLORS.copMargin, "dashdot"]);
  return out;
}

/** The criteria over Fig. 6: their bound for a push from the BoS centre, at each CoM height. */
function heightOverlays(s, sl, zs, axisIds) {
  const half = 0.5 * (FOOT_LENGTH + sl);
  const sign = s.direction === "forward" ? 1 : -1;
  return criteria(s).map(([name, share, color, dash]) => ({
    type: "scatter", mode: "lines", name, legendgroup: name, showlegend: axisIds.x === "x",
    x: zs, y: zs.map((z) => sign * pendulumBound(z, half * share, 0)), xaxis: axisIds.x, yaxis: axisIds.y,
    line: { color, dash, width: 1.6 }, hovertemplate: `${name}<br>z %{x:.3f} m, %{y:.3f} m/s<extra></extra>`,
  }));
}

/** Figs. 6 and 8: a quantity of the OP3 BSB points vs CoM height, one curve per mass, per step length. */
function op3HeightFigure(d, title, yTitle, value, withOverlays) {
  const s = d.state;
  const o = d.op3;
  if (!o.stepLengths.length) return emptyFigure(title, "no OP3 results stored");
  const color = rampOf(o.masses);
  const traces = [];
  const n = o.stepLengths.length;
  const axesOf = (k) => ({ x: k ? `x${k + 1}` : "x", y: k ? `y${k + 1}` : "y" });
  /** The curve of the i-th mass for step length k: thin, or drawn over them when it is the selected mass. */
  const curveTrace = (k, i, selected) => {
    const sl = o.stepLengths[k];
    const m = o.masses[i];
    const pts = o.curves[sl][i].points.filter((p) => p.success !== false && value(p) !== null && value(p) !== undefined);
    return {
      type: "scatter", mode: "lines+markers", name: `${selected ? "selected: " : ""}${fmt(m, 1)} kg`, showlegend: false,
      x: pts.map((p) => p.com_y), y: pts.map(value), xaxis: axesOf(k).x, yaxis: axesOf(k).y,
      customdata: pts.map((p) => [m, p.hip_height, sl]),
      line: { color: color(m), width: selected ? 3.2 : 1.3 }, marker: { size: selected ? 5 : 2.5, color: color(m) },
      opacity: selected ? 1 : 0.75,
      hovertemplate: `m<sub>object</sub> ${fmt(m, 2)} kg<br>CoM Y %{x:.3f} m<br>%{y:.3f}<br>hip %{customdata[1]:.4f} m<extra>${slLabel(sl)}</extra>`,
    };
  };
  o.stepLengths.forEach((sl, k) => {
    const ids = axesOf(k);
    o.masses.forEach((_, i) => traces.push(curveTrace(k, i, false)));
    if (withOverlays) {
      const zs = o.curves[sl][0].points.map((p) => p.com_y).sort((a, b) => a - b);
      traces.push(...heightOverlays(s, sl, zs, ids));
    }
  });
  // The masses are many and ordered, so a colour bar names them better than a legend would.
  traces.push({ type: "scatter", mode: "markers", x: [null], y: [null], showlegend: false, hoverinfo: "skip",
    marker: { color: o.masses, cmin: Math.min(...o.masses), cmax: Math.max(...o.masses), colorscale: RAMP_SCALE, showscale: true,
      colorbar: { title: { text: "m<sub>object</sub> (kg)", side: "right" }, thickness: 12, len: 0.9, x: 1.01 } } });
  // Marks: the selected mass's curve in each subplot.
  const selected = o.masses.indexOf(o.mass);
  if (selected >= 0) o.stepLengths.forEach((_, k) => traces.push(curveTrace(k, selected, true)));
  const extra = { grid: { rows: 1, columns: n, pattern: "independent" }, annotations: [] };
  o.stepLengths.forEach((sl, k) => {
    const suffix = k ? String(k + 1) : "";
    extra[`xaxis${suffix}`] = axis("CoM Y position (m)");
    extra[`yaxis${suffix}`] = axis(k ? "" : yTitle);
    extra.annotations.push({ text: slLabel(sl), showarrow: false, xref: `x${suffix} domain`, yref: `y${suffix} domain`,
      x: 0.02, y: 1.0, xanchor: "left", yanchor: "bottom", font: { size: 11, color: "#57606a" } });
  });
  return { data: traces, marks: selected >= 0 ? n : 0, layout: layout(title, { ...extra, legend: { ...BASE_LAYOUT.legend, x: 0.5, xanchor: "right", y: 0.99 },
    margin: { ...BASE_LAYOUT.margin, r: 100 } }) };
}

const fig6 = (d) => op3HeightFigure(d, "Fig. 6 · OP3 BSB vs CoM height for each object mass",
  bsbAxisTitle(d.state.direction), (p) => p.velocity, true);
const fig8 = (d) => op3HeightFigure(d, "Fig. 8 · centroidal angular momentum rate at the onset vs CoM height",
  "dH<sub>c</sub>/dt(0) (N·m)", (p) => p.momentum_rates?.Hdot ?? null, false);

/** Fig. 7: OP3 BSB vs object mass at a CoM height, with the critical mass per step length. */
function fig7(d) {
  const s = d.state;
  const o = d.op3;
  const title = `Fig. 7 · OP3 BSB vs object mass at CoM Y = ${fmt(s.com_y, 3)} m`;
  if (!o.stepLengths.length) return emptyFigure(title, "no OP3 results stored");
  const traces = [];
  const palette = ["#1f77b4", "#d62728", "#2ca02c"];
  const crit = { x: [], y: [], text: [] };
  o.stepLengths.forEach((sl, k) => {
    const c = o.massCurves[k];
    const pts = c.points.filter((p) => p.success !== false && p.velocity !== null);
    traces.push({ type: "scatter", mode: "lines+markers", name: slLabel(sl), x: pts.map((p) => p.mass), y: pts.map((p) => p.velocity),
      customdata: pts.map(() => sl), line: { color: palette[k % 3], width: 2.2 }, marker: { size: 4 },
      hovertemplate: "m<sub>object</sub> %{x:.2f} kg<br>BSB %{y:.3f} m/s<extra>%{fullData.name}</extra>" });
    const cm = c.summary?.critical_mass ?? c.critical_mass;
    if (cm !== undefined && cm !== null) {
      crit.x.push(cm);
      crit.y.push(c.summary?.peak_velocity ?? interp(pts.map((p) => p.mass), pts.map((p) => p.velocity), cm));
      crit.text.push(slLabel(sl));
    }
  });
  traces.push({ type: "scatter", mode: "markers", name: "critical mass", x: crit.x, y: crit.y, text: crit.text,
    marker: { symbol: "circle-open", size: 11, color: "#111", line: { width: 2 } },
    hovertemplate: "critical mass %{x:.2f} kg<br>%{text}<extra></extra>" });
  traces.push(massLine(o.mass, extent(traces.flatMap((t) => t.y))));
  return bsbVsMass(title, traces, s.direction, { legend: { ...BASE_LAYOUT.legend, x: 0.99, xanchor: "right", y: 0.99 } });
}

/** A basin as one closed polygon (forward boundary out, backward boundary back) and its samples. */
function basinShape(b) {
  const f = [...b.forward].sort((p, q) => p.com_x - q.com_x);
  const k = [...b.backward].sort((p, q) => p.com_x - q.com_x);
  const v = (p) => p.velocity;
  return {
    fx: f.map((p) => p.com_x), fy: f.map(v), bx: k.map((p) => p.com_x), by: k.map(v),
  };
}

/** The criteria over a basin: their bounds from the front and rear edges of the BoS across the basin's
 * CoM X range, for a pendulum of height z (the basin's onset CoM height). */
function basinOverlays(s, b, sl, z) {
  const sh = basinShape(b);
  const xs = [Math.min(...sh.fx, ...sh.bx), Math.max(...sh.fx, ...sh.bx)];
  const heel = -FOOT_LENGTH / 2;
  const toe = sl + FOOT_LENGTH / 2;
  const centre = (heel + toe) / 2;
  return criteria(s).flatMap(([name, share, color, dash]) => [["front", toe], ["rear", heel]].map(([edge, x], k) => ({
    type: "scatter", mode: "lines", name, legendgroup: name, showlegend: k === 0, x: xs,
    y: xs.map((xc) => pendulumBound(z, centre + share * (x - centre), xc)), line: { color, dash, width: 1.6 },
    hovertemplate: `${name} (${edge} edge)<br>%{x:.3f} m, %{y:.3f} m/s<extra></extra>`,
  })));
}

/** The layout of a chart in the CoM X - X velocity plane (Figs. 9, 10, 13). */
const comStateLayout = (title, legend = { x: 0.99, xanchor: "right", y: 0.99 }) => layout(title, {
  xaxis: axis("CoM X position (m)"), yaxis: axis("CoM X velocity (m/s)"), legend: { ...BASE_LAYOUT.legend, ...legend },
});
const LEGEND_BOTTOM_LEFT = { x: 0.01, xanchor: "left", y: 0.01, yanchor: "bottom" };

/** A basin as one closed polygon: the unloaded one blue, a loaded one orange; `filled` false draws
 * its boundary only. */
function basinOf(b, mass, filled = true) {
  const [fill, line] = mass > 0 ? ["rgba(253,174,107,0.30)", "#e6550d"] : ["rgba(158,202,225,0.35)", "#3182bd"];
  const sh = basinShape(b);
  const name = `BSB (${fmt(mass, 1)} kg)`;
  return [{
    type: "scatter", mode: "lines", name, fill: "toself", fillcolor: filled ? fill : "rgba(0,0,0,0)",
    x: [...sh.fx, ...sh.bx.slice().reverse(), sh.fx[0]], y: [...sh.fy, ...sh.by.slice().reverse(), sh.fy[0]],
    line: { color: line, width: 1.6, dash: filled ? "solid" : "dot" },
    hovertemplate: `${name}<br>CoM X %{x:.3f} m<br>CoM X vel. %{y:.3f} m/s<extra></extra>`,
  }];
}

/** Whether a CoM state (x, v) lies inside a basin: between its backward and forward boundaries. */
function insideBasin(b, x, v) {
  const sh = basinShape(b);
  const hi = interp(sh.fx, sh.fy, x);
  const lo = interp(sh.bx, sh.by, x);
  if (hi === null || lo === null) return null;
  return v <= hi && v >= lo;
}

const clicked = { basin: null };

/** Fig. 9: the BSB in the CoM X / X-velocity plane for 0 kg and the selected mass. */
function fig9(d) {
  const s = d.state;
  const o = d.op3;
  const title = `Fig. 9 · OP3 basin at hip height ${fmt(s.hip_height, 3)} m, ${slLabel(o.basinStep ?? 0)}`;
  if (!o.basins) return emptyFigure(title, "no OP3 results stored");
  const [b0, b] = o.basins;
  const traces = basinOf(b0, 0);
  if (o.mass > 0) traces.push(...basinOf(b, o.mass));
  if (o.basinZ) traces.push(...basinOverlays(s, b, o.basinStep, o.basinZ));
  if (clicked.basin) {
    traces.push({ type: "scatter", mode: "markers", name: "tested state", x: [clicked.basin.x], y: [clicked.basin.v],
      marker: { symbol: "x", size: 12, color: clicked.basin.inside ? "#2da44e" : "#cf222e", line: { width: 2 } },
      hovertemplate: "tested %{x:.3f} m, %{y:.3f} m/s<extra></extra>" });
  }
  return { data: traces, layout: comStateLayout(title) };
}

/* ---------------------------------------------------------------- lifting panels */
/** CoM (x, xdot) of a lifting trajectory; `which` picks the total ("com") or the robot-only CoM. */
function comState(result, which = "com") {
  const tr = result.trajectory;
  const x = tr[which] ?? tr.com;
  const v = tr[`${which}_vel`] ?? tr.com_vel;
  return { x: x.map((r) => r[0]), v: v.map((r) => r[0]), t: tr.t };
}

/** A lifting motion in the CoM state plane, with its standing state (the end of squat-to-stand). */
function trajectoryTraces(result, name, which, style) {
  if (!result.trajectory) return [];
  const c = comState(result, which);
  // meta names the stored result, so a click on the line can show that motion in the 3D view.
  const traces = [{ type: "scatter", mode: "lines", name, x: c.x, y: c.v, customdata: c.t, line: style, meta: result.condition,
    hovertemplate: `${name}<br>t %{customdata:.2f} s<br>CoM X %{x:.3f} m<br>CoM X vel. %{y:.3f} m/s<extra></extra>` }];
  const st = result.standing_state;
  if (st) {
    traces.push({ type: "scatter", mode: "markers", name: `${name}: standing state`, showlegend: false,
      x: [st.com_x], y: [st.com_xdot], marker: { symbol: "star", size: 12, color: style.color, line: { color: "#fff", width: 1 } },
      hovertemplate: `standing state at T<sub>1</sub><br>%{x:.3f} m, %{y:.3f} m/s<br>${st.inside_bsb ? "inside" : "outside"} the BSB<extra></extra>` });
  }
  return traces;
}

/** The end of the first phase (squat-to-stand), where the stored trajectory's phase index changes. */
function phaseEnd(result) {
  const tr = result.trajectory;
  const i = tr?.phase?.findIndex((p) => p > 0) ?? -1;
  return i > 0 ? tr.t[i] : null;
}

function fig10(d) {
  const title = "Fig. 10 · lift-and-hold (0.6 kg) over BSB<sub>(0.6 kg)</sub>";
  const L = d.lifting;
  if (!L) return emptyFigure(title, "no lifting results stored");
  const traces = L.basin6 ? basinOf(L.basin6, 0.6) : [];
  traces.push(...trajectoryTraces(L.hold, "with the BSB constraint", "com", { color: "#111", width: 2.4 }));
  traces.push(...trajectoryTraces(L.holdCop, "with a CoP-margin constraint", "com", { color: COLORS.copMargin, width: 2, dash: "dash" }));
  if (L.basin6 && L.z) traces.push(...basinOverlays(d.state, L.basin6, 0, L.z));
  return { data: traces, layout: comStateLayout(title, LEGEND_BOTTOM_LEFT) };
}

function fig13(d) {
  const title = "Fig. 13 · lift-and-release (0.6 kg) over BSB<sub>(0 kg)</sub>";
  const L = d.lifting;
  if (!L) return emptyFigure(title, "no lifting results stored");
  const traces = [];
  if (L.basin0) traces.push(...basinOf(L.basin0, 0));
  if (L.basin6) traces.push(...basinOf(L.basin6, 0.6, false));
  traces.push(...trajectoryTraces(L.release, "total CoM", "com", { color: "#111", width: 3 }));
  if (L.release.trajectory?.robot_com) {
    traces.push(...trajectoryTraces(L.release, "robot CoM (without the object)", "robot_com", { color: "#6e7781", width: 1.4 }));
  }
  return { data: traces, layout: comStateLayout(title, LEGEND_BOTTOM_LEFT) };
}

function fig11(d) {
  const title = "Fig. 11 · joint trajectories of the lift-and-hold with the BSB constraint";
  const L = d.lifting;
  if (!L) return emptyFigure(title, "no lifting results stored");
  const tr = L.hold.trajectory;
  if (!tr) return emptyFigure(title, "the stored lift-and-hold has no trajectory");
  // The base translations are metres, not joint angles: Fig. 11 shows the rotations.
  const shown = tr.joint_names.map((n, j) => [n, j]).filter(([n]) => n !== "base_x" && n !== "base_z");
  const color = rampOf(shown.map((_, i) => i));
  const traces = shown.map(([n, j], i) => ({ type: "scatter", mode: "lines", name: n, x: tr.t, y: tr.q.map((r) => r[j]),
    line: { color: color(i), width: 1.8 }, hovertemplate: `${n}<br>t %{x:.2f} s<br>q %{y:.3f} rad<extra></extra>` }));
  const t1 = phaseEnd(L.hold);
  return { data: traces, layout: layout(title, {
    xaxis: axis("time t (s)"), yaxis: axis("joint angle q (rad)"),
    shapes: t1 ? [vline(t1, "#6e7781", "dash")] : [],
    legend: { ...BASE_LAYOUT.legend, x: 1.01, xanchor: "left", y: 1 }, margin: { ...BASE_LAYOUT.margin, r: 140 } }) };
}

/* ---------------------------------------------------------------- rendering */
/** Panels: element id, section toggle, figure function, and the inputs the figure is built from. When
 * an input changes the figure is rebuilt and compared with the drawn one: a chart whose traces and
 * layout are unchanged apart from its marks only moves the marks, which is far cheaper than a redraw. */
const keys = (...names) => (d) => names.map((k) => d.state[k]);
const REDUCED = ["torque_scale", "bos_scale", "direction", "all_curves"];
const OVERLAYS = ["overlay_lipm", "overlay_cop", "cop_margin"];
const op3Mass = (d) => d.op3?.mass ?? null;
const PANELS = [
  { id: "fig4_torque", section: "show_reduced", fig: (d) => fig4(d, "torque"), inputs: keys(...REDUCED, "mass") },
  { id: "fig4_bos", section: "show_reduced", fig: (d) => fig4(d, "bos"), inputs: keys(...REDUCED, "mass") },
  { id: "fig5", section: "show_reduced", fig: fig5, inputs: keys(...REDUCED, "family", "mass") },
  { id: "bands", section: "show_reduced", fig: bands, inputs: keys(...REDUCED, "family", "mass") },
  { id: "motion", section: "show_reduced", fig: motion, inputs: keys(...REDUCED, "mass") },
  { id: "fig6", section: "show_op3", fig: fig6, inputs: (d) => [op3Mass(d), ...keys("direction", ...OVERLAYS)(d)] },
  { id: "fig7", section: "show_op3", fig: fig7, inputs: (d) => [op3Mass(d), ...keys("direction", "com_y")(d)] },
  { id: "fig9", section: "show_op3", fig: fig9,
    inputs: (d) => [op3Mass(d), clicked.basin, ...keys("hip_height", "step_length", "direction", ...OVERLAYS)(d)] },
  { id: "fig8", section: "show_op3", fig: fig8, inputs: (d) => [op3Mass(d), ...keys("direction")(d)] },
  { id: "fig10", section: "show_lifting", fig: fig10, inputs: keys(...OVERLAYS) },
  { id: "fig13", section: "show_lifting", fig: fig13, inputs: () => [] },
  { id: "fig11", section: "show_lifting", fig: fig11, inputs: () => [] },
];
const PLOT_CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["select2d", "lasso2d", "autoScale2d"],
  toImageButtonOptions: { format: "png", scale: 2 } };
const drawnWith = new Map(); // panel id -> {inputs, base, marks} signatures it was drawn from

// An animation of no duration that redraws only the traces it is given: no axes, legend or margins.
const MOVE_NOW = { mode: "immediate", transition: { duration: 0 }, frame: { duration: 0, redraw: false } };

/** Whether fig's marks lie within the axis ranges the chart is drawn with (plotly's axis objects, as
 * Fig. 9's clicks use them): a mark beyond them takes a redraw, which ranges the axes over it. */
function marksInside(id, fig) {
  const L = $(id)._fullLayout;
  const inside = (ax, values) => {
    const [lo, hi] = ax.range.map(ax.r2l).sort((a, b) => a - b);
    return values.every((v) => v === null || (ax.d2l(v) >= lo && ax.d2l(v) <= hi));
  };
  return fig.data.slice(fig.data.length - fig.marks).every((t) => inside(L[`xaxis${(t.xaxis ?? "x").slice(1)}`], t.x)
    && inside(L[`yaxis${(t.yaxis ?? "y").slice(1)}`], t.y));
}

/** Bring a drawn chart's marks (its last fig.marks traces, see "Marks") to those of `fig`. The marks
 * are scatter traces; the traces of other types (the bars of "bands") go along unchanged. */
function moveMarks(id, fig) {
  const gd = $(id);
  const first = fig.data.length - fig.marks;
  const traces = fig.data.flatMap((t, i) => (i >= first || t.type !== "scatter" ? [i] : []));
  // The marks are drawn when the transition ends; the animation's promise waits one more frame.
  const moved = new Promise((done) => gd.once("plotly_transitioned", done));
  return Promise.race([moved, Plotly.animate(gd, { data: traces.map((i) => fig.data[i]), traces }, MOVE_NOW)]);
}

/* Panels out of sight do not follow a moving slider: they are brought up to date once they come near
 * the viewport, or once the inputs have rested for CATCH_UP_MS, so a drag costs only the charts seen. */
const CATCH_UP_MS = 250;
const NEAR_VIEW = "150px 0px"; // how far above and below the viewport a plot counts as in sight
const nearView = new Set(); // ids of the plots within NEAR_VIEW of the viewport
const stale = new Set(); // ids of the plots left behind by a redraw of the plots in view
let catchUp = null;
const sight = new IntersectionObserver((entries) => {
  let behind = false;
  for (const e of entries) {
    if (e.isIntersecting) nearView.add(e.target.id);
    else nearView.delete(e.target.id);
    behind ||= e.isIntersecting && stale.has(e.target.id);
  }
  if (behind) update();
}, { rootMargin: NEAR_VIEW });

/** Draw the panels from `d`: those near the viewport, or with `everything` all of them. */
async function render(d, everything) {
  const s = d.state;
  const draws = [];
  for (const panel of PANELS) {
    if (!s[panel.section] || $(panel.id).closest("[hidden]")) continue;
    const inputs = JSON.stringify([data.version, panel.inputs(d)]);
    const prev = drawnWith.get(panel.id);
    if (prev?.inputs === inputs) {
      stale.delete(panel.id);
      continue;
    }
    if (!everything && prev && !nearView.has(panel.id)) {
      stale.add(panel.id);
      continue;
    }
    stale.delete(panel.id);
    const fig = panel.fig(d);
    const first = fig.data.length - (fig.marks ?? 0);
    const { title, ...rest } = fig.layout;
    const sig = { inputs, base: JSON.stringify([fig.data.length, fig.data.slice(0, first), rest]),
      marks: JSON.stringify(fig.data.slice(first)), title: JSON.stringify(title) };
    drawnWith.set(panel.id, sig);
    if (prev?.base === sig.base && (prev.marks === sig.marks || marksInside(panel.id, fig))) {
      // A title is redrawn on its own (plotly's cheapest layout edit), marks are moved.
      if (prev.title !== sig.title) draws.push(Plotly.relayout(panel.id, { title }));
      if (prev.marks !== sig.marks) draws.push(moveMarks(panel.id, fig));
      continue;
    }
    draws.push(Plotly.react(panel.id, fig.data, fig.layout, PLOT_CONFIG).then((gd) => {
      // Plotly adds its event API to a div on the first draw, so handlers are bound then.
      if (!prev && CLICKS[panel.id]) gd.on("plotly_click", CLICKS[panel.id]);
    }));
  }
  await Promise.all(draws);
  return draws.length;
}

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
  if (d.op3?.masses.length && !sameValue(d.op3.mass, s.mass)) parts.push(`OP3 panels show the nearest stored mass, ${fmt(d.op3.mass, 2)} kg.`);
  $("condition_state").textContent = parts.join(" ");
}

let lastData = null;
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
  const drawn = await render(d, everything);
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

/* ---------------------------------------------------------------- solve queue */
const jobs = new Map(); // id -> job row

const reducedJobCondition = (s) => ({ torque_scale: round(s.torque_scale), bos_scale: round(s.bos_scale), direction: s.direction });
const jobFor = (cond) => [...jobs.values()].find((j) => JSON.stringify(j.condition) === JSON.stringify(cond)
  && (j.state === "queued" || j.state === "running"));

/** Queue the selected reduced sweep when it is not stored (and not queued already). */
async function queueIfMissing() {
  const s = readState();
  if (catalogue.reduced.has(reducedKey(s.torque_scale, s.bos_scale, s.direction))) return;
  const condition = reducedJobCondition(s);
  if (jobFor(condition)) return;
  try {
    const r = await postJSON("/api/solves", { model: "reduced", sweep: true, condition });
    if (r.id === null || r.state === "done") { await refreshStored(); return; }
    if (r.state === "failed") { reportError(new Error(`that sweep failed before: ${r.error ?? ""}`)); return; }
    // A job another page queued first is shared, but only its owner may cancel it.
    jobs.set(r.id, { id: r.id, state: r.state, progress: 0, condition, mine: Boolean(r.owner_secret), label: scaleLabel({ ts: condition.torque_scale, bs: condition.bos_scale }) });
    drawJobs();
    pollJob(r.id);
  } catch (err) {
    reportError(err);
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
    describe(readState(), lastData ?? { state: readState() });
  }
  if (job.state === "done") await refreshStored();
}

/** New results exist: re-read the catalogue and drop cached curves so panels redraw with them. */
async function refreshStored() {
  for (const url of [...cache.keys()]) if (!url.startsWith("/api/bsb/point")) cache.delete(url);
  await loadCatalogue(true);
  data.version += 1;
  update();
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
        .then((row) => { j.state = row.state; drawJobs(); }).catch(reportError));
      li.append(cancel);
    }
    return li;
  }));
}

/* ---------------------------------------------------------------- 3D view */
let viewerInfo = null;
// The 3D view starts loading once every panel is drawn: viser's start (its scripts, and WebGL shaders
// compiled on the CPU where there is no GPU) shares the page's main thread and held the charts back by
// seconds. Its panel keeps its place meanwhile.
let viewerMayLoad = false;

async function selectMotion(model, condition) {
  if (!viewerInfo) return;
  try {
    const r = await postJSON(`/api/viewer/select?view=${VIEW_KEY}`, { model, condition });
    const c = r.selected?.condition ?? condition;
    $("viewer_selected").textContent = {
      reduced: () => `· reduced, τ ${fmt(c.torque_scale)}, BoS ${fmt(c.bos_scale)}, ${fmt(c.mass)} kg, ${c.direction}`,
      op3: () => `· OP3, ${fmt(c.mass)} kg, hip ${fmt(c.hip_height, 4)} m, sl ${fmt(c.step_length, 4)} m, ${c.direction}`,
      lifting: () => `· OP3 lift-and-${c.task} with the ${c.constraint} constraint, ${fmt(c.mass)} kg`,
    }[model]();
  } catch (err) {
    $("viewer_selected").textContent = "· that motion is not stored";
  }
}

function selectReduced() {
  const s = readState();
  if (!lastData?.point) return;
  selectMotion("reduced", { model: "reduced", torque_scale: round(s.torque_scale), bos_scale: round(s.bos_scale), mass: round(s.mass), direction: s.direction });
}

async function setupViewer() {
  const info = await getJSON("/api/viewer").catch(() => null);
  viewerInfo = info?.port ? info : null;
}

/* This page's own 3D view: its frame connects to the viewer under a random key, and the page's
 * selections name that key, so other pages' selections and players never move this one. */
const VIEW_KEY = Array.from(crypto.getRandomValues(new Uint8Array(18)),
  (b) => "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_"[b % 64]).join("");

/** The viser server runs on its own port of the same host the page came from; its websocket URL
 * carries the view key (and the token, which the viewer wants wherever writes do). */
const viewerUrl = () => {
  const ws = `${location.protocol === "https:" ? "wss" : "ws"}://${location.hostname}:${viewerInfo.port}`
    + `/view/${VIEW_KEY}${TOKEN ? `?token=${encodeURIComponent(TOKEN)}` : ""}`;
  return `${location.protocol}//${location.hostname}:${viewerInfo.port}/?websocket=${encodeURIComponent(ws)}`;
};

/* ---------------------------------------------------------------- interaction */
function setInputs(values) {
  for (const [k, v] of Object.entries(values)) $(k).value = v;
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
  $("download_csv").addEventListener("click", () => download("csv"));
  $("download_json").addEventListener("click", () => download("json"));
}

/* ---------------------------------------------------------------- downloads */
/** The series drawn in every visible panel, read back from the charts themselves. */
function shownData() {
  const s = readState();
  const panels = [];
  for (const panel of PANELS) {
    const gd = $(panel.id);
    if (!s[panel.section] || !gd.data || gd.closest("[hidden]")) continue;
    const L = gd.layout;
    const text = (t) => (typeof t === "string" ? t : t?.text ?? "").replace(/<[^>]+>/g, "");
    // Traces without hover are drawing aids (the selected-mass lines, legend and colour bar stand-ins).
    const series = gd.data.filter((t) => t.x && t.y && t.hoverinfo !== "skip").map((t) => {
      const xa = L[`xaxis${(t.xaxis ?? "x").slice(1)}`] ?? L.xaxis;
      const ya = L[`yaxis${(t.yaxis ?? "y").slice(1)}`] ?? L.yaxis;
      return { name: text(t.name), x_label: text(xa?.title), y_label: text(ya?.title), x: Array.from(t.x), y: Array.from(t.y) };
    });
    panels.push({ id: panel.id, title: text(L.title), series });
  }
  return { state: s, url: location.href, panels };
}

function toCsv(shown) {
  const q = (v) => (/[",\n]/.test(String(v)) ? `"${String(v).replace(/"/g, '""')}"` : String(v));
  const lines = ["panel,series,x_label,x,y_label,y"];
  for (const p of shown.panels) {
    for (const t of p.series) {
      t.x.forEach((x, i) => lines.push([p.id, t.name, t.x_label, x ?? "", t.y_label, t.y[i] ?? ""].map(q).join(",")));
    }
  }
  return `${lines.join("\n")}\n`;
}

async function download(format) {
  await update(true); // the panels out of sight may not follow the inputs yet
  const shown = shownData();
  const body = format === "csv" ? toCsv(shown) : JSON.stringify(shown, null, 1);
  const blob = new Blob([body], { type: format === "csv" ? "text/csv" : "application/json" });
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = `bsb-explorer.${format}`;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

/* ---------------------------------------------------------------- start */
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
  for (const panel of PANELS) sight.observe($(panel.id));
  await update(true);
  viewerMayLoad = true;
  showSections(readState());
  queueIfMissing();
  selectReduced();
  document.body.dataset.ready = "1";
  document.dispatchEvent(new CustomEvent("bsb:ready"));
}

window.bsb = { update, shownData, toCsv, insideBasin, readState };
document.addEventListener("DOMContentLoaded", start);

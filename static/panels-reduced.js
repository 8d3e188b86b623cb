/* The reduced-order mechanism's panels: Figs. 4 and 5, the limiting-constraint bands, the selected motion. */
import { BOS_REF, QDOT_MAX, TAU_REF } from "./catalogue.js";
import { pointAt } from "./data.js";
import { ACTIVE_LABEL, axis, BASE_LAYOUT, bsbVsMass, classify, COLORS, emptyFigure, extent, layout, LEGEND_BELOW, massAxis, massLine, rampOf, scaleLabel, SERIES, simulatedPushes } from "./figures.js";
import { fmt, interp, sameValue } from "./util.js";

/** Fig. 4: BSB vs object mass for a family of conditions, with critical/transition markers. */
export function fig4(d, family) {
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
    // A transition mass is drawn where the torque limit does take over above it: where another limit
    // (the joint speed limit, say) binds instead, there is no CoP-to-torque transition to mark.
    const tm = sm.transition_mass;
    if (tm !== null && tm !== undefined && pts.some((p) => p.mass >= tm - 1e-9 && ["torque", "both"].includes(classify(p)))) {
      const together = sm.critical_mass != null && Math.abs(sm.critical_mass - tm) < 0.02;
      trans.x.push(tm); trans.y.push(at(tm));
      trans.text.push(`${scaleLabel(m)}${together ? "<br>(coincides with the critical mass)" : ""}`);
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
  // Concentric glyphs, the square outside the circle, so both read where the two masses coincide.
  traces.push({
    type: "scatter", mode: "markers", name: "transition", x: trans.x, y: trans.y, text: trans.text, cliponaxis: false,
    marker: { symbol: "square-open", size: 17, color: "#111", line: { width: 1.8 } },
    hovertemplate: "transition mass %{x:.3f} kg<br>%{text}<extra></extra>",
  }, {
    type: "scatter", mode: "markers", name: "critical", x: crit.x, y: crit.y, text: crit.text, cliponaxis: false,
    marker: { symbol: "circle-open", size: 9, color: "#111", line: { width: 2 } },
    hovertemplate: "critical mass %{x:.3f} kg<br>peak BSB %{y:.3f} m/s<br>%{text}<extra></extra>",
  });
  // MuJoCo's pushes of the selected condition, where the validation suite simulated it.
  const sims = (d.simulated ?? []).filter((r) => sameValue(r.torque_scale, s.torque_scale) && sameValue(r.bos_scale, s.bos_scale));
  traces.push(...simulatedPushes(sims, (r) => r.mass));
  const pending = !d.selectedStored;
  traces.push(...marks, selectedPoint(s.mass, d.selectedCurve && pointAt(d.selectedCurve, s.mass), pending));
  const extra = { legend: LEGEND_BELOW, margin: { ...BASE_LAYOUT.margin, b: 110 } };
  // A condition still being solved is said so on the chart, not drawn as a BSB of zero.
  if (pending) {
    extra.annotations = [{ text: "selected condition: being solved…", xref: "paper", yref: "paper", x: 0.99, y: 0.02,
      xanchor: "right", yanchor: "bottom", showarrow: false, font: { size: 12, color: "#57606a" }, bgcolor: "#fff" }];
  }
  return { ...bsbVsMass(title, traces, s.direction, extra), marks: marks.length + 1 };
}

/** The selected point, a mark: an open diamond on its curve (a critical circle under it stays seen),
 * a cross on the axis where the stored sweep found no feasible motion, nothing while it is pending. */
function selectedPoint(mass, point, pending) {
  const v = point?.velocity;
  const ok = v !== null && v !== undefined;
  return {
    type: "scatter", mode: "markers", name: "selected", x: [pending ? null : mass], y: [pending ? null : ok ? v : 0], cliponaxis: false,
    marker: ok ? { symbol: "diamond-open", size: 17, color: COLORS.selected, line: { color: COLORS.selected, width: 3 } }
      : { symbol: "x-thin-open", size: 12, color: COLORS.selected, line: { color: COLORS.selected, width: 2.5 } },
    hovertemplate: ok ? "selected: m<sub>object</sub> %{x:.2f} kg<br>BSB %{y:.3f} m/s<extra></extra>"
      : "selected: m<sub>object</sub> %{x:.2f} kg<br>infeasible: no motion stops the robot<extra></extra>",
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
export function fig5(d) {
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
      xaxis: { ...massAxis(), anchor: "y2" },
      yaxis: axis("dH<sub>c</sub>/dt(0) (N·m)", { domain: [0.54, 1] }),
      yaxis2: axis("dL<sub>x</sub>/dt(0) (N)", { domain: [0, 0.44] }),
      legend: LEGEND_BELOW,
      margin: { ...BASE_LAYOUT.margin, b: 118 },
    }),
  };
}

/** Which constraint limits balance at each mass, as coloured bands along the mass axis (Table I). */
export function bands(d) {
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
export function motion(d) {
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
  // A joint's torque (solid) and speed (dotted) share its colour; the CoP is black; the bounds are grey.
  const traces = names.map((n, j) => ({
    type: "scatter", mode: "lines", name: `τ<sub>${j + 1}</sub> / τ<sub>UB</sub>`, x: tr.t, y: tr.tau.map((row) => row[j] / tauUb),
    line: { color: SERIES[j], width: 2 }, hovertemplate: `t %{x:.3f} s<br>τ ${n} %{y:.2f} of the limit<extra></extra>`,
  }));
  for (const c of tr.contacts ?? []) {
    const cop = c.cop.map((v) => (Array.isArray(v) ? v[0] : v));
    traces.push({ type: "scatter", mode: "lines", name: "CoP / (BoS/2)", x: tr.t, y: cop.map((v) => v / halfBos),
      line: { dash: "dash", color: "#000", width: 1.8 }, hovertemplate: "t %{x:.3f} s<br>CoP at %{y:.2f} of the half BoS<extra></extra>" });
  }
  if (tr.qdot) {
    names.forEach((n, j) => traces.push({ type: "scatter", mode: "lines", name: `q̇<sub>${j + 1}</sub> / q̇<sub>max</sub>`,
      x: tr.t, y: tr.qdot.map((row) => row[j] / QDOT_MAX), line: { dash: "dot", width: 1.6, color: SERIES[j] },
      hovertemplate: `t %{x:.3f} s<br>speed ${n} %{y:.2f} of the limit<extra></extra>` }));
  }
  const limit = (y) => ({ type: "line", xref: "paper", x0: 0, x1: 1, y0: y, y1: y, line: { color: COLORS.limit, width: 1.5 } });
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

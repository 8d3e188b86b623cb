/* The OP3 humanoid's panels, Figs. 6 to 9, and the basins and pendulum criteria the lifting panels reuse. */
import { FOOT_LENGTH, G } from "./catalogue.js";
import { axis, BASE_LAYOUT, bsbAxisTitle, bsbVsMass, COLORS, emptyFigure, extent, layout, LEGEND_BELOW, LEGEND_BELOW_WIDE, massLine, RAMP_SCALE, rampOf, SERIES, simulatedPushes } from "./figures.js";
import { fmt, interp, sameValue } from "./util.js";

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
/** The onset CoM height of a validation row's pose: its curve's point at the row's hip height. */
function rowComHeight(o, sl, r) {
  const i = o.masses.findIndex((m) => sameValue(m, r.mass));
  return i < 0 ? null : (o.curves[sl][i].points.find((p) => sameValue(p.hip_height, r.hip_height))?.com_y ?? null);
}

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
      const sims = (o.simulated ?? []).filter((r) => r.com_x === null && sameValue(r.step_length, sl));
      traces.push(...simulatedPushes(sims, (r) => rowComHeight(o, sl, r), { xaxis: ids.x, yaxis: ids.y }, k === 0));
    }
  });
  // The masses are many and ordered, so a colour bar names them better than a legend would.
  traces.push({ type: "scatter", mode: "markers", x: [null], y: [null], showlegend: false, hoverinfo: "skip",
    marker: { color: o.masses, cmin: Math.min(...o.masses), cmax: Math.max(...o.masses), colorscale: RAMP_SCALE, showscale: true,
      colorbar: { title: { text: "m<sub>object</sub> (kg)", side: "right" }, thickness: 12, len: 0.9, x: 1.01 } } });
  // Marks: the selected mass's curve in each subplot.
  const selected = o.masses.indexOf(o.mass);
  if (selected >= 0) o.stepLengths.forEach((_, k) => traces.push(curveTrace(k, selected, true)));
  // Side by side on a wide screen; stacked on a phone, where two y axis titles would collide.
  const narrow = s.narrow;
  const extra = { grid: narrow ? { rows: n, columns: 1, pattern: "independent", ygap: 0.3 } : { rows: 1, columns: n, pattern: "independent" },
    annotations: [] };
  o.stepLengths.forEach((sl, k) => {
    const suffix = k ? String(k + 1) : "";
    extra[`xaxis${suffix}`] = axis(narrow && k < n - 1 ? "" : "CoM Y position (m)");
    extra[`yaxis${suffix}`] = axis(k && !narrow ? "" : yTitle);
    extra.annotations.push({ text: slLabel(sl), showarrow: false, xref: `x${suffix} domain`, yref: `y${suffix} domain`,
      x: 0.02, y: 1.0, xanchor: "left", yanchor: "bottom", font: { size: 11, color: "#57606a" } });
  });
  return { data: traces, marks: selected >= 0 ? n : 0, layout: layout(title, { ...extra, legend: { ...LEGEND_BELOW, y: narrow ? -0.12 : -0.22 },
    margin: { ...BASE_LAYOUT.margin, r: 100, b: 96 } }) };
}

export const fig6 = (d) => op3HeightFigure(d, "Fig. 6 · OP3 BSB vs CoM height for each object mass",
  bsbAxisTitle(d.state.direction), (p) => p.velocity, true);
export const fig8 = (d) => op3HeightFigure(d, "Fig. 8 · centroidal angular momentum rate at the onset vs CoM height",
  "dH<sub>c</sub>/dt(0) (N·m)", (p) => p.momentum_rates?.Hdot ?? null, false);

/** The critical mass of a reading ({critical_mass, critical_mass_interval, critical_mass_interval_open,
 * peak_velocity}) as a marker with a horizontal bar over the masses within 0.5 % of the peak; an open
 * end (the band reaches the last solved mass) is written "≥" / "≤". */
function criticalMark(r, label) {
  const [lo, hi] = r.critical_mass_interval ?? [r.critical_mass, r.critical_mass];
  const [loOpen, hiOpen] = r.critical_mass_interval_open ?? [false, false];
  const band = `${loOpen ? "≤ " : ""}${fmt(lo, 2)}–${hiOpen ? "≥ " : ""}${fmt(hi, 2)} kg`;
  return { x: r.critical_mass, y: r.peak_velocity, minus: r.critical_mass - lo, plus: hi - r.critical_mass,
    text: `${label}<br>within 0.5 % of the peak: ${band}` };
}

/** Fig. 7's caption: each step length's critical masses with the masses within 0.5 % of the peak. */
export function criticalCaption(d) {
  const o = d.op3;
  if (!o?.massCurves) return "";
  const band = (r) => `${fmt(r.critical_mass, 2)} (${fmt(r.critical_mass_interval[0], 2)}–${fmt(r.critical_mass_interval[1], 2)})`;
  const rows = o.stepLengths.map((sl, k) => {
    const c = o.massCurves[k];
    const parts = [];
    if (c.critical_mass !== null && c.critical_mass !== undefined) parts.push(`hip ${fmt(c.condition.hip_height, 4)} m ${band(c)}`);
    const fit = c.com_y_reading;
    if (fit && fit.critical_mass !== null) parts.push(`fit at CoM Y ${fmt(fit.com_y, 3)} m ${band(fit)}`);
    return `${slLabel(sl)}: ${parts.join(", ") || "none"}`;
  });
  return `Critical mass, kg (in brackets: the masses within 0.5 % of the peak BSB). ${rows.join("; ")}.`;
}

/** A trace of critical-mass markers with their 0.5 % bars. */
function criticalTrace(name, marks, symbol) {
  return { type: "scatter", mode: "markers", name, x: marks.map((m) => m.x), y: marks.map((m) => m.y),
    text: marks.map((m) => m.text), marker: { symbol, size: 11, color: "#111", line: { width: 2 } }, cliponaxis: false,
    error_x: { type: "data", symmetric: false, array: marks.map((m) => m.plus), arrayminus: marks.map((m) => m.minus),
      color: "#111", thickness: 1.6, width: 5 },
    hovertemplate: `${name} %{x:.2f} kg<br>%{text}<extra></extra>` };
}

/** Fig. 7: OP3 BSB vs object mass at a CoM height, per step length: the stored sweep of the hip height
 * nearest that height (solid) and the paper's reading, each mass's fit over every hip height (dashed),
 * each with its critical mass and the masses within 0.5 % of its peak. */
export function fig7(d) {
  const s = d.state;
  const o = d.op3;
  const title = `Fig. 7 · OP3 BSB vs object mass at CoM Y = ${fmt(s.com_y, 3)} m`;
  if (!o.stepLengths.length) return emptyFigure(title, "no OP3 results stored");
  const traces = [];
  const sweepMarks = [];
  const fitMarks = [];
  o.stepLengths.forEach((sl, k) => {
    const c = o.massCurves[k];
    const hip = c.condition.hip_height;
    const pts = c.points.filter((p) => p.success !== false && p.velocity !== null);
    const short = sl > 0 ? `sl ${fmt(sl / FOOT_LENGTH, 1)} fl` : "sl 0";
    // A click on the stored sweep plays that mass's motion at the sweep's hip height.
    traces.push({ type: "scatter", mode: "lines+markers", name: `${short}, hip ${fmt(hip, 3)} m`,
      x: pts.map((p) => p.mass), y: pts.map((p) => p.velocity), customdata: pts.map((p) => [p.mass, hip, sl]),
      line: { color: SERIES[k], width: 2.2 }, marker: { size: 5 },
      hovertemplate: "m<sub>object</sub> %{x:.2f} kg<br>BSB %{y:.3f} m/s<br>click: its motion<extra>%{fullData.name}</extra>" });
    if (c.critical_mass !== undefined && c.critical_mass !== null) {
      sweepMarks.push(criticalMark(c, `${slLabel(sl)}, hip ${fmt(hip, 4)} m`));
    }
    const fit = c.com_y_reading;
    const fitted = (fit?.mass_curve ?? []).filter((p) => p.velocity !== null);
    if (fitted.length) {
      traces.push({ type: "scatter", mode: "lines", name: `${short}, fit over hips`,
        x: fitted.map((p) => p.mass), y: fitted.map((p) => p.velocity), line: { color: SERIES[k], width: 1.6, dash: "dash" },
        hovertemplate: "m<sub>object</sub> %{x:.2f} kg<br>BSB %{y:.3f} m/s (fit)<extra>%{fullData.name}</extra>" });
      if (fit.critical_mass !== null) fitMarks.push(criticalMark(fit, `${slLabel(sl)}, fit at CoM Y ${fmt(fit.com_y, 3)} m`));
    }
  });
  traces.push(criticalTrace("critical mass", sweepMarks, "circle-open"));
  if (fitMarks.length) traces.push(criticalTrace("critical mass (fit)", fitMarks, "diamond-open"));
  traces.push(massLine(o.mass, extent(traces.flatMap((t) => t.y))));
  return bsbVsMass(title, traces, s.direction, { legend: LEGEND_BELOW_WIDE, margin: { ...BASE_LAYOUT.margin, b: 96 } });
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
export function basinOverlays(s, b, sl, z) {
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

/** The layout of a chart in the CoM X - X velocity plane (Figs. 9, 10, 13), its legend under the axes. */
export const comStateLayout = (title) => layout(title, {
  xaxis: axis("CoM X position (m)"), yaxis: axis("CoM X velocity (m/s)"), legend: LEGEND_BELOW_WIDE,
  margin: { ...BASE_LAYOUT.margin, b: 104 },
});

/** A basin as one closed polygon: the unloaded one filled blue, a loaded one hatched orange, so where
 * they overlap both still read; `filled` false draws its boundary only. */
export function basinOf(b, mass, filled = true) {
  const loaded = mass > 0;
  const line = loaded ? COLORS.basin : COLORS.basin0;
  const sh = basinShape(b);
  const name = `BSB (${fmt(mass, 2).replace(/0$/, "")} kg)`;
  const area = !filled ? { fillcolor: "rgba(0,0,0,0)" } : loaded
    ? { fillcolor: "rgba(0,0,0,0)", fillpattern: { shape: "/", fgcolor: "rgba(213,94,0,0.55)", size: 9, solidity: 0.12 } }
    : { fillcolor: "rgba(86,180,233,0.28)" };
  return [{
    type: "scatter", mode: "lines", name, fill: "toself", ...area,
    x: [...sh.fx, ...sh.bx.slice().reverse(), sh.fx[0]], y: [...sh.fy, ...sh.by.slice().reverse(), sh.fy[0]],
    line: { color: line, width: 2, dash: filled ? "solid" : "dot" },
    hovertemplate: `${name}<br>CoM X %{x:.3f} m<br>CoM X vel. %{y:.3f} m/s<extra></extra>`,
  }];
}

/** Whether a CoM state (x, v) lies inside a basin: between its backward and forward boundaries. */
export function insideBasin(b, x, v) {
  const sh = basinShape(b);
  const hi = interp(sh.fx, sh.fy, x);
  const lo = interp(sh.bx, sh.by, x);
  if (hi === null || lo === null) return null;
  return v <= hi && v >= lo;
}

export const clicked = { basin: null };

/** Whether a basin has enough solved samples on both sides to be drawn as a region. */
export const basinSampled = (b) => Boolean(b) && ["forward", "backward"]
  .every((k) => (b[k] ?? []).filter((p) => p.velocity !== null && p.velocity !== undefined).length >= 3);

/** Fig. 9: the BSB in the CoM X / X-velocity plane for 0 kg and the selected mass. A basin that is not
 * solved at this pose is said so (and its solve offered under the chart), never drawn empty. */
export function fig9(d) {
  const s = d.state;
  const o = d.op3;
  const title = `Fig. 9 · OP3 basin at hip height ${fmt(s.hip_height, 3)} m, ${slLabel(o.basinStep ?? 0)}`;
  if (!o.basins) return emptyFigure(title, "no OP3 results stored");
  const [b0, b] = o.basins;
  const traces = basinSampled(b0) ? basinOf(b0, 0) : [];
  const loaded = o.mass > 0 && basinSampled(b) ? basinOf(b, o.mass) : [];
  traces.push(...loaded);
  if (o.basinZ && basinSampled(b)) traces.push(...basinOverlays(s, b, o.basinStep, o.basinZ));
  // MuJoCo's pushes from the basin's sampled CoM positions, for the masses drawn.
  const drawn = [0, ...(loaded.length ? [o.mass] : [])];
  const sims = (o.simulated ?? []).filter((r) => r.com_x !== null && sameValue(r.hip_height, s.hip_height)
    && sameValue(r.step_length, o.basinStep ?? 0) && drawn.some((m) => sameValue(m, r.mass)));
  traces.push(...simulatedPushes(sims, (r) => r.com_x));
  if (clicked.basin) {
    traces.push({ type: "scatter", mode: "markers", name: "tested state", x: [clicked.basin.x], y: [clicked.basin.v],
      marker: { symbol: "x", size: 12, color: clicked.basin.inside ? "#2da44e" : "#cf222e", line: { width: 2 } },
      hovertemplate: "tested %{x:.3f} m, %{y:.3f} m/s<extra></extra>" });
  }
  const missing = [[0, b0], [o.mass, b]].filter(([m, x], i) => (i === 0 || m > 0) && !basinSampled(x)).map(([m]) => `${fmt(m, 1)} kg`);
  const job = o.basinJob;
  const layoutOut = comStateLayout(title);
  if (missing.length) {
    const progress = job ? `: solving, ${job.done} of ${job.total} points` : ": press “Solve this basin” below";
    layoutOut.annotations = [{ text: `BSB (${missing.join(", ")}) not solved at this pose${progress}`, xref: "paper", yref: "paper",
      x: 0.5, y: 0.5, showarrow: false, font: { size: 12, color: "#57606a" }, bgcolor: "#fff" }];
  }
  return { data: traces, pinned: loaded, layout: layoutOut };
}

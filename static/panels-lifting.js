/* The lifting tasks' panels: Figs. 10, 11 and 13. */
import { axis, BASE_LAYOUT, emptyFigure, layout, SERIES, vline } from "./figures.js";
import { fmt } from "./util.js";
import { basinOf, basinOverlays, comStateLayout } from "./panels-op3.js";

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

/** The threshold a lifting result was held to at T1: its linearised phase basin over the CoM X it
 * was sampled at (half-planes v <= b0 - n00 x, v >= n10 x - b1, -b3 <= x <= b2). */
function thresholdOf(result, name) {
  const hp = result?.basin?.half_planes;
  if (!hp) return [];
  const [n, b] = [hp.normals, hp.offsets];
  const xs = [-b[3], b[2]];
  const hi = xs.map((x) => b[0] - n[0][0] * x);
  const lo = xs.map((x) => n[1][0] * x - b[1]);
  return [{ type: "scatter", mode: "lines", name, fill: "toself", fillcolor: "rgba(49,130,189,0.18)",
    x: [xs[0], xs[1], xs[1], xs[0], xs[0]], y: [hi[0], hi[1], lo[1], lo[0], hi[0]], line: { color: "#3182bd", width: 1.4 },
    hovertemplate: `${name}<br>CoM X %{x:.3f} m<br>CoM X vel. %{y:.3f} m/s<extra></extra>` }];
}

// Okabe-Ito, as the page's other series: one colour per initial guess.
const GUESS_COLORS = { blend: SERIES[6], "quasi-static": SERIES[2], fast: SERIES[1] };

/** Every optimum a lifting result reports, one line each: colour by initial guess, dash by threshold,
 * width by knot spacing (the chosen one widest). A click plays that optimum in the 3D view. */
function optimaTraces(result, label, dash, which = "com") {
  return (result?.optima ?? []).flatMap((o, k) => {
    if (!o.trajectory?.t?.length) return [];
    const fine = o.knot_spacing === Math.min(...result.optima.map((r) => r.knot_spacing));
    const name = `${label} · ${o.guess} · ${o.intervals} int. · cost ${fmt(o.cost, 3)}`
      + `${o.stabilisation_feasible ? "" : " · not stabilisable"}${o.chosen ? " (chosen)" : ""}`;
    const style = { color: GUESS_COLORS[o.guess] ?? "#6e7781", dash, width: o.chosen ? 3 : fine ? 1.8 : 1.1 };
    const shown = { ...result, trajectory: o.trajectory, condition: { ...result.condition, optimum: k },
      standing_state: { com_x: o.arrival_com_x, com_xdot: o.arrival_com_xdot, inside_bsb: o.inside_basin } };
    return trajectoryTraces(shown, name, which, style);
  });
}

export function fig10(d) {
  const title = "Fig. 10 · lift-and-hold (0.6 kg) over BSB<sub>(0.6 kg)</sub>: every optimum found";
  const L = d.lifting;
  if (!L) return emptyFigure(title, "no lifting results stored");
  const traces = L.basin6 ? basinOf(L.basin6, 0.6) : [];
  traces.push(...thresholdOf(L.hold, "threshold at T1 (stabilisation's BSB)"));
  traces.push(...optimaTraces(L.hold, "BSB", "solid"));
  traces.push(...optimaTraces(L.holdCop, "CoP margin", "dash"));
  if (L.basin6 && L.z) traces.push(...basinOverlays(d.state, L.basin6, 0, L.z));
  return { data: traces, layout: comStateLayout(title) };
}

export function fig13(d) {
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
  return { data: traces, layout: comStateLayout(title) };
}

export function fig11(d) {
  const title = "Fig. 11 · joint trajectories of the lift-and-hold with the BSB constraint";
  const L = d.lifting;
  if (!L) return emptyFigure(title, "no lifting results stored");
  const tr = L.hold.trajectory;
  if (!tr) return emptyFigure(title, "the stored lift-and-hold has no trajectory");
  // The base translations are metres, not joint angles: Fig. 11 shows the rotations.
  const shown = tr.joint_names.map((n, j) => [n, j]).filter(([n]) => n !== "base_x" && n !== "base_z");
  // A left joint and its right twin share a colour, the right one dashed: in a symmetric lift they
  // lie on top of each other, and the dash shows that both are there.
  const joints = [...new Set(shown.map(([n]) => n.replace(/^[lr]_/, "")))];
  const traces = shown.map(([n, j]) => {
    const right = n.startsWith("r_");
    const base = n.replace(/^[lr]_/, "");
    return { type: "scatter", mode: "lines", name: n, x: tr.t, y: tr.q.map((r) => r[j]), legendgroup: base,
      line: { color: SERIES[joints.indexOf(base) % SERIES.length], width: right ? 2.6 : 1.6, dash: right ? "dash" : "solid" },
      hovertemplate: `${n}<br>t %{x:.2f} s<br>q %{y:.3f} rad<extra></extra>` };
  });
  const t1 = phaseEnd(L.hold);
  return { data: traces, layout: layout(title, {
    xaxis: axis("time t (s)"), yaxis: axis("joint angle q (rad)"),
    shapes: t1 ? [vline(t1, "#6e7781", "dash")] : [],
    legend: { ...BASE_LAYOUT.legend, x: 1.01, xanchor: "left", y: 1 }, margin: { ...BASE_LAYOUT.margin, r: 140 } }) };
}

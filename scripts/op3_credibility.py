"""How physically credible the stored OP3 BSBs are (issue 13): one markdown table per run, one column
per step length, read from a results database under the current solver settings.

Run: python scripts/op3_credibility.py [--db precomputed/bsb.sqlite] [--refine 10]

The trunk pitch range is read from every stored solved point of the Fig. 6 sweeps (every hip height
and mass, forward, initial CoM at the BoS centre). For the limits between samples, a subset of them
(`--hip-every`, `--mass-every`) is solved again, warm-started from the stored solution, and the new
solution's trajectory on a grid `--refine` times finer than the NLP's constraint samples
(`op3_bsb.resample`) is re-checked (`analysis.recheck.recheck_op3`): the worst excess of each limit,
where it happens, and the smallest collision clearance where the solve reports one (a model with
collision geometry). Why solve again: the store keeps a solution's decision vector to 4 significant
digits, and the spline rebuilt from those digits is not the solved motion (near t = T its torques
run to several times the limit). A result that carries its own fine-grid re-check (`recheck`,
measured when it was solved) is read from that instead, every point of the grid. The BSB at 0 / 0.6
/ 1.2 kg and the critical mass with its interval within 0.5 % of the peak come from `readings` (at
CoM Y = 0.22 m from the fit over hip heights, and the range over hip heights) over every stored point.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

import numpy as np

from bsb_explorer import paths
from bsb_explorer.analysis.recheck import recheck_op3
from bsb_explorer.conditions import Op3Condition
from bsb_explorer.models import op3
from bsb_explorer.problems import op3_bsb, op3_formulation
from bsb_explorer.problems.op3_settings import HIP_HEIGHTS, STEP_LENGTHS
from bsb_explorer.readings import curve_reading, op3_com_height
from bsb_explorer.store import Store
from bsb_explorer.sweeps_op3 import MASS_GRID

TABLE_MASSES = (0.0, 0.6, 1.2)
CHECKS = {"torque": "torque", "hexagon": "torque-speed hexagon", "speed": "joint speed", "cop": "CoP",
          "friction": "friction", "normal": "normal force"}
"""The limits the table reports (recheck_op3's keys, the contact ones taken over both feet)."""


def worst(checks: dict[str, float | None], key: str) -> float | None:
    """A check over both feet for the contact limits ("cop" is the larger of "<frame> cop"); None
    where the fine grid could not be evaluated (a leg out of reach between samples gives NaN, stored
    as null)."""
    values = [checks[key]] if key in checks else [v for k, v in checks.items() if k.endswith(f" {key}")]
    return None if any(v is None for v in values) else max(values)


def sweep_conditions(step_length: float, hip_every: int = 1, mass_every: int = 1) -> list[Op3Condition]:
    """The Fig. 6 grid of one step length (what `precompute --suite op3` stores), every
    `hip_every`-th hip height and `mass_every`-th mass."""
    return [Op3Condition(mass=m, hip_height=h, step_length=step_length)
            for h in HIP_HEIGHTS[::hip_every] for m in MASS_GRID[::mass_every]]


def recheck_sweeps(store: Store, step_length: float, refine: int, hip_every: int, mass_every: int,
                   progress: Callable[[str], None]) -> dict:
    """The trunk pitch range over every stored solved point of one step length, and the worst excess
    per limit on the fine grid with its condition, the worst collision clearance where the model has
    collision geometry, and how far BSBs solved again lie from the stored ones: from each result's
    own stored re-check where it has one (`recheck`, measured at solve time), else on the subset
    (`hip_every`, `mass_every`) by solving again from the stored solution and re-checking that."""
    pitch = op3.JOINT_NAMES.index("base_pitch")
    lo, hi, stored = math.inf, -math.inf, 0
    for condition in sweep_conditions(step_length):
        result = store.get_result(condition)
        if result is not None and result["success"]:
            q = np.array(result["trajectory"]["q"])[:, pitch]
            lo, hi, stored = min(lo, q.min()), max(hi, q.max()), stored + 1
    excess: dict[str, tuple[float, Op3Condition | None]] = {k: (-math.inf, None) for k in CHECKS}
    collision: tuple[float, Op3Condition | None] = (math.inf, None)
    shift, solved, failed, read, grid = 0.0, 0, 0, 0, 0
    unreached: list[Op3Condition] = []  # whose fine grid leaves a leg's reach
    subset = set(sweep_conditions(step_length, hip_every, mass_every))
    for condition in sweep_conditions(step_length):
        result = store.get_result(condition)
        if result is None or not result["success"]:
            continue
        if "recheck" in result:  # measured at solve time on the fine grid, from the unrounded solution
            checks, checked, grid, read = result["recheck"], result, result["recheck"]["grid_points"], read + 1
        elif condition in subset:
            checked = op3_bsb.solve_op3(condition, result)
            if not checked["success"]:
                failed += 1
                continue
            grid = refine * (len(op3_bsb.problem(step_length, condition.description).times) - 1) + 1
            checks = recheck_op3(condition, op3_bsb.resample(checked, grid))
            shift, solved = max(shift, abs(checked["velocity"] - result["velocity"])), solved + 1
            progress(f"sl {step_length}: {solved} points solved again and re-checked")
        else:
            continue
        if any(worst(checks, key) is None for key in CHECKS):
            unreached.append(condition)
            continue
        for key in CHECKS:
            if worst(checks, key) > excess[key][0]:
                excess[key] = (worst(checks, key), condition)
        clearance = clearance_m(checked)
        if clearance is not None and clearance < collision[0]:
            collision = (clearance, condition)
    return {"excess": excess, "pitch": (lo, hi), "stored": stored, "solved": solved, "failed": failed,
            "read": read, "grid": grid, "shift": shift, "collision": collision, "unreached": unreached}


def clearance_m(result: dict) -> float | None:
    """The smallest collision clearance (m) of a solve's own fine-grid re-check, None where the model
    has no collision geometry (the re-check then has no `collision`)."""
    check = result.get("recheck") or {}
    scale = getattr(op3_formulation, "COLLISION_SCALE", None)
    return None if "collision" not in check or scale is None else -check["collision"] * scale


def bsb_cells(store: Store, step_length: float) -> tuple[list[str], str, str]:
    """The BSB at TABLE_MASSES (CoM Y 0.22 m fit [range over hip heights]), the critical mass at
    CoM Y 0.22 m with its interval, and the range of the per-hip-height critical masses."""
    # every other parameter at its default: forward, the paper's masses (and whatever else a condition names)
    fixed = {k: v for k, v in Op3Condition(step_length=step_length).key().items()
             if k not in ("model", "mass", "hip_height", "com_x")}
    fit = op3_com_height(store, fixed)
    at = {c["mass"]: c["velocity"] for c in fit["mass_curve"]}
    points = store.points("op3", fixed | {"com_x": None}, order_by=("hip_height", "mass"),
                          axes=("hip_height", "mass"))
    bsb = []
    for m in TABLE_MASSES:
        solved = [p["velocity"] for p in points if p["success"] and math.isclose(p["mass"], m, abs_tol=1e-9)]
        value = "-" if at.get(m) is None else f"{at[m]:.3f}"
        bsb.append(f"{value} [{min(solved):.3f}-{max(solved):.3f}]" if solved else value)
    per_height = [curve_reading([p for p in points if p["hip_height"] == h])
                  for h in sorted({p["hip_height"] for p in points})]
    per_height = [r for r in per_height if r["critical_mass"] is not None]
    crit = "none" if fit["critical_mass"] is None else f"{fit['critical_mass']:.3f} ({interval(fit)})"
    spread = "none"
    if per_height:
        masses = [r["critical_mass"] for r in per_height]
        widest = max(r["critical_mass_interval"][1] - r["critical_mass_interval"][0] for r in per_height)
        spread = f"{min(masses):.3f}-{max(masses):.3f} (widest interval {widest:.3f})"
    return bsb, crit, spread


def interval(reading: dict) -> str:
    """A reading's interval, an open end (the band reaching the last solved mass) with <= / >=."""
    (low, high), (low_open, high_open) = reading["critical_mass_interval"], reading["critical_mass_interval_open"]
    return f"{'<= ' if low_open else ''}{low:.3f}-{'>= ' if high_open else ''}{high:.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default=str(paths.shipped_db()))
    parser.add_argument("--refine", type=int, default=10, help="fine grid / constraint samples (default 10)")
    parser.add_argument("--hip-every", type=int, default=2, help="re-solve every n-th hip height (default 2)")
    parser.add_argument("--mass-every", type=int, default=3, help="re-solve every n-th mass (default 3: 0.3 kg)")
    args = parser.parse_args()
    for flag in ("refine", "hip_every", "mass_every"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')}: must be at least 1")
    store = Store(args.db, readonly=True)
    columns = {}
    for sl in STEP_LENGTHS:
        checked = recheck_sweeps(store, sl, args.refine, args.hip_every, args.mass_every,
                                 lambda text: print(text, file=sys.stderr))
        columns[sl] = (checked, *bsb_cells(store, sl))

    def where(c: Op3Condition | None) -> str:
        return "" if c is None else f" (hip {c.hip_height:.4f} m, {c.mass:.1f} kg)"

    def collision(c: dict) -> str:
        if c["collision"][1] is None:
            return "skipped: the model has no collision geometry"
        return f"{1e3 * c['collision'][0]:+.2f} mm{where(c['collision'][1])}"

    rows = [["stored solved points (trunk pitch) / re-checked: stored re-check + solved again (grid points)",
             *(f"{c[0]['stored']} / {c[0]['read']} + {c[0]['solved']} ({c[0]['grid']}), "
               f"{c[0]['failed']} failed again" for c in columns.values())],
            ["re-checked points whose fine grid leaves a leg's reach (left out of the rows below)",
             *(", ".join(f"hip {c.hip_height:.4f} m, {c.mass:.1f} kg" for c in col[0]["unreached"]) or "none"
               for col in columns.values())],
            ["largest change of a BSB solved again from its stored solution (m/s)",
             *(f"{c[0]['shift']:.1e}" for c in columns.values())],
            ["trunk pitch range (rad / deg)", *(f"{c[0]['pitch'][0]:+.2f} to {c[0]['pitch'][1]:+.2f} / "
                                                f"{math.degrees(c[0]['pitch'][0]):+.0f} to "
                                                f"{math.degrees(c[0]['pitch'][1]):+.0f}" for c in columns.values())]]
    for key, label in CHECKS.items():
        rows.append([f"worst {label} excess on the fine grid (% of bound)",
                     *(f"{100 * c[0]['excess'][key][0]:+.2f}{where(c[0]['excess'][key][1])}"
                       for c in columns.values())])
    rows.append(["worst collision clearance on the fine grid", *(collision(c[0]) for c in columns.values())])
    for i, m in enumerate(TABLE_MASSES):
        rows.append([f"BSB at {m} kg (m/s): CoM Y 0.22 m fit [range over hip heights]",
                     *(c[1][i] for c in columns.values())])
    rows.append(["critical mass at CoM Y 0.22 m (kg), interval within 0.5 % of the peak",
                 *(c[2] for c in columns.values())])
    rows.append(["critical mass per hip height, range (kg)", *(c[3] for c in columns.values())])
    header = ["quantity", *(f"sl = {sl:.4f} m" for sl in columns)]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header), *("| " + " | ".join(r) + " |" for r in rows)]
    print("\n".join(lines))


if __name__ == "__main__":
    main()

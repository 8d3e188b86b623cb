"""Validation sweeps: push each condition with k times its BSB for k on a grid, bisect the largest k
that still balances, and tabulate how often the BSB's verdict (inside: k <= 1, a plan exists;
outside: k > 1) agrees with the simulation (balanced or not)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor

from bsb_explorer.simulation.settings import BISECTIONS, K_CEILING, K_GRID

_KEEP = ("outcome", "balanced", "recovered", "reference", "foot_tilt_max", "contact_changes", "settle_time",
         "initial_velocity")


def largest_balancing(simulate: Callable[[float], dict], grid: Iterable[float] = K_GRID,
                      bisections: int = BISECTIONS) -> dict:
    """Simulate the grid, then bisect between the largest balancing k and the next one above it
    (0 below the grid, K_CEILING above it). Outcomes need not be monotonic in k: the limit is read
    above the largest grid push that balanced."""
    runs = {float(k): simulate(float(k)) for k in grid}
    ks = sorted(runs)
    good = [k for k in ks if runs[k]["balanced"]]
    lo = max(good) if good else 0.0
    above = [k for k in ks if k > lo]
    hi = above[0] if above else K_CEILING
    extra = {}
    for _ in range(bisections):
        mid = round(0.5 * (lo + hi), 6)
        extra[mid] = simulate(mid)
        lo, hi = (mid, hi) if extra[mid]["balanced"] else (lo, mid)
    first = runs[ks[0]]
    return {
        "bsb_velocity": first["bsb_velocity"],
        "grid": [{"k": k, **{f: runs[k][f] for f in _KEEP}} for k in ks],
        "bisection": [{"k": k, **{f: r[f] for f in _KEEP}} for k, r in extra.items()],
        "limit": lo, "limit_upper": hi,
    }


def lift_row(result: dict) -> dict:
    """The stored row of one simulated lifting task (`cases.simulate_lift`): its one run, no k."""
    return {"condition": result["condition"], "variant": result["variant"], "bsb_velocity": result["bsb_velocity"],
            "runs": [{"k": None, **{f: result[f] for f in _KEEP}}]}


def confusion(rows: Iterable[dict]) -> dict:
    """BSB verdict (inside: k <= 1) against the simulation (balanced or not), over the grid pushes."""
    table = {"inside": {"balanced": 0, "not_balanced": 0}, "outside": {"balanced": 0, "not_balanced": 0}}
    for row in rows:
        for run in row["grid"]:
            side = "inside" if run["k"] <= 1.0 else "outside"
            table[side]["balanced" if run["balanced"] else "not_balanced"] += 1
    total = sum(v for side in table.values() for v in side.values())
    agree = table["inside"]["balanced"] + table["outside"]["not_balanced"]
    return {**table, "pushes": total, "agreement": agree / total if total else None}


def condition_rows(condition, variants: Iterable[str] = ("ideal",), stored: dict | None = None) -> list[dict]:
    """One row per variant for a reduced or OP3 condition: its BSB solved once (the OP3's is `stored`,
    its stored result, where it has one: `reference.op3_boundary`), each push's plan built once and
    simulated in every variant (the plan does not depend on the variant)."""
    from bsb_explorer.simulation import cases, reference, run

    variants = tuple(variants)
    if condition.model == "reduced":
        from bsb_explorer.problems.reduced_bsb import reduced_problem

        problem = reduced_problem()
        mech = problem.mech
        bsb = problem.solve(condition.torque_scale * mech.tau_ref, condition.bos_scale * mech.bos_ref, condition.mass,
                            condition.direction)
        failed = None if bsb.success else bsb.status
        make_push = lambda k: reference.reduced_push(condition, k, bsb)  # noqa: E731
    else:
        bsb = reference.op3_boundary(condition, stored)
        failed = None if bsb["success"] else bsb["status"]
        make_push = lambda k: reference.op3_push(condition, k, bsb)  # noqa: E731
    if failed is not None:
        return [{"condition": condition.key(), "variant": v, "error": f"no BSB ({failed})"} for v in variants]
    spec = cases.robot(condition)
    pushes: dict[float, object] = {}

    def simulate(variant: str, k: float) -> dict:
        if k not in pushes:
            pushes[k] = make_push(k)
        return run.simulate_push(spec, pushes[k], variant)

    return [{"condition": condition.key(), "variant": v, **largest_balancing(lambda k, v=v: simulate(v, k))}
            for v in variants]


# --- the reduced mechanism ---------------------------------------------------------------------------
def _reduced_point(args: tuple) -> dict:
    from bsb_explorer.conditions import ReducedCondition

    fields, variant = args
    return condition_rows(ReducedCondition(**fields), (variant,))[0]


def reduced_conditions(mass_step: float = 0.25, direction: str = "forward") -> list[dict]:
    """Table I conditions over their feasible masses (`mass_step` apart, from 0)."""
    from bsb_explorer.problems.reduced_bsb import reduced_problem
    from bsb_explorer.sweeps import TABLE1

    problem = reduced_problem()
    mech = problem.mech
    out = []
    for torque, bos in TABLE1:
        mass = 0.0
        while mass <= 10.0:
            if not problem.solve(torque * mech.tau_ref, bos * mech.bos_ref, mass, direction).success:
                break
            out.append({"torque_scale": torque, "bos_scale": bos, "mass": round(mass, 6), "direction": direction})
            mass += mass_step
    return out


def validate_reduced(variant: str = "ideal", mass_step: float = 0.25, workers: int = 1,
                     progress: Callable[[int, int], None] | None = None) -> dict:
    """The reduced validation sweep: rows per condition and the confusion table."""
    jobs = [(fields, variant) for fields in reduced_conditions(mass_step)]
    return _sweep(_reduced_point, jobs, workers, progress)


def _sweep(point: Callable[[tuple], dict], jobs: list[tuple], workers: int,
           progress: Callable[[int, int], None] | None) -> dict:
    rows = []
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            for row in pool.map(point, jobs):
                rows.append(row)
                if progress:
                    progress(len(rows), len(jobs))
    else:
        for job in jobs:
            rows.append(point(job))
            if progress:
                progress(len(rows), len(jobs))
    valid = [r for r in rows if "grid" in r]
    return {"rows": rows, "confusion": confusion(valid)}


# --- the OP3 -------------------------------------------------------------------------------------
OP3_HIP_HEIGHTS = (0.12, 0.155, 0.19)
"""Hip heights of the default OP3 sweep: the ends and the middle of the paper's 0.12-0.19 m."""
OP3_MASSES = (0.0, 0.6, 1.2)
"""Object masses of the default OP3 sweep (kg): unloaded, the paper's lifting mass, a heavy one."""
OP3_STEP_LENGTHS = (0.0, 0.0635)
"""Both of the paper's step lengths: sl = 0 and 0.5 fl."""


def op3_conditions(hip_heights=OP3_HIP_HEIGHTS, masses=OP3_MASSES, step_lengths=OP3_STEP_LENGTHS,
                   direction: str = "forward") -> list[dict]:
    """A grid of OP3 conditions (a subset of Fig. 6's: each point needs OP3 solves for its plans)."""
    return [{"mass": m, "hip_height": h, "step_length": sl, "direction": direction}
            for sl in step_lengths for h in hip_heights for m in masses]


def _op3_point(args: tuple) -> dict:
    from bsb_explorer.conditions import Op3Condition

    fields, variant = args
    return condition_rows(Op3Condition(**fields), (variant,))[0]


def validate_op3(variant: str = "ideal", conditions: list[dict] | None = None, workers: int = 1,
                 progress: Callable[[int, int], None] | None = None) -> dict:
    """The OP3 validation sweep over `conditions` (default `op3_conditions()`)."""
    jobs = [(fields, variant) for fields in (conditions or op3_conditions())]
    return _sweep(_op3_point, jobs, workers, progress)

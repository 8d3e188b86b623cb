"""Sweeps of OP3 BSB points (paper Sec. 7.2, Fig. 6-9) and their post-processing.

A sweep is a list of chains; a chain is a list of conditions solved in order in one worker process,
each point warm-started from the last success before it (continuation along the mass). Chains run
in parallel processes (concurrent.futures); every result goes to `on_result` as it arrives (the
caller stores it), and conditions whose key is in `skip` are not solved again, so an interrupted
sweep resumes where it stopped. Progress is a tqdm bar on stderr.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Sequence
from functools import partial

from tqdm import tqdm

from bsb_explorer.analysis.critical import COM_Y_SAMPLE, mass_curve, reading
from bsb_explorer.conditions import LiftingCondition, Op3Condition, stable_hash, stamp
from bsb_explorer.problems.lifting import solve_task
from bsb_explorer.problems.lifting_settings import STAND_HIP_HEIGHT
from bsb_explorer.problems.op3_bsb import solve_op3, without_multipliers
from bsb_explorer.problems.op3_settings import BASIN_CHAIN_START, BASIN_COM_X, HIP_HEIGHTS, settings

MASS_GRID = tuple(round(0.1 * i, 1) for i in range(16))
"""Object masses of Fig. 6: 0 to 1.5 kg in steps of 0.1 kg."""
BASIN_MASSES = (0.0, 0.6)


def condition_key(condition: Op3Condition) -> str:
    """The key under which a condition counts as done in `skip`."""
    return stable_hash(condition.key())


def solve_chain(chain: Sequence[Op3Condition], progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Solve `chain` in order, each point warm-started from the last success, multipliers included
    (cold where that fails)."""
    results, warm = [], None
    for i, condition in enumerate(chain):
        if progress is not None:
            progress(i, len(chain))
        result = solve_op3(condition, warm, keep_multipliers=True)
        if not result["success"] and warm is not None:  # a continuation step can fall off: retry cold
            cold = solve_op3(condition, keep_multipliers=True)
            result = cold if cold["success"] else result
        if result["success"]:
            warm = result
        results.append(stamp(without_multipliers(result), condition, settings()))
    return results


NEAREST_SCALES = {"mass": MASS_GRID[1] - MASS_GRID[0], "hip_height": HIP_HEIGHTS[1] - HIP_HEIGHTS[0],
                  "com_x": BASIN_COM_X[1] - BASIN_COM_X[0]}
"""How far apart two conditions are, per field, for the start of a queued solve (`nearest_start`): the
stored grid's steps, so a neighbour one step away in mass counts as one step away in CoM X."""


def nearest_start(store, condition: Op3Condition) -> dict:
    """What a queued solve reads from the store (`Family.inputs`): the nearest stored result with
    multipliers of the same step length, direction, mass set and ranges, as `warm` (none: a cold start)."""
    warm = store.nearest_with_duals(condition, NEAREST_SCALES)
    return {} if warm is None else {"warm": warm}


def solve_point(condition: Op3Condition, warm: dict | None = None) -> dict:
    """One point as the job queue solves it: from `warm` (`nearest_start`), cold where that does not
    solve, as a chain's step does. The result names the neighbour it started from (`warm_from`) and
    carries its own multipliers (`duals`), so later solves near it can start from it in turn."""
    result = solve_op3(condition, warm, keep_multipliers=True) if warm is not None else None
    if result is not None and result["success"]:
        return {**without_multipliers(result), "warm_from": warm["condition"]}
    return without_multipliers(solve_op3(condition, keep_multipliers=True))


def run(chains: Iterable[Sequence[Op3Condition]], on_result: Callable[[dict], None] | None = None,
        skip: Iterable[str] = (), workers: int = 2, progress: bool = True) -> list[dict]:
    """Solve every chain on the job queue's local executor (`workers` fresh processes, one chain each
    at a time) and return the results; each chain's go to `on_result` as it ends."""
    from .jobs import LocalExecutor, run_tasks

    done = set(skip)
    todo = [[c for c in chain if condition_key(c) not in done] for chain in chains]
    todo = [chain for chain in todo if chain]
    bar = tqdm(total=sum(map(len, todo)), file=sys.stderr, disable=not progress, unit="NLP")
    results: list[dict] = []

    def collect(i: int, batch: list[dict]) -> None:
        for result in batch:
            results.append(result)
            if on_result is not None:
                on_result(result)
        bar.update(len(batch))

    tasks = [("bsb_explorer.jobs:chain_task", {"model": "op3", "conditions": [c.key() for c in chain]})
             for chain in todo]
    if tasks:
        executor = LocalExecutor(max(1, min(workers, len(tasks))))
        try:
            run_tasks(executor, tasks, collect)
        finally:
            executor.close()
    bar.close()
    return results


def height_chains(step_length: float, direction: str = "forward", description: str = "paper",
                  mass_grid: Sequence[float] = MASS_GRID, hip_heights: Sequence[float] = HIP_HEIGHTS,
                  limits: str = "default") -> list[list[Op3Condition]]:
    """Fig. 6 and 8: one chain per hip height, along the mass."""
    return [[Op3Condition(mass=m, hip_height=h, step_length=step_length, direction=direction, description=description,
                          limits=limits) for m in mass_grid] for h in hip_heights]


def basin_chains(mass: float, description: str = "paper", hip_height: float = 0.19,
                 com_xs: Sequence[float] = BASIN_COM_X, limits: str = "default") -> list[list[Op3Condition]]:
    """Fig. 9: one chain per direction along the initial CoM X, from the end BASIN_CHAIN_START
    names. Started cold at the heel, the backward chain's first two points failed at 0 kg; carried
    there by warm starts from the toe, both solve."""
    xs = sorted(com_xs)
    return [[Op3Condition(mass=mass, hip_height=hip_height, com_x=x, direction=d, description=description,
                          limits=limits)
             for x in (xs if BASIN_CHAIN_START[d] == "heel" else xs[::-1])] for d in ("forward", "backward")]


def sweep_height(step_length: float, direction: str = "forward", description: str = "paper", limits: str = "default",
                 **kwargs) -> dict:
    """Fig. 6-8 for one step length: every point, the mass curve at CoM Y = 0.22 m and its critical
    mass with the interval within 0.5 % of the peak (`analysis.critical.reading`)."""
    points = run(height_chains(step_length, direction, description, limits=limits), **kwargs)
    curve = mass_curve(points)
    fixed = {"model": "op3", "step_length": step_length, "direction": direction, "description": description,
             "limits": limits}
    return {"condition": fixed,
            "points": points,
            "summary": {"mass_curve": curve, "com_y": COM_Y_SAMPLE, **reading(curve),
                        "max_feasible_mass": max((p["condition"]["mass"] for p in points if p["success"]),
                                                 default=None)}}


def sweep_basin(mass: float, description: str = "paper", limits: str = "default", **kwargs) -> dict:
    """Fig. 9 for one object mass: forward and backward boundaries vs initial CoM X at hip 0.19 m."""
    points = run(basin_chains(mass, description, limits=limits), **kwargs)
    by = {d: sorted((p for p in points if p["condition"]["direction"] == d), key=lambda p: p["condition"]["com_x"])
          for d in ("forward", "backward")}
    return {"condition": {"model": "op3", "mass": mass, "hip_height": 0.19, "description": description,
                          "limits": limits},
            "points": points, "forward": by["forward"], "backward": by["backward"]}


def stored_sweep(kind: str, value: float, direction: str = "forward", description: str = "paper",
                 db: str | None = None, workers: int = 2, progress: bool = True, limits: str = "default") -> dict:
    """A Fig. 6-8 height sweep (kind "height", value = step length) or a Fig. 9 basin (kind "basin",
    value = object mass), resumable into the SQLite store at `db` when one is given."""
    on_result: Callable[[dict], None] | None = None
    skip: set[str] = set()
    if db is not None:
        from .store import Store

        store = Store(db)
        chains = (height_chains(value, direction, description, limits=limits) if kind == "height"
                  else basin_chains(value, description, limits=limits))
        skip = {condition_key(c) for chain in chains for c in chain if store.get_result(c) is not None}
        on_result = partial(_store_one, store)

    if kind == "height":
        return sweep_height(value, direction, description, limits, on_result=on_result, skip=skip, workers=workers,
                            progress=progress)
    return sweep_basin(value, description, limits, on_result=on_result, skip=skip, workers=workers, progress=progress)


def _store_one(store, result: dict) -> None:
    store.put_results([result])


def chain_summary(points: Sequence[dict]) -> dict:
    """Summary of one hip height's curve over the mass: critical mass with its interval within 0.5 %
    of the peak (`analysis.critical.reading`), transition and largest feasible mass."""
    ordered = sorted(points, key=lambda p: p["condition"]["mass"])
    good = [p for p in ordered if p["success"]]
    curve = [{"mass": p["condition"]["mass"], "velocity": p["velocity"] if p["success"] else None} for p in ordered]
    saturated = [p["condition"]["mass"] for p in good if p["active"]["torque_t0"]]
    return {**reading(curve), "transition_mass": saturated[0] if saturated else None,
            "max_feasible_mass": good[-1]["condition"]["mass"] if good else None,
            "com_y": good[0].get("com_y") if good else None}


def chain_sweep(fixed: dict, progress: Callable[[int, int], None] | None = None) -> dict:
    """One hip height along the Fig. 6 mass grid, by continuation: a queue job of the op3 suite."""
    fields = {k: v for k, v in fixed.items() if k not in ("model", "mass")}
    points = solve_chain([Op3Condition(**fields, mass=m) for m in MASS_GRID], progress)
    return {"condition": {"model": "op3", **fields}, "points": points, "summary": chain_summary(points)}


def basin_suite() -> list[list[dict]]:
    """The Fig. 9 continuations of the precomputed database: both directions for each of BASIN_MASSES
    (the lifting tasks' thresholds are read from them)."""
    return [[c.key() for c in chain] for mass in BASIN_MASSES for chain in basin_chains(mass)]


def _basin(mass: float, hip_height: float, com_x: Sequence[float], results: dict[str, list[dict]]) -> dict:
    """The basin's BSB points as the lifting tasks read them, from each direction's results in
    `com_x` order: {"mass", "hip_height", "com_x", "forward", "backward", "status", "solve_time_s"}."""
    out = {"mass": round(float(mass), 9), "hip_height": round(float(hip_height), 9),
           "com_x": [round(float(x), 9) for x in com_x], "status": {}, "solve_time_s": 0.0}
    for direction in ("forward", "backward"):
        out[direction] = [r["velocity"] if r["success"] else None for r in results[direction]]
        out["status"][direction] = [r["status"] for r in results[direction]]
        out["solve_time_s"] += sum(r["solve_time_s"] for r in results[direction])
    return out


def solve_basin(mass: float, com_x: Sequence[float] = BASIN_COM_X, hip_height: float = STAND_HIP_HEIGHT) -> dict:
    """Forward and backward BSB velocities (None where infeasible) of the OP3 at `com_x`, each direction
    one continuation along CoM X (`solve_chain`: warm start from the neighbour, cold where that fails)."""
    results = {}
    for chain in basin_chains(mass, hip_height=hip_height, com_xs=com_x):
        # A chain runs from the side with room towards the edge: back to the order of com_x here.
        by_x = {round(r["condition"]["com_x"], 9): r for r in solve_chain(chain)}
        results[chain[0].direction] = [by_x[round(float(x), 9)] for x in com_x]
    return _basin(mass, hip_height, com_x, results)


def stored_basin(store, mass: float, com_x: Sequence[float] = BASIN_COM_X,
                 hip_height: float = STAND_HIP_HEIGHT) -> dict | None:
    """The same points read from `store` (as `basin_suite` stores them), None unless all are there."""
    results = {}
    for chain in basin_chains(mass, hip_height=hip_height, com_xs=com_x):
        stored = {round(c.com_x, 9): store.get_result(c) for c in chain}
        if None in stored.values():
            return None
        results[chain[0].direction] = [stored[round(float(x), 9)] for x in com_x]
    return _basin(mass, hip_height, com_x, results)


def solve_lifting(condition: LiftingCondition) -> dict:
    """The lifting family's solve: one task (paper Sec. 8), its threshold built from its own
    stabilisation phase (`problems.lifting_basin`)."""
    return solve_task(condition.task, condition.mass, condition.constraint)

"""The precomputed validation sweeps (`bsb-explorer precompute --suite simulation`), stored in the
`simulations` table of the database beside the BSBs they check.

Four families of conditions, each built (and re-built after a physics change) on its own with
`--suite simulation-<family>`:
- `reduced`: the paper's Table I rows over their feasible masses (REDUCED_MASS_STEP apart);
- `op3`: OP3_HIP_HEIGHTS x OP3_MASSES for both step lengths (a subset of Fig. 6's grid);
- `basin`: the Fig. 9 basin at hip 0.19 m, BASIN_MASS, both directions, every third CoM X;
- `lifting`: the three stored lifting trajectories (paper Fig. 12).
Every condition is simulated in both variants in one job, so the plans (the expensive part) are
solved once for both. A row is keyed by the settings hash of its family and the simulation's own
(`store.simulation_hash`), so a change of the BSB's physics or of the simulation hides the old rows
and the next build of that family makes them again; rows already stored
under the current hash are skipped, so an interrupted build resumes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed

FAMILIES = ("reduced", "op3", "basin", "lifting")
VARIANTS = ("ideal", "servo")
REDUCED_MASS_STEP = 1.0
"""kg between the masses of each Table I row (0, 1, 2, ... up to the largest feasible)."""
OP3_HIP_HEIGHTS = (0.12, 0.19)
"""The ends of the paper's hip heights: the deep squat and the near-straight stance."""
OP3_MASSES = (0.0, 0.6, 1.2)
"""Unloaded, the paper's lifting mass and a heavy object."""
BASIN_MASS = 0.6
BASIN_EVERY = 3
"""Every third of the basin's 14 CoM X values (5 per direction)."""


def conditions(family: str) -> list[dict]:
    """The condition keys (with "model") of one family of the suite."""
    from bsb_explorer.problems.op3_settings import BASIN_COM_X, STEP_LENGTHS
    from bsb_explorer.simulation import validate

    if family == "reduced":
        return [{"model": "reduced", **c} for c in validate.reduced_conditions(REDUCED_MASS_STEP)]
    if family == "op3":
        return [{"model": "op3", **c} for c in validate.op3_conditions(OP3_HIP_HEIGHTS, OP3_MASSES, STEP_LENGTHS)]
    if family == "basin":
        return [{"model": "op3", "mass": BASIN_MASS, "hip_height": 0.19, "step_length": 0.0,
                 "com_x": round(x, 9), "direction": d}
                for d in ("forward", "backward") for x in BASIN_COM_X[::BASIN_EVERY]]
    if family == "lifting":
        from bsb_explorer.families.lifting import FAMILY

        return [dict(p) for p in FAMILY.points]
    raise ValueError(f"unknown simulation family {family!r}; choose one of {', '.join(FAMILIES)}")


def _missing(store, keys: list[dict]) -> list[dict]:
    """The conditions without a stored row of every variant under the current settings."""
    from bsb_explorer import registry

    have: dict[str, set] = {}
    for model in {k["model"] for k in keys}:
        params = registry.get(model).parameters()
        for row in store.simulations(model):
            have.setdefault(model, set()).add((tuple(row[p] for p in params), row["variant"]))
    out = []
    for key in keys:
        condition = registry.parse_condition(key["model"], key).key()
        values = tuple(condition[p] for p in registry.get(key["model"]).parameters())
        if any((values, v) not in have.get(key["model"], set()) for v in VARIANTS):
            out.append(key)
    return out


def simulate_condition(job: tuple[dict, dict | None]) -> list[dict]:
    """Both variants' rows of one condition (a worker's job): `job` is (condition key, its stored
    result or None), the stored result being the lifting trajectory, or the OP3 BSB pushed against."""
    from bsb_explorer import registry
    from bsb_explorer.simulation import cases, validate

    key, stored = job
    condition = registry.parse_condition(key["model"], key)
    if condition.model == "lifting":
        if stored is None:
            return [{"condition": condition.key(), "variant": v, "error": "no stored lifting result"} for v in VARIANTS]
        try:
            return [validate.lift_row(cases.simulate_lift(condition, stored, v)) for v in VARIANTS]
        except ValueError as err:  # an infeasible task: nothing to track
            return [{"condition": condition.key(), "variant": v, "error": str(err)} for v in VARIANTS]
    return validate.condition_rows(condition, VARIANTS, stored=stored)


def build(store, families: tuple[str, ...] = FAMILIES, workers: int = 1,
          progress: Callable[[int, int], None] | None = None) -> dict:
    """Simulate every missing condition of `families` into `store` (rows written as each condition
    finishes); returns the counts, the wall time and the workers' wall and CPU seconds per family."""
    started = time.perf_counter()
    jobs, family_of = [], []
    for family in families:
        for key in _missing(store, conditions(family)):
            jobs.append((key, _stored(store, key)))
            family_of.append(family)
    seconds, cpu_seconds = dict.fromkeys(families, 0.0), dict.fromkeys(families, 0.0)
    done = 0

    def keep(i: int, rows: list[dict], elapsed: float, cpu: float) -> None:
        nonlocal done
        store.put_simulations(rows)
        seconds[family_of[i]] += elapsed
        cpu_seconds[family_of[i]] += cpu
        done += 1
        if progress:
            progress(done, len(jobs))

    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(workers) as pool:
            futures = {pool.submit(_timed, job): i for i, job in enumerate(jobs)}
            for future in as_completed(futures):
                keep(futures[future], *future.result())
    else:
        for i, job in enumerate(jobs):
            keep(i, *_timed(job))
    return {"families": list(families), "conditions": len(jobs), "wall_s": round(time.perf_counter() - started, 1),
            "worker_s": {f: round(s, 1) for f, s in seconds.items()},
            "worker_cpu_s": {f: round(s, 1) for f, s in cpu_seconds.items()}}


def _timed(job) -> tuple[list[dict], float, float]:
    """The job's rows, its wall time and its CPU time (on a shared machine the two differ widely)."""
    start, cpu = time.perf_counter(), time.process_time()
    rows = simulate_condition(job)
    return rows, time.perf_counter() - start, time.process_time() - cpu


def _stored(store, key: dict) -> dict | None:
    """What a job starts from: the stored lifting trajectory, or the stored OP3 BSB."""
    from bsb_explorer import registry

    if key["model"] == "reduced":
        return None
    return store.get_result(registry.parse_condition(key["model"], key))

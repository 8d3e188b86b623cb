"""The shipped database: every sweep of a suite's grid, solved through the job queue and written with
a manifest.

A suite is a model and the grid of its fixed parameters; each grid point is one sweep job over the
object mass (0.05 kg steps up to the largest feasible mass, refined below the step). The build is
resumable: a sweep whose curve is stored is skipped, and sweeps an interrupted build left queued or
running are picked up again, since the queue is the same durable one the server uses.
"""

from __future__ import annotations

import itertools
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import orjson

from . import paths
from .jobs import JobQueue, make_executor
from .conditions import LiftingCondition
from .models.op3_pose import HIP_HEIGHTS
from .store import ACTIVE_STATES, SCHEMA_VERSION, Store
from .sweeps_op3 import BASIN_MASSES, STEP_LENGTHS, stored_sweep

MASS_STEP = 0.05  # kg; the mass grid of every sweep


def steps(low: float, high: float, step: float) -> list[float]:
    """low, low + step, ..., high, rounded so grid values compare equal to stored ones."""
    return [round(low + i * step, 9) for i in range(round((high - low) / step) + 1)]


@dataclass(frozen=True)
class Suite:
    """One model's precomputed grid: every combination of `grid`'s values is one sweep over mass."""

    model: str
    grid: dict[str, list]

    def sweeps(self) -> list[dict]:
        """The fixed condition of every sweep."""
        names = list(self.grid)
        return [dict(zip(names, values)) for values in itertools.product(*self.grid.values())]


# The op3 suite is one sweep per hip height (paper Fig. 6-8); its basins (Fig. 9) follow the sweeps.
SUITES: dict[str, Suite] = {
    "reduced": Suite("reduced", {
        "torque_scale": steps(0.2, 2.0, 0.1),
        "bos_scale": steps(0.5, 2.0, 0.25),
        "direction": ["forward", "backward"],
    }),
    "op3": Suite("op3", {
        "hip_height": [round(h, 9) for h in HIP_HEIGHTS],
        "step_length": [round(sl, 9) for sl in STEP_LENGTHS],
        "direction": ["forward"],
        "masses": ["paper"],
    }),
}
SUITE_NAMES = ("reduced", "op3", "lifting", "all")
LIFTING = [LiftingCondition(task="hold", constraint="bsb"), LiftingCondition(task="hold", constraint="cop-margin"),
           LiftingCondition(task="release", constraint="bsb")]


def _git(*args: str) -> str | None:
    try:
        run = subprocess.run(["git", "-C", str(paths.PACKAGE.parent), *args], capture_output=True, text=True,
                             timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return run.stdout.strip() if run.returncode == 0 else None


def _progress_bar(total: int, enabled: bool):
    """A tqdm bar on stderr counting sweeps (fractions while they run), or None."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="sweeps", unit="sweep", file=sys.stderr, smoothing=0.05, mininterval=1.0,
                bar_format="{l_bar}{bar}| {n:.1f}/{total} [{elapsed}<{remaining}]")


def precompute(db: str | Path | None = None, suite: str = "reduced", workers: int | None = None,
               dask_scheduler: str | None = None, progress: bool = True) -> dict:
    """Build (or complete) the database of `suite` ("reduced", "op3", "lifting" or "all") at `db`
    (default: the checkout's precomputed/bsb.sqlite) with `workers` local processes or a Dask
    cluster, then write MANIFEST.json beside it; returns the manifest."""
    if suite not in SUITE_NAMES:
        raise ValueError(f"unknown suite {suite!r}; choose one of {', '.join(SUITE_NAMES)}")
    chosen = list(SUITES.values()) if suite == "all" else [SUITES[suite]] if suite in SUITES else []
    db = Path(db) if db is not None else paths.shipped_db()
    started = time.time()
    store = Store(db)
    queue = JobQueue(store)
    grid = [(s.model, fixed) for s in chosen for fixed in s.sweeps()]
    todo = [(model, fixed) for model, fixed in grid if store.curve_summary(model, fixed) is None]
    ids = [queue.submit_sweep(model, fixed)[0]["id"] for model, fixed in todo]
    bar = _progress_bar(len(grid), progress)
    if bar is not None:
        bar.update(len(grid) - len(todo))

    def report(jobs: list[dict]) -> None:
        if bar is None:
            return
        done = len(grid) - len(todo) + sum(j["progress"] if j["state"] in ACTIVE_STATES else 1.0 for j in jobs)
        if done > bar.n:
            bar.update(done - bar.n)  # update(), not refresh(): it honours tqdm's redraw interval

    queue.start(make_executor(workers, dask_scheduler) if ids else None)
    try:
        jobs = queue.wait(ids, progress=report)
    finally:
        queue.stop()
        if bar is not None:
            bar.close()
    if any(s.model == "op3" for s in chosen):
        for mass in BASIN_MASSES:  # resumable: stored points are skipped
            stored_sweep("basin", mass, db=db, workers=workers or 2, progress=progress)
    if suite in ("lifting", "all"):
        # Three trajectory optimisations (paper Sec. 8), solved here: each needs its basin's BSB points,
        # minutes of OP3 solves the first time, longer than a queued job may run.
        from . import engine

        for condition in LIFTING:
            if store.get_result(condition) is None:
                store.put_results([engine.solve(condition)])
    failed = [{"condition": j["payload"]["condition"], "error": j["error"]} for j in jobs if j["state"] != "done"]
    models = [s.model for s in chosen] + (["lifting"] if suite in ("lifting", "all") else [])
    manifest = _manifest(store, chosen, models, len(grid), failed, time.time() - started)
    store.set_meta("build_id", manifest["build_id"])
    store.finalize()
    manifest["size_bytes"] = db.stat().st_size
    (db.parent / paths.MANIFEST_NAME).write_bytes(orjson.dumps(manifest, option=orjson.OPT_INDENT_2))
    store.close()
    return manifest


def _manifest(store: Store, suites: list[Suite], models: list[str], sweeps: int, failed: list[dict],
              seconds: float) -> dict:
    """What was built, from which commit, with which solver settings."""
    counts = store.counts()
    return {
        "build_id": uuid.uuid4().hex,
        "built": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "build_seconds": round(seconds, 1),
        "git_commit": _git("rev-parse", "HEAD"),
        "git_dirty": bool(_git("status", "--porcelain")),
        "schema_version": SCHEMA_VERSION,
        "suites": {s.model: {"grid": s.grid, "mass_step": MASS_STEP} for s in suites},
        "lifting": [c.key() for c in LIFTING],
        "counts": {"sweeps": sweeps, "failed_sweeps": len(failed), "results": counts["results"],
                   "curves": counts["curves"]},
        # what the stored results cost to solve, however many resumed builds they took
        "solve_seconds": {m: round(store.db.execute("SELECT sum(solve_time_s) FROM results WHERE model = ? AND "
                                                    "settings_hash = ?", [m, store.settings(m)[1]]).fetchone()[0] or 0.0, 1)
                          for m in models},
        "failed": failed,
        "solver_settings": {m: store.settings(m)[0] for m in models},
        "settings_hash": {m: store.settings(m)[1] for m in models},
    }

"""The shipped database: every sweep of a suite's grid, solved through the job queue and written with
a manifest.

A suite is a registered family's precomputed grid of fixed parameters (`Family.suite`), the
continuations it needs (`Family.chains`, e.g. the basins) and its single conditions (`Family.points`),
all solved as jobs of the durable queue; each grid point is one sweep job over the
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
from datetime import UTC, datetime
from pathlib import Path

import orjson

from . import paths, registry
from .family import MASS_STEP, Family, resolve
from .jobs import JobQueue, make_executor
from .store import ACTIVE_STATES, SCHEMA_VERSION, Store


@dataclass(frozen=True)
class Suite:
    """One model's precomputed grid: every combination of `grid`'s values is one sweep over mass."""

    model: str
    grid: dict[str, list]

    def sweeps(self) -> list[dict]:
        """The fixed condition of every sweep."""
        names = list(self.grid)
        return [dict(zip(names, values)) for values in itertools.product(*self.grid.values())]


SIMULATION = "simulation"
"""The validation sweeps' suite (`simulation.suite`): all its families, or one as simulation-<family>."""


def suite_names() -> tuple[str, ...]:
    """What `precompute(suite=...)` accepts: every registered family, "all", and the simulation suite
    (whole or one of its families)."""
    from .simulation.suite import FAMILIES

    return (*registry.names(), "all", SIMULATION, *(f"{SIMULATION}-{f}" for f in FAMILIES))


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
               dask_scheduler: str | None = None, progress: bool = True, describe: bool = False) -> dict:
    """Build (or complete) the database of `suite` (a family's name, e.g. "reduced", or "all") at `db`
    (default: the checkout's precomputed/bsb.sqlite) with `workers` local processes or a Dask
    cluster, then write MANIFEST.json beside it; returns the manifest. With `describe` nothing is
    solved: the manifest says what is stored, and lists each sweep, continuation and point that is
    not under "failed" (a build that stopped on a solve that would not end is written up so)."""
    if suite not in suite_names():
        raise ValueError(f"unknown suite {suite!r}; choose one of {', '.join(suite_names())}")
    if suite.startswith(SIMULATION):
        return _simulations(db, suite, workers, progress)
    families = list(registry.families()) if suite == "all" else [registry.get(suite)]
    chosen = [Suite(f.name, f.suite) for f in families if f.suite]
    db = Path(db) if db is not None else paths.shipped_db()
    started = time.time()
    store = Store(db)
    grid = [(s.model, fixed) for s in chosen for fixed in s.sweeps()]
    todo = [(model, fixed) for model, fixed in grid if store.curve_summary(model, fixed) is None]
    chains = _missing_chains(store, families)
    points = _missing_points(store, families)
    if describe:
        failed = ([{"condition": {"model": model, **fixed}, "error": "not stored"} for model, fixed in todo]
                  + [{"condition": [c.key() for c in chain], "error": "not stored"} for chain in chains]
                  + [{"condition": c.key(), "error": "not stored"} for c in points])
        return _write_manifest(store, db, families, chosen, len(grid), failed, time.time() - started)
    queue = JobQueue(store)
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

    queue.start(make_executor(workers, dask_scheduler) if ids or chains or points else None)
    try:
        # first the sweeps and the continuations (the basins), then the single points that read them
        first = ids + [queue.submit_chain(chain)[0]["id"] for chain in chains]
        jobs = queue.wait(first, progress=lambda rows: report([j for j in rows if j["kind"] == "sweep"]))
        jobs += queue.wait([queue.submit_solve(c)[0]["id"] for c in points])
    finally:
        queue.stop()
        if bar is not None:
            bar.close()
    failed = [{"condition": j["payload"].get("condition", j["payload"].get("conditions")), "error": j["error"]}
              for j in jobs if j["state"] != "done"]
    return _write_manifest(store, db, families, chosen, len(grid), failed, time.time() - started)


def _write_manifest(store: Store, db: Path, families: list[Family], chosen: list[Suite], sweeps: int,
                    failed: list[dict], seconds: float) -> dict:
    """Finalize the store and write its MANIFEST.json beside it (`_manifest`); returns the manifest."""
    models = [f.name for f in families if f.suite or f.points]
    manifest = _manifest(store, chosen, [f for f in families if f.points], models, sweeps, failed, seconds)
    manifest_path = db.parent / paths.MANIFEST_NAME
    before = orjson.loads(manifest_path.read_bytes()) if manifest_path.exists() else {}
    if "simulations" in before:  # what the simulation builds recorded stays; its counts are read afresh
        manifest["simulations"] = {**before["simulations"], "counts": store.simulation_counts()}
    store.set_meta("build_id", manifest["build_id"])
    store.finalize()
    manifest["size_bytes"] = db.stat().st_size
    manifest_path.write_bytes(orjson.dumps(manifest, option=orjson.OPT_INDENT_2))
    store.close()
    return manifest


def _simulations(db: str | Path | None, suite: str, workers: int | None, progress: bool) -> dict:
    """Build the missing validation sweeps of `suite` into `db` (which holds the BSBs and lifting
    trajectories they start from) and record what was built under "simulations" in its manifest."""
    from .simulation import suite as simulation

    families = simulation.FAMILIES if suite == SIMULATION else (suite.removeprefix(f"{SIMULATION}-"),)
    db = Path(db) if db is not None else paths.shipped_db()
    store = Store(db)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(desc="simulations", unit="condition", file=sys.stderr)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    try:
        built = simulation.build(store, families, workers or 1, update if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    counts = store.simulation_counts()
    store.close()
    manifest_path = db.parent / paths.MANIFEST_NAME
    manifest = orjson.loads(manifest_path.read_bytes()) if manifest_path.exists() else {}
    manifest["simulations"] = {"counts": counts, "built": datetime.now(UTC).isoformat(timespec="seconds"),
                               "git_commit": _git("rev-parse", "HEAD"), "last_build": built}
    manifest_path.write_bytes(orjson.dumps(manifest, option=orjson.OPT_INDENT_2))
    return manifest


def _missing_chains(store: Store, families: list[Family]) -> list[list]:
    """The families' precomputed continuations (`Family.chains`) with a point not stored yet, once each."""
    out, seen = [], set()
    for family in families:
        for keys in resolve(family.chains)() if family.chains else ():
            chain = [registry.parse_condition(k["model"], k) for k in keys]
            key = tuple(tuple(sorted(c.key().items())) for c in chain)
            if key not in seen and any(store.get_result(c) is None for c in chain):
                seen.add(key)
                out.append(chain)
    return out


def _missing_points(store: Store, families: list[Family]) -> list:
    """The families' single precomputed conditions (`Family.points`) not stored yet."""
    conditions = [family.parse(fields) for family in families for fields in family.points]
    return [c for c in conditions if store.get_result(c) is None]


def _manifest(store: Store, suites: list[Suite], pointed: list[Family], models: list[str], sweeps: int,
              failed: list[dict], seconds: float) -> dict:
    """What was built, from which commit, with which solver settings."""
    counts = store.counts()
    return {
        "build_id": uuid.uuid4().hex,
        "built": datetime.now(UTC).isoformat(timespec="seconds"),
        "build_seconds": round(seconds, 1),
        "git_commit": _git("rev-parse", "HEAD"),
        "git_dirty": bool(_git("status", "--porcelain")),
        "schema_version": SCHEMA_VERSION,
        "suites": {s.model: {"grid": s.grid, "mass_step": MASS_STEP} for s in suites},
        **{f.name: list(f.points) for f in pointed},
        "counts": {"sweeps": sweeps, "failed_sweeps": len(failed), "results": counts["results"],
                   "curves": counts["curves"]},
        # what the stored results cost to solve, however many resumed builds they took
        "solve_seconds": {m: round(store.solve_seconds(m), 1) for m in models},
        "failed": failed,
        "solver_settings": {m: store.settings(m)[0] for m in models},
        "settings_hash": {m: store.settings(m)[1] for m in models},
    }

"""What a problem family is: one kind of NLP result (a robot and a task), declared as data.

A `Family` names its validated condition type, its solver settings as pure data (hashed into every
storage key, so they are known without building an NLP), and where its solver, sweep and read routes
live, as "module:function" import paths: declaring a family imports no solver, and a worker process
(local or Dask) imports only what the job it runs needs. The engine, the queue, the store, the API,
the CLI and the precompute build iterate over the registered families (`bsb_explorer.registry`)
instead of naming them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .conditions import Condition

MASS_STEP = 0.05
"""kg; the object-mass grid of every sweep over the mass, and the mass step the page offers."""


def resolve(target: str) -> Callable[..., Any]:
    """The function a "module:function" import path names."""
    module, _, name = target.partition(":")
    return getattr(importlib.import_module(module), name)


@dataclass(frozen=True)
class Family:
    """One problem family and everything the layers above need to know about it."""

    name: str  # the `model` of its conditions and stored rows
    condition: type[Condition]
    settings: Callable[[], dict]
    """The solver settings of its results, pure data: part of every storage key."""
    solve: str
    """"module:function"(condition, [warm], [**inputs]) -> result dict; never raises for a solver failure."""
    module: str
    """The module whose import registers the family: a worker process imports it to find the family."""
    sweep: str | None = None
    """"module:function"(fixed condition without the mass, progress) -> {"condition", "points", "summary"}."""
    sweep_fields: tuple[str, ...] = ()
    """The fixed condition of a sweep a client may queue over REST (none: sweeps are not offered)."""
    suite: dict[str, list] = field(default_factory=dict)
    """The precomputed grid: one sweep over the mass for every combination of these values."""
    points: tuple[dict, ...] = ()
    """Single conditions the precomputed database holds (without a sweep)."""
    chain: str | None = None
    """"module:function"(conditions, progress) -> results: conditions solved in order by continuation."""
    chains: str | None = None
    """"module:function"() -> [[condition key, ...], ...]: the continuations the precomputed database holds
    (they may be another family's, e.g. the basins the lifting tasks are judged against)."""
    inputs: str | None = None
    """"module:function"(store, condition) -> dict: what a solve reads from the store (a worker has none),
    passed to `solve` as keyword arguments."""
    readings: str | None = None
    """"module:function"(store, rows) -> rows: the family's summary rows as served, given its finished
    sweeps' stored ones: what it reads from the stored points (the OP3's critical mass with its
    interval) and rows read across sweeps (the OP3's critical mass at the paper's CoM height)."""
    routes: str | None = None
    """The module of its read routes (a FastAPI `router`), included by the app."""
    cli_solve: bool = False
    """Whether `bsb-explorer solve` offers it (its fields become --flags)."""
    scene: str | None = None
    """"module:function"(result, trajectory, frames, urdf_for) -> (bodies, sole centres, heel X, toe X):
    how the 3D view draws its motion; `urdf_for(description)` gives an OP3 description (`viewer`)."""
    time_limits: dict[str, float] = field(default_factory=dict)
    """Wall-time limits (s) of its queued jobs by kind ("solve", "sweep", "chain") where the kind's
    default does not fit. Sized to about 10x what a job needs in a fresh worker (imports and NLP build
    included) on the loaded 2-core machine (`benchmarks/limits.py`, docs/BENCHMARKS.md), so a stuck
    solve is cut short where a slow one still finishes; the failure is then remembered."""
    warm_up: str | None = None
    """"module:function"() -> iterator: builds what its on-demand solves use, one piece per step, so a
    served worker (`jobs.LocalExecutor` with warm-up) has it before the first job asks; a job that
    arrives meanwhile waits for one piece at most."""
    constants: Callable[[], dict[str, float]] | None = None
    """The physical constants a client draws its results with (limits, lengths, gravity), pure data:
    `/api/models` serves them, so the page repeats none."""

    def parse(self, fields: dict) -> Condition:
        """`fields` (with or without "model") validated as a condition of this family."""
        return self.condition(**{k: v for k, v in fields.items() if k != "model"})

    def parameters(self) -> tuple[str, ...]:
        """Its condition's parameters, in declaration order (the store's columns and the CSV header)."""
        return tuple(n for n in self.condition.model_fields if n != "model")


def steps(low: float, high: float, step: float) -> list[float]:
    """low, low + step, ..., high, rounded so grid values compare equal to stored ones."""
    return [round(low + i * step, 9) for i in range(round((high - low) / step) + 1)]

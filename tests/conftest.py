"""Shared fixtures: one reduced-order solver per test session (building it takes a fraction of a second),
three solves along one reduced curve, and an empty store."""

import pytest

from bsb_explorer import engine
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.problems.reduced_bsb import reduced_problem
from bsb_explorer.store import Store

CURVE = {"model": "reduced", "torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward"}
"""The reduced curve `curve_solves` lies on."""


@pytest.fixture(scope="session")
def reduced():
    return reduced_problem()


@pytest.fixture(scope="session")
def curve_solves() -> list[dict]:
    """Three real solves along CURVE (milliseconds each once the NLP is built)."""
    return [engine.solve(ReducedCondition(mass=m)) for m in (0.0, 0.5, 1.0)]


@pytest.fixture
def store(tmp_path) -> Store:
    """An empty store in a fresh file."""
    s = Store(tmp_path / "bsb.sqlite")
    yield s
    s.close()

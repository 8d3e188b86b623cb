"""Shared fixtures: one reduced-order solver per test session (building it takes a fraction of a second)."""

import pytest

from bsb_explorer.problems.reduced_bsb import reduced_problem


@pytest.fixture(scope="session")
def reduced():
    return reduced_problem()

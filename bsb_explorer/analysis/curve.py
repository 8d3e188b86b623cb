"""Reading a BSB-versus-mass curve: brackets for the critical, transition and largest feasible masses.

Pure functions over arrays, plus two 1-D searches that take the objective as a callable so that the
caller decides how a mass is solved.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def first_true_bracket(masses: Sequence[float], flags: Sequence[bool]) -> tuple[float, float] | None:
    """(last mass with flag False, first mass with flag True), or None when no flag switches on."""
    for i, flag in enumerate(flags):
        if flag:
            return (masses[i - 1], masses[i]) if i > 0 else None
    return None


def bisect(predicate: Callable[[float], bool], low: float, high: float, steps: int) -> tuple[float, float]:
    """Shrink [low, high] with predicate(low) False and predicate(high) True; returns the last bracket."""
    for _ in range(steps):
        mid = 0.5 * (low + high)
        if predicate(mid):
            high = mid
        else:
            low = mid
    return low, high


def golden_max(objective: Callable[[float], float], low: float, high: float, tol: float) -> tuple[float, float]:
    """Golden-section search for the maximiser of a unimodal `objective` on [low, high] -> (x, f(x))."""
    a, b = low, high
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = objective(c), objective(d)
    while b - a > tol:
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - GOLDEN * (b - a)
            fc = objective(c)
        else:
            a, c, fc = c, d, fd
            d = a + GOLDEN * (b - a)
            fd = objective(d)
    return (c, fc) if fc >= fd else (d, fd)


def spurious_dips(values: Sequence[float | None], rel_tol: float = 1e-3) -> list[int]:
    """Indices of interior points clearly below both neighbours: a sign of a worse local optimum."""
    dips = []
    for i in range(1, len(values) - 1):
        left, mid, right = values[i - 1], values[i], values[i + 1]
        if None in (left, mid, right):
            continue
        if mid < min(left, right) - rel_tol * max(abs(left), abs(right)):
            dips.append(i)
    return dips

"""Clamped uniform B-splines as trajectory parameterisation (the paper's third-order B-splines, Sec. 5).

A joint trajectory is q(t) = sum_i N_i(t) P_i. Everything here is linear in the control points P, so
the basis is evaluated once per discretisation into matrices and the NLP only multiplies.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.interpolate import BSpline


@dataclass(frozen=True)
class UniformBSpline:
    """A clamped B-spline of `degree` with `n_ctrl` control points on [0, duration]."""

    n_ctrl: int
    duration: float
    degree: int = 3

    def __post_init__(self) -> None:
        if self.n_ctrl < self.degree + 1:
            raise ValueError(f"n_ctrl must be at least degree + 1 = {self.degree + 1}")

    @cached_property
    def knots(self) -> np.ndarray:
        inner = np.linspace(0.0, self.duration, self.n_ctrl - self.degree + 1)
        return np.concatenate([[0.0] * self.degree, inner, [self.duration] * self.degree])

    @property
    def breakpoints(self) -> np.ndarray:
        """The distinct knots: the ends of the polynomial pieces."""
        return np.unique(self.knots)

    def sample_times(self, per_interval: int, last: int | None = None) -> np.ndarray:
        """`per_interval` evenly spaced samples in every knot interval (`last` in the final one, if
        given), both ends included once."""
        b = self.breakpoints
        counts = [per_interval] * (len(b) - 2) + [per_interval if last is None else last]
        inner = [np.linspace(b[i], b[i + 1], k + 1)[:-1] for i, k in enumerate(counts)]
        return np.concatenate(inner + [[b[-1]]])

    def basis(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Matrix B (len(t) x n_ctrl) with q^(derivative)(t) = B @ P."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        spline = BSpline(self.knots, np.eye(self.n_ctrl), self.degree)
        return np.atleast_2d((spline.derivative(derivative) if derivative else spline)(t))

    def derivative_hull(self) -> np.ndarray:
        """Matrix D with D @ P the control points of q'(t).

        By the convex-hull property, bounding these bounds q'(t) everywhere on [0, T], not only at samples.
        """
        k, p = self.knots, self.degree
        d = np.zeros((self.n_ctrl - 1, self.n_ctrl))
        for i in range(self.n_ctrl - 1):
            scale = p / (k[i + p + 1] - k[i + 1])
            d[i, i], d[i, i + 1] = -scale, scale
        return d

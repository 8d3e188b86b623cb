"""The critical mass of a BSB-versus-mass curve and how well it is defined (paper Sec. 7.2, Fig. 7).

A curve here is a list of {"mass", "velocity"} in mass order over the grid of a sweep, velocity None
where the solve failed. The critical mass is the peak of |velocity|, refined below the grid by the
parabola through the best point and its two neighbours. Its conditioning is the mass interval over
which |velocity| stays within `BAND` of that peak: the OP3 curves are flat near their peak (well
under 1 % over 0.3 kg), so the interval says how much the single number means.

The interval's ends are found between neighbouring solved masses by linear interpolation, not by a
fit: the curves have a kink where the torque limit starts to bind at the onset (the transition
mass), often next to the peak, and a polynomial across it would round it off. Where the curve is
concave between two samples the chord lies below it, so the interval is then an inner bound. An end
that runs into the last solved mass (or a failed one) is reported as open: the band goes on at least
that far. Pure NumPy, so the read routes may use it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

BAND = 0.005
"""Relative distance below the peak BSB that still counts as the peak (0.5 %)."""
COM_Y_SAMPLE = 0.22
"""CoM height of the paper's mass curve (Fig. 7), m."""


def _solved(curve: Sequence[dict]) -> tuple[np.ndarray, np.ndarray]:
    good = [c for c in curve if c["velocity"] is not None]
    return np.array([c["mass"] for c in good], dtype=float), np.abs([c["velocity"] for c in good]).astype(float)


def peak(curve: Sequence[dict]) -> tuple[float, float] | None:
    """(critical mass, peak |velocity|): the best solved point, refined by the parabola through it
    and its solved neighbours where that parabola is concave (the grid point itself at an end)."""
    masses, speeds = _solved(curve)
    if not masses.size:
        return None
    i = int(np.argmax(speeds))
    if i == 0 or i == masses.size - 1:
        return float(masses[i]), float(speeds[i])
    a, b, c = np.polyfit(masses[i - 1:i + 2], speeds[i - 1:i + 2], 2)
    if a >= 0:
        return float(masses[i]), float(speeds[i])
    m = -b / (2 * a)
    return float(m), float(max(speeds[i], a * m * m + b * m + c))


def _crossing(m0: float, v0: float, m1: float, v1: float, level: float) -> float:
    """Where the chord from (m0, v0) above `level` to (m1, v1) below it crosses `level`."""
    return m0 + (m1 - m0) * (v0 - level) / (v0 - v1)


def peak_interval(curve: Sequence[dict], band: float = BAND) -> dict | None:
    """The interval around the critical mass over which |velocity| >= (1 - band) x peak:
    {"interval": [low, high], "open": [low open, high open]}.
    It is walked outwards from the best solved point along consecutive entries of `curve`; a failed
    entry or the end of the curve stops it (that end is open)."""
    found = peak(curve)
    if found is None:
        return None
    level = (1.0 - band) * found[1]
    masses = [float(c["mass"]) for c in curve]
    speeds = [None if c["velocity"] is None else abs(float(c["velocity"])) for c in curve]
    best = max((i for i, v in enumerate(speeds) if v is not None), key=lambda i: speeds[i])
    ends, open_ = [], []
    for step in (-1, 1):
        i = best
        while 0 <= i + step < len(curve) and speeds[i + step] is not None and speeds[i + step] >= level:
            i += step
        j = i + step
        if 0 <= j < len(curve) and speeds[j] is not None:
            ends.append(_crossing(masses[i], speeds[i], masses[j], speeds[j], level))
            open_.append(False)
        else:
            ends.append(masses[i])
            open_.append(True)
    return {"interval": [min(ends[0], found[0]), max(ends[1], found[0])], "open": open_}


def reading(curve: Sequence[dict], band: float = BAND) -> dict:
    """A curve's critical mass with its conditioning, as summaries carry it: critical_mass,
    critical_mass_interval ([low, high], kg), critical_mass_interval_open ([low, high] open),
    peak_velocity (signed as the curve), all None for a curve with no solved point."""
    found, interval = peak(curve), peak_interval(curve, band)
    if found is None or interval is None:
        return {"critical_mass": None, "critical_mass_interval": None, "critical_mass_interval_open": None,
                "peak_velocity": None}
    sign = np.sign(next(c["velocity"] for c in curve if c["velocity"] is not None)) or 1.0
    return {"critical_mass": found[0], "critical_mass_interval": interval["interval"],
            "critical_mass_interval_open": interval["open"], "peak_velocity": float(sign * found[1])}


def polynomial_fit(x: Sequence[float], y: Sequence[float],
                   degrees: Sequence[int] = (3, 4, 5)) -> np.polynomial.Polynomial:
    """Least-squares polynomial of the degree (3 to 5, as the paper) with the least leave-one-out error."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    best, best_err = None, np.inf
    for degree in degrees:
        if len(x) < degree + 2:
            continue
        err = 0.0
        for i in range(len(x)):
            mask = np.arange(len(x)) != i
            err += (np.polynomial.Polynomial.fit(x[mask], y[mask], degree)(x[i]) - y[i]) ** 2
        if err < best_err:
            best, best_err = np.polynomial.Polynomial.fit(x, y, degree), err
    if best is None:
        raise ValueError("too few points for a cubic fit")
    return best


def mass_curve(points: Sequence[dict], com_y: float = COM_Y_SAMPLE) -> list[dict]:
    """Fig. 7: the BSB at CoM height `com_y` per mass, from each mass's fit of BSB against CoM height
    over the stored hip heights; velocity None for a mass with fewer than 5 solved heights or whose
    solved heights do not reach `com_y` (a fit is not extrapolated). Points are result dicts
    ({"condition": {"mass"}, "success", "com_y", "velocity"})."""
    out = []
    for mass in sorted({p["condition"]["mass"] for p in points}):
        good = [p for p in points if p["condition"]["mass"] == mass and p["success"]]
        ys = [p["com_y"] for p in good]
        if len(good) < 5 or not min(ys) <= com_y <= max(ys):
            out.append({"mass": mass, "velocity": None})
            continue
        fit = polynomial_fit(ys, [p["velocity"] for p in good])
        out.append({"mass": mass, "velocity": float(fit(com_y))})
    return out

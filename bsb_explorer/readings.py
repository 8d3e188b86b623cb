"""The OP3's critical masses as the summary and the read routes serve them, read from the stored
points (read-only, free of the solver): per hip height (one stored sweep over the mass) and at the
paper's CoM height (Fig. 7), where each mass's BSB is a polynomial fit over every stored hip height
of a step length. Each comes with the interval within 0.5 % of its peak (`analysis.critical`).

Both are recomputed from the stored points on every read (the route cache keeps the answer), so a
database whose sweeps were summarised before the interval existed serves it too.
"""

from __future__ import annotations

from collections.abc import Sequence

from . import registry
from .analysis.critical import COM_Y_SAMPLE, mass_curve, reading

ACROSS = "hip_height"
"""The parameter the CoM-height reading runs across (each of its values is one stored sweep)."""
READING_KEYS = ("critical_mass", "critical_mass_interval", "critical_mass_interval_open", "peak_velocity")


def curve_reading(points: Sequence[dict]) -> dict:
    """`analysis.critical.reading` of stored points of one sweep ({"mass", "success", "velocity"})."""
    ordered = sorted(points, key=lambda p: p["mass"])
    return reading([{"mass": p["mass"], "velocity": p["velocity"] if p["success"] else None} for p in ordered])


def _height_points(store, fixed: dict) -> list[dict]:
    """Every stored point of the sweeps over hip height and mass of `fixed` (initial CoM at the BoS centre)."""
    return store.points("op3", {k: v for k, v in fixed.items() if k not in (ACROSS, "mass")} | {"com_x": None},
                        order_by=(ACROSS, "mass"), axes=(ACROSS, "mass", "com_y0"))


def _com_height(points: Sequence[dict], com_y: float) -> dict:
    results = [{"condition": {"mass": p["mass"]}, "success": p["success"], "com_y": p["com_y0"],
                "velocity": p["velocity"]} for p in points]
    curve = mass_curve(results, com_y)
    return {"com_y": com_y, "mass_curve": curve, "hip_heights": len({p[ACROSS] for p in points}), **reading(curve)}


def op3_com_height(store, fixed: dict, com_y: float = COM_Y_SAMPLE) -> dict:
    """The BSB against mass at CoM height `com_y` from the stored sweeps of `fixed` and its critical
    mass with interval: {"com_y", "mass_curve", "hip_heights", **`analysis.critical.reading`}."""
    return _com_height(_height_points(store, fixed), com_y)


def op3_summary_rows(store, rows: Sequence[dict]) -> list[dict]:
    """The OP3's summary rows: each finished sweep's row with its critical mass and interval read
    from its stored points, then per group of sweeps that differ only in hip height one row
    {"reading": "com_y", ...} with the critical mass at the paper's CoM height."""
    names = [n for n in registry.get("op3").parameters() if n not in (ACROSS, "mass")]
    groups: dict[tuple, list[int]] = {}
    for i, row in enumerate(rows):
        groups.setdefault(tuple((n, row.get(n)) for n in names), []).append(i)
    out, across = [dict(r) for r in rows], []
    for key, members in groups.items():
        fixed = {n: v for n, v in key if v is not None}
        if "com_x" in fixed:  # sweeps from another initial CoM X have no CoM-height reading
            continue
        points = _height_points(store, fixed)
        for i in members:
            out[i] |= curve_reading([p for p in points if p[ACROSS] == rows[i][ACROSS]])
        found = _com_height(points, COM_Y_SAMPLE)
        across.append({"model": "op3", **fixed, "reading": "com_y", "com_y": found["com_y"],
                       "hip_heights": found["hip_heights"], **{k: found[k] for k in READING_KEYS}})
    return out + across

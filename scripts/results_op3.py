"""The OP3 tables of docs/RESULTS.md (paper Fig. 6-9), printed as markdown from a results database.

Run: python scripts/results_op3.py [--db precomputed/bsb.sqlite]
Every number is read from stored solves under the current solver settings; Fig. 7 and the critical
masses with their intervals within 0.5 % of the peak come from `readings` (`analysis.critical`) over
those points.
"""

from __future__ import annotations

import argparse
from collections import Counter

from bsb_explorer import paths
from bsb_explorer.problems.op3_settings import STEP_LENGTHS
from bsb_explorer.readings import curve_reading, op3_com_height
from bsb_explorer.store import Store
from bsb_explorer.sweeps_op3 import BASIN_MASSES

TABLE_MASSES = (0.0, 0.3, 0.6, 0.9, 1.2, 1.5)


def _cell(value: float | None, digits: int = 3) -> str:
    return "infeasible" if value is None else f"{value:.{digits}f}"


def _point(point: dict | None) -> str:
    """A basin cell: the stored BSB, its failed status, or that nothing is stored there."""
    if point is None:
        return "not stored"
    return _cell(point["velocity"]) if point["success"] else point["status"]


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]


def ok(point: dict | None) -> bool:
    return point is not None and bool(point["success"])


def height_tables(store: Store, step_length: float) -> list[str]:
    """Fig. 6 (every second hip height), Fig. 7, the critical mass and Fig. 8 (every fourth)."""
    fixed = {"step_length": step_length, "direction": "forward", "description": "paper", "limits": "default",
             "com_x": None}  # None: not the basin's points, which share hip height 0.19 m
    points = store.points("op3", fixed, order_by=("hip_height", "mass"), axes=("hip_height", "mass", "com_y0"))
    at = {(round(p["hip_height"], 4), round(p["mass"], 1)): p for p in points}
    heights = sorted({h for h, _ in at})
    fig6 = [[f"{h:.4f}", _cell(at[(h, 0.0)]["com_y0"], 4),
             *(_cell(at[(h, m)]["velocity"] if ok(at.get((h, m))) else None) for m in TABLE_MASSES)]
            for h in heights[::2]]
    fig8 = [[f"{h:.4f}", *(f"{at[(h, m)]['momentum_rates']['Hdot']:.3f}" if ok(at.get((h, m))) else "-"
                           for m in TABLE_MASSES)] for h in heights[::4]]
    reading = op3_com_height(store, fixed)
    curve = [c for c in reading["mass_curve"] if c["velocity"] is not None]
    title = f"step length {step_length:.4f} m"
    per_height = [[f"{h:.4f}", *critical_cells(curve_reading([p for p in points if round(p["hip_height"], 4) == h]))]
                  for h in heights]
    bump, h, m = smoothness(at, heights)
    return [f"#### Fig. 6: BSB velocity (m/s) vs hip height, {title} (forward)", "",
            *_table(["hip height (m)", "CoM Y at 0 kg (m)", *(f"{m} kg" for m in TABLE_MASSES)], fig6), "",
            f"Largest departure of a stored point from the mean of its two neighbours in hip height: "
            f"{bump:.2e} m/s (hip {h:.4f} m, {m} kg).", "",
            f"Fig. 7 (BSB at CoM Y = {reading['com_y']} m from each mass's polynomial fit over CoM height): "
            + ", ".join(f"{c['mass']} kg: {c['velocity']:.3f}" for c in curve), "",
            f"**Critical mass at CoM Y = {reading['com_y']} m, {title}: "
            + " kg, within 0.5 % of the peak over ".join(critical_cells(reading)[:2]) + " kg**", "",
            f"#### Critical mass per hip height, {title} (the masses within 0.5 % of the peak BSB)", "",
            *_table(["hip height (m)", "critical mass (kg)", "within 0.5 % of the peak (kg)", "peak BSB (m/s)"],
                    per_height), "",
            f"#### Fig. 8: angular momentum rate at onset Hdot_c(0) (N m) vs hip height, {title}", "",
            *_table(["hip height (m)", *(f"{m} kg" for m in TABLE_MASSES)], fig8), ""]


def critical_cells(reading: dict) -> list[str]:
    """A critical mass, its interval (an open end, where the band reaches the last solved mass,
    written with <= / >=) and the peak BSB, as table cells."""
    if reading["critical_mass"] is None:
        return ["none", "-", "-"]
    (low, high), (low_open, high_open) = reading["critical_mass_interval"], reading["critical_mass_interval_open"]
    interval = f"{'<= ' if low_open else ''}{low:.3f} - {'>= ' if high_open else ''}{high:.3f}"
    return [f"{reading['critical_mass']:.3f}", interval, f"{reading['peak_velocity']:.3f}"]


def smoothness(at: dict, heights: list[float]) -> tuple[float, float, float]:
    """The largest |v(h) - (v(h-) + v(h+)) / 2| over solved triples of neighbouring hip heights at
    one mass (a short or stray optimum shows up as a bump), with its hip height and mass."""
    bumps = [(abs(at[(h, m)]["velocity"] - (at[(lo, m)]["velocity"] + at[(hi, m)]["velocity"]) / 2), h, m)
             for lo, h, hi in zip(heights, heights[1:], heights[2:]) for m in sorted({m for _, m in at})
             if all(ok(at.get((x, m))) for x in (lo, h, hi))]
    return max(bumps)


def basin_table(store: Store) -> list[str]:
    """Fig. 9: both boundaries of the basin for each basin mass."""
    columns, com_x = {}, set()
    for mass in BASIN_MASSES:
        for direction in ("backward", "forward"):
            pts = store.points("op3", {"mass": mass, "hip_height": 0.19, "step_length": 0.0, "direction": direction,
                                       "description": "paper", "limits": "default"},
                               order_by="com_x", axes=("com_x",))
            columns[(mass, direction)] = {round(p["com_x"], 4): p for p in pts if p["com_x"] is not None}
            com_x |= set(columns[(mass, direction)])
    rows = [[f"{x:+.4f}", *(_point(c.get(x)) for c in columns.values())] for x in sorted(com_x)]
    return ["#### Fig. 9: basin at hip height 0.19 m, step length 0 (m/s)", "",
            *_table(["CoM X (m)", *(f"{m} kg {d}" for m, d in columns)], rows), ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default=str(paths.shipped_db()))
    args = parser.parse_args()
    store = Store(args.db, readonly=True)
    lines = [line for sl in STEP_LENGTHS for line in height_tables(store, sl)] + basin_table(store)
    points = store.points("op3", {}, order_by="status")
    statuses = Counter(p["status"] for p in points)
    solved = sum(p["success"] for p in points)
    lines.append(f"{sum(statuses.values())} OP3 NLPs, {solved} solved; statuses: {dict(statuses.most_common())}")
    print("\n".join(lines))


if __name__ == "__main__":
    main()

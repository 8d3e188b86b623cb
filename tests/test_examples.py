"""Every numbered example runs to completion and prints what the library computes for it; the REST
examples run against a real server over a copy of the shipped database and print what it stores."""

import re
import subprocess
import sys
from pathlib import Path

import pytest
import queue_helpers

from bsb_explorer import ReducedCondition, solve, sweep_reduced
from bsb_explorer.store import Store, copy_database

EXAMPLES = Path(__file__).parents[1] / "examples"


CURVE = {"torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward"}


def run(name: str, cwd: Path, *args: str) -> str:
    out = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True,
                         timeout=300, cwd=cwd)
    assert out.returncode == 0, out.stderr
    return out.stdout


def number(text: str, label: str) -> float:
    return float(re.search(rf"{label}\D*?([-+]?\d+\.\d+)", text).group(1))


def test_every_example_is_checked_here():
    assert sorted(p.name for p in EXAMPLES.glob("[0-9][0-9]_*.py")) == [
        "01_reduced_point.py", "02_reduced_mass_sweep.py", "03_rest_curve.py", "04_rest_point.py",
        "05_rest_queued_solve.py"]


def test_reduced_point(tmp_path):
    text = run("01_reduced_point.py", tmp_path)
    result = solve(ReducedCondition(torque_scale=1.0, bos_scale=1.0, mass=0.6, direction="forward"))
    assert number(text, "absorb") == pytest.approx(result["velocity"], abs=5e-4)
    assert number(text, "Hdot_c =") == pytest.approx(result["momentum_rates"]["Hdot"], abs=5e-4)
    assert ", ".join(k for k, on in result["active"].items() if on) in text


def test_reduced_mass_sweep(tmp_path):
    text = run("02_reduced_mass_sweep.py", tmp_path)
    summary = sweep_reduced(torque_scale=1.0, bos_scale=1.0, mass_step=0.1)["summary"]
    for label, key in (("critical mass", "critical_mass"), ("peak", "peak_velocity"),
                       ("transition mass", "transition_mass"), ("feasible object mass", "max_feasible_mass")):
        assert number(text, label) == pytest.approx(summary[key], abs=5e-4), label


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """A server with one worker over a copy of the shipped database: (base url, its store)."""
    db = tmp_path_factory.mktemp("rest") / "bsb.sqlite"
    copy_database(Path(__file__).parents[1] / "precomputed" / "bsb.sqlite", db)
    with queue_helpers.serving(db, workers=1) as (base, _, _):
        yield base, Store(db, readonly=True)


def test_rest_curve(server, tmp_path):
    base, store = server
    text = run("03_rest_curve.py", tmp_path, "--url", base)
    curve = store.curve("reduced", {"model": "reduced", **CURVE})
    feasible = [p for p in curve["points"] if p["success"] and p["velocity"] is not None]
    assert f"{len(curve['points'])} stored points, {len(feasible)} feasible" in text
    assert number(text, "largest velocity") == pytest.approx(max(p["velocity"] for p in feasible), abs=5e-5)
    for label, key in (("critical mass", "critical_mass"), ("transition mass", "transition_mass"),
                       ("feasible object mass", "max_feasible_mass")):
        assert number(text, label) == pytest.approx(curve["summary"][key], abs=5e-5), label


def test_rest_point(server, tmp_path):
    base, store = server
    text = run("04_rest_point.py", tmp_path, "--url", base)
    masses = [p["mass"] for p in store.curve("reduced", {"model": "reduced", **CURVE})["points"]]
    assert f"0.62 kg is not stored; {len(masses)} masses are" in text
    nearest = min(masses, key=lambda m: abs(m - 0.62))
    stored = store.get_result(ReducedCondition(**CURVE, mass=nearest))
    assert number(text, "nearest stored mass") == pytest.approx(nearest, abs=5e-5)
    assert number(text, "distance") == pytest.approx(abs(nearest - 0.62), abs=5e-5)
    assert number(text, "BSB velocity there") == pytest.approx(stored["velocity"], abs=5e-5)
    assert f"{len(stored['trajectory']['t'])} samples" in text


def test_rest_queued_solve(server, tmp_path):
    base, store = server
    condition = ReducedCondition(**CURVE, mass=0.333)
    assert store.get_result(condition) is None
    text = run("05_rest_queued_solve.py", tmp_path, "--url", base, "--mass", "0.333", "--timeout", "120")
    stored = store.get_result(condition)
    assert "done; this client's jobs: 1" in text
    assert number(text, "BSB velocity") == pytest.approx(stored["velocity"], abs=5e-5)

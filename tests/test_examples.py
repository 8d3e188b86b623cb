"""Every numbered example runs to completion and prints what the library computes for it."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from bsb_explorer import ReducedCondition, solve, sweep_reduced

EXAMPLES = Path(__file__).parents[1] / "examples"


def run(name: str, cwd: Path) -> str:
    out = subprocess.run([sys.executable, str(EXAMPLES / name)], capture_output=True, text=True, timeout=300,
                         cwd=cwd)
    assert out.returncode == 0, out.stderr
    return out.stdout


def number(text: str, label: str) -> float:
    return float(re.search(rf"{label}\D*?([-+]?\d+\.\d+)", text).group(1))


def test_every_example_is_checked_here():
    assert sorted(p.name for p in EXAMPLES.glob("[0-9][0-9]_*.py")) == ["01_reduced_point.py",
                                                                       "02_reduced_mass_sweep.py"]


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

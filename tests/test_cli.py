"""The command line: JSON documents on stdout, one-line errors naming the argument."""

import json
import subprocess
import sys

import pytest

from bsb_explorer.cli import build_parser, main


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bsb_explorer.cli", *args], capture_output=True, text=True,
                          timeout=120)


def test_solve_json_is_one_document_with_the_contract_keys():
    out = run_cli("solve", "reduced", "--torque-scale", "1", "--bos-scale", "1", "--mass", "0.6", "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    for key in ("velocity", "status", "iterations", "solve_time_s", "active", "momentum_rates", "trajectory"):
        assert key in doc
    assert set(doc["active"]) >= {"torque_t0", "torque_any", "cop", "velocity_limit", "friction"}
    assert set(doc["momentum_rates"]) == {"Hdot", "Ldot_x"}
    assert doc["velocity"] > 0.4


def test_sweep_json(capsys):
    assert main(["sweep", "reduced", "--torque-scale", "0.3", "--bos-scale", "1", "--mass-step", "0.1", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc["summary"]) == {"transition_mass", "analytic_transition_mass", "critical_mass",
                                   "peak_velocity", "max_feasible_mass"}
    assert doc["points"][0]["mass"] == 0.0 and "active" in doc["points"][0]


@pytest.mark.parametrize(
    "args,names",
    [
        (["solve", "reduced", "--mass", "-1"], "--mass"),
        (["solve", "reduced", "--mass", "nan"], "--mass"),
        (["solve", "reduced", "--mass", "1", "--torque-scale", "0"], "--torque-scale"),
        (["solve", "reduced", "--mass", "1", "--bos-scale", "-2"], "--bos-scale"),
        (["solve", "spaceship", "--mass", "1"], "model"),
        (["sweep", "reduced", "--mass-step", "0"], "--mass-step"),
        (["lift", "check-basin", "--task", "hold", "--mass", "-1"], "--mass"),
        (["lift", "hold", "--mass", "nan"], "--mass"),
    ],
)
def test_bad_input_exits_nonzero_with_one_line_naming_the_argument(args, names, capsys):
    if args[1] == "spaceship":  # argparse itself rejects an unknown choice, by exiting
        with pytest.raises(SystemExit) as exited:
            main(args)
        code = exited.value.code
    else:
        code = main(args)
    assert code != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and names in err


def test_every_command_is_documented_in_the_readme():
    from pathlib import Path

    readme = (Path(__file__).parents[1] / "README.md").read_text()
    commands = build_parser()._subparsers._group_actions[0].choices
    for name in commands:
        assert f"bsb-explorer {name}" in readme, name

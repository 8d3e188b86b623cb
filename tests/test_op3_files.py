"""Another OP3 description through --urdf: checked, registered by digest, solved with its own masses."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
from pydantic import ValidationError

from bsb_explorer.conditions import Op3Condition
from bsb_explorer.models import op3, op3_files, op3_pose
from bsb_explorer.problems import op3_bsb

HEAVIER_TRUNK = 0.2  # kg added to the trunk


@pytest.fixture
def data_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("BSB_EXPLORER_DATA", str(tmp_path / "data"))
    return tmp_path


def _heavier(tmp_path) -> tuple[str, float]:
    """The project's description with a heavier trunk, written to a file; (path, trunk mass)."""
    text = op3.planar_urdf("paper")
    body = text.index('<link name="body_link">')
    start = text.index('<mass value="', body) + len('<mass value="')
    end = text.index('"', start)
    mass = float(text[start:end]) + HEAVIER_TRUNK
    path = tmp_path / "heavier.urdf"
    path.write_text(text[:start] + f"{mass:.9g}" + text[end:])
    return str(path), mass


def test_a_registered_file_is_named_by_its_digest_and_loads_with_its_masses(data_dir):
    path, _ = _heavier(data_dir)
    name = op3_files.register(path)
    assert re.fullmatch(r"file-[0-9a-f]{16}", name) and op3_files.register(path) == name
    assert Op3Condition(description=name).description == name
    tree = op3_pose.stance_model(name)[0]
    assert tree.mass == pytest.approx(op3_pose.stance_model("paper")[0].mass + HEAVIER_TRUNK, abs=1e-9)


@pytest.mark.parametrize("edit,message", [
    (lambda t: t.replace("<robot", "<robt", 1), "Pinocchio"),
    (lambda t: t.replace('"r_knee"', '"r_knee_pitch"'), "joints must be"),
    (lambda t: t.replace('link name="r_sole"', 'link name="r_sole_plate"')
                .replace('child link="r_sole"', 'child link="r_sole_plate"'), "frames"),
])
def test_a_file_the_solver_cannot_use_is_refused(data_dir, edit, message):
    path = data_dir / "bad.urdf"
    path.write_text(edit(op3.planar_urdf("paper")))
    with pytest.raises(ValueError, match=message):
        op3_files.register(path)


def test_an_unregistered_name_is_not_a_condition(data_dir):
    with pytest.raises(ValidationError, match="registered"):
        Op3Condition(description="file-0123456789abcdef")
    with pytest.raises(ValidationError):
        Op3Condition(description="../etc/passwd")


def test_cli_solves_with_the_file_and_names_it_in_the_result(data_dir):
    path, _ = _heavier(data_dir)
    env_run = dict(capture_output=True, text=True, timeout=300)
    args = [sys.executable, "-m", "bsb_explorer.cli", "solve", "op3", "--mass", "0.3", "--hip-height", "0.19"]
    out = subprocess.run([*args, "--urdf", path, "--json"], **env_run)
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["success"] and doc["condition"]["description"] == op3_files.register(path)
    paper = op3_bsb.solve_op3(Op3Condition(mass=0.3, hip_height=0.19))
    assert abs(doc["velocity"] - paper["velocity"]) > 1e-4  # 10x the solver's accuracy: the trunk counts
    bad = subprocess.run([*args, "--urdf", str(data_dir / "missing.urdf")], **env_run)
    assert bad.returncode == 2 and bad.stderr.strip().splitlines()[-1].startswith("bsb-explorer solve: --urdf:")

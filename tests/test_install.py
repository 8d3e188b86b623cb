"""The package as a new user gets it: the wheel built from this checkout, installed into a new virtual
environment (nothing from this interpreter's site-packages, dependencies from the package index),
then `bsb-explorer serve` started from an unrelated folder and asked for what the page and a REST
user need. Slow (an install of every dependency) and needs the index: `pytest -m install`, which
.ci/run runs. A quick check in the default run catches the commonest cause of a broken wheel, a
package missing from pyproject's list."""

from __future__ import annotations

import ast
import importlib.metadata
import json
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import tomllib
from contextlib import closing
from pathlib import Path

import httpx
import pytest

from bsb_explorer.livepage import free_port

ROOT = Path(__file__).resolve().parents[1]
CURVE = {"model": "reduced", "torque_scale": 1, "bos_scale": 1, "direction": "forward"}
# A fresh clone's files: the checkout's build outputs (build/, *.egg-info) are left out so that stale
# files from an earlier build cannot slip into the wheel.
NOT_SOURCES = shutil.ignore_patterns(".git", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache",
                                     ".venv", "tmp", "*.sqlite-wal", "*.sqlite-shm")


def run(args: list[str], cwd: Path, timeout_s: float, env: dict[str, str]) -> str:
    """Run `args`, failing the test with the tail of the output when it exits non-zero."""
    done = subprocess.run(args, cwd=cwd, env=env, timeout=timeout_s, capture_output=True, text=True)
    assert done.returncode == 0, f"{args} exited {done.returncode}:\n{(done.stdout + done.stderr)[-4000:]}"
    return done.stdout


def clean_env(tmp: Path) -> dict[str, str]:
    """This environment without what would put another interpreter's packages or this checkout on the
    path; a data folder of the test's own so the user's copy of the database is untouched."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    return {**env, "BSB_EXPLORER_DATA": str(tmp / "data"), "PYTHONNOUSERSITE": "1"}


def stored_summaries() -> list[dict]:
    """The summaries the shipped database holds for CURVE (one per solver-settings hash)."""
    with closing(sqlite3.connect(f"file:{ROOT / 'precomputed' / 'bsb.sqlite'}?mode=ro", uri=True)) as db:
        rows = db.execute("SELECT summary FROM curves WHERE model = ? AND torque_scale = ? AND bos_scale = ?"
                          " AND direction = ?", tuple(CURVE.values())).fetchall()
    return [json.loads(summary) for (summary,) in rows]


def wait_healthy(proc: subprocess.Popen, url: str, log: Path, timeout_s: float = 180) -> dict:
    """/api/health once the server answers; fails with the server's log if it exits or never does."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, f"server exited {proc.returncode}:\n{log.read_text()[-4000:]}"
        try:
            reply = httpx.get(url + "/api/health", timeout=2)
            if reply.status_code == 200:
                return reply.json()
        except httpx.HTTPError:
            pass
        time.sleep(0.5)
    pytest.fail(f"no answer from {url} in {timeout_s} s:\n{log.read_text()[-4000:]}")


def stop(proc: subprocess.Popen) -> None:
    """SIGTERM (uvicorn's clean shutdown), then SIGKILL to the server's whole process group, which
    also ends its solver workers."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(10)


def test_every_package_of_the_source_is_listed_for_the_wheel():
    # pyproject names the packages (static/ and precomputed/ are mapped in, so no discovery); one left
    # out installs a package whose imports fail.
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(init.parent.relative_to(ROOT).parts) for init in (ROOT / "bsb_explorer").rglob("__init__.py")}
    assert found <= listed, sorted(found - listed)


# Modules the package imports only inside the feature that needs them, declared in an extra.
EXTRA_IMPORTS = {"distributed": "dask", "playwright": "test"}
# Import names whose distribution `packages_distributions` cannot name (cmeel-built wheels).
DISTRIBUTIONS = {"pinocchio": "pin"}


def _normal(name: str) -> str:
    """A distribution name as the package index compares them (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirement_name(requirement: str) -> str:
    return _normal(re.split(r"[\s\[<>=!~;]", requirement, maxsplit=1)[0])


def test_every_module_the_package_imports_is_declared():
    # A dependency of a dependency (anyio under starlette) is importable here but no promise: an
    # upgrade of the direct dependency can drop it and a fresh install then fails.
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    declared = {_requirement_name(r) for r in project["dependencies"]}
    extras = {name: {_requirement_name(r) for r in reqs} for name, reqs in project["optional-dependencies"].items()}
    providers = importlib.metadata.packages_distributions()
    imported: dict[str, str] = {}
    for path in (ROOT / "bsb_explorer").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                modules = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules = [node.module]
            else:
                continue
            for module in modules:
                top = module.split(".")[0]
                if top not in sys.stdlib_module_names and top != "bsb_explorer":
                    imported.setdefault(top, str(path.relative_to(ROOT)))
    undeclared = []
    for top, where in sorted(imported.items()):
        names = {_normal(DISTRIBUTIONS.get(top, top))} | {_normal(d) for d in providers.get(top, [])}
        allowed = extras[EXTRA_IMPORTS[top]] if top in EXTRA_IMPORTS else declared
        if not names & allowed:
            undeclared.append(f"{top} ({where})")
    assert not undeclared, undeclared


@pytest.mark.install
def test_the_wheel_installs_into_a_new_venv_and_serves_page_plotly_curve_and_docs(tmp_path):
    env = clean_env(tmp_path)
    src = shutil.copytree(ROOT, tmp_path / "src", ignore=NOT_SOURCES)
    venv = tmp_path / "venv"
    python, serve = venv / "bin" / "python", venv / "bin" / "bsb-explorer"
    run([sys.executable, "-m", "venv", str(venv)], tmp_path, 120, env)
    run([str(python), "-m", "pip", "wheel", "--no-deps", "-w", str(tmp_path / "wheels"), str(src)],
        tmp_path, 600, env)
    (wheel,) = (tmp_path / "wheels").glob("bsb_explorer-*.whl")
    run([str(python), "-m", "pip", "install", str(wheel)], tmp_path, 1500, env)
    shutil.rmtree(src)  # nothing of a source tree is left to import from

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = json.loads(run([str(python), "-c", "import json, sys, bsb_explorer, plotly; print(json.dumps("
                            "[bsb_explorer.__file__, plotly.__file__, sys.path]))"], elsewhere, 60, env))
    assert all(Path(f).is_relative_to(venv) for f in where[:2]), where
    assert not any(p and Path(p).resolve().is_relative_to(ROOT) for p in where[2]), where[2]

    port, viewer_port = free_port(), free_port()
    url = f"http://127.0.0.1:{port}"
    log = tmp_path / "serve.log"
    with open(log, "w") as out:
        proc = subprocess.Popen([str(serve), "serve", "--port", str(port), "--viewer-port", str(viewer_port),
                                 "--workers", "1"], cwd=elsewhere, env=env, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        health = wait_healthy(proc, url, log)
        assert health["status"] == "ok" and health["results"] > 0, health
        assert (tmp_path / "data" / health["db"]).is_file(), health  # the user copy, made at start

        with httpx.Client(base_url=url, timeout=30) as client:
            page = client.get("/")
            assert page.status_code == 200 and "viewer_frame" in page.text
            (plotly_src,) = re.findall(r'<script src="([^"]*plotly[^"]*)"', page.text)
            js = client.get(plotly_src)
            assert js.status_code == 200 and "javascript" in js.headers["content-type"]
            assert js.content == (Path(where[1]).parent / "package_data" / "plotly.min.js").read_bytes()

            curve = client.get("/api/bsb/curve", params=CURVE)
            assert curve.status_code == 200, curve.text
            assert curve.json()["stored"] and len(curve.json()["points"]) > 10
            assert curve.json()["summary"] in stored_summaries()

            docs = client.get("/docs")
            assets = re.findall(r'(?:src|href)="([^"]+\.(?:js|css|png))"', docs.text)
            assert docs.status_code == 200 and len(assets) >= 2, docs.text
            assert all(a.startswith("/") and not a.startswith("//") for a in assets), assets  # from here
            for asset in assets:
                reply = client.get(asset)
                assert reply.status_code == 200 and len(reply.content) > 1000, asset
            assert "/api/bsb/curve" in client.get("/openapi.json").json()["paths"]

        assert httpx.get(f"http://127.0.0.1:{viewer_port}/", timeout=30).status_code == 200  # the 3D view
    finally:
        stop(proc)

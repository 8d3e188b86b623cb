"""Test-only job kinds and a server launcher for the queue and API tests.

The kinds are registered with `jobs.register_test_kind`, the test hook for jobs that sleep, crash
or hang; the worker processes import this module by name ("queue_helpers"), which works because
pytest puts tests/ on sys.path and spawned workers inherit it. Run as a script, it registers them
and serves: `python tests/queue_helpers.py DB PORT WORKERS [TOKEN_FILE]`.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

from bsb_explorer import jobs

ROOT = Path(__file__).resolve().parents[1]


def sleep(payload: dict, progress) -> dict:
    """Sleep, reporting progress each tenth of the time."""
    for i in range(10):
        time.sleep(payload["seconds"] / 10)
        progress(i + 1, 10)
    return {}


def crash(payload: dict, progress) -> dict:
    """Die the way a segfaulting solver would: no exception, no cleanup."""
    os._exit(3)


def fail(payload: dict, progress) -> dict:
    raise RuntimeError("this task always fails")


WARM_PIECES = 3
_warmed: list[int] = []  # this worker's warm-up pieces done


def warm_up_pieces():
    """A warm-up (`Family.warm_up`) of WARM_PIECES pieces of 0.3 s, recorded in the worker."""
    for i in range(WARM_PIECES):
        time.sleep(0.3)
        _warmed.append(i)
        yield i


def failing_warm_up():
    """A warm-up whose first piece raises."""
    yield from ()
    raise RuntimeError("this warm-up always fails")


def warmed(payload: dict, progress) -> dict:
    """The warm-up pieces this worker has done, and its process id."""
    return {"warmed": list(_warmed), "pid": os.getpid()}


def built_nlps(payload: dict, progress) -> dict:
    """The NLPs this worker has built: the OP3's step lengths, and the reduced solvers."""
    from bsb_explorer.problems import op3_bsb, reduced_bsb

    return {"op3": sorted(key[0] for key in op3_bsb._SOLVERS), "reduced": reduced_bsb._problem.cache_info().currsize}


def register() -> None:
    for name in ("sleep", "crash", "fail"):
        jobs.register_test_kind(name, f"queue_helpers:{name}", timeout_s=30.0)


def start_server(db: Path, port: int, workers: int, token_file: Path | None = None) -> subprocess.Popen:
    """This module as a uvicorn server on 127.0.0.1:`port` (writes needing the token in `token_file`,
    if given), returned once /api/health answers."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    env.pop("BSB_EXPLORER_TOKEN", None)
    args = [str(db), str(port), str(workers), *([str(token_file)] if token_file else [])]
    proc = subprocess.Popen([sys.executable, __file__, *args], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"server exited: {proc.stderr.read().decode()[-2000:]}")
        try:
            if httpx.get(f"http://127.0.0.1:{port}/api/health", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise RuntimeError("server did not start")


@contextmanager
def serving(db: Path, workers: int, token_file: Path | None = None) -> Iterator[tuple[str, int, subprocess.Popen]]:
    """`start_server` on a free port for the block: (base url, port, process)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = start_server(db, port, workers, token_file)
    try:
        yield f"http://127.0.0.1:{port}", port, proc
    finally:
        proc.terminate()
        proc.wait(30)


def wait_for(predicate, timeout_s: float = 30.0, interval_s: float = 0.1):
    """Poll `predicate` until it returns something truthy; returns that."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if value := predicate():
            return value
        time.sleep(interval_s)
    raise TimeoutError("condition not met in time")


if __name__ == "__main__":
    from bsb_explorer.server import serve

    register()
    db, port, workers, *token_file = sys.argv[1:5]
    serve(host="127.0.0.1", port=int(port), viewer_port=None, db=db, workers=int(workers),
          token_file=token_file[0] if token_file else None)

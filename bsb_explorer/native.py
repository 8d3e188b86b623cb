"""CasADi functions as machine code: generated C, compiled once per machine and kept in the cache
folder (`paths.cache_dir`), loaded with `casadi.external`.

CasADi evaluates a function it built by running its instructions in a virtual machine; compiled,
the same instructions run about ten times faster (`problems.sample_derivatives`). Compiling is an
acceleration only: where no C compiler is found, compiling fails or BSB_EXPLORER_NATIVE=0, the
functions are returned as they are and compute the same numbers. `compiled` compiles at once;
`compiled_later` leaves it to a background process and switches once the library is there.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca

from bsb_explorer.paths import cache_dir

FLAGS = ("-O1", "-ffp-contract=off", "-shared", "-fPIC")
"""-O1: timed by compiling one OP3 sample's generated derivatives (1.8 MB of C) with each level, 11.5 s
to compile and 10x the virtual machine's speed; -O2 took 19.7 s for 10-30 % more, -O0 2.3 s for half
the speed of -O1. No fused multiply-adds: the virtual machine rounds every product and sum, so the
compiled code then gives bitwise its numbers (where the target has FMA, compilers fuse by default)."""
COMPILE_TIMEOUT_S = 600.0
_log = logging.getLogger(__name__)
_BACKGROUND: list[subprocess.Popen] = []  # this process's background compiles (`compiled_later`)


def enabled() -> bool:
    """False when BSB_EXPLORER_NATIVE is 0 (the virtual machine then evaluates everything)."""
    return os.environ.get("BSB_EXPLORER_NATIVE", "1") != "0"


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "cc"))


def _target(functions: list[ca.Function], name: str) -> Path:
    """The library's path in the cache folder, keyed by the functions (their serialized form: 0.13 s
    for the reduced SQP's, where generating the C took 0.32 s), the flags and the CasADi version."""
    key = hashlib.sha256(" ".join(FLAGS).encode() + ca.__version__.encode())
    for function in functions:
        key.update(function.serialize().encode())
    return cache_dir() / f"{name}-{key.hexdigest()[:16]}.so"


def _source(functions: list[ca.Function], name: str, folder: str) -> Path:
    """The C source of `functions`, written in `folder`."""
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for function in functions:
        generator.add(function)
    return Path(generator.generate(folder + os.sep))


def _compile(compiler: str, source: Path, target: Path) -> Path | None:
    """Compile `source` into `target` (atomically: processes that compile it at once each see a whole
    file); None, with a warning, where that fails."""
    target.parent.mkdir(parents=True, exist_ok=True)
    staged = target.with_name(f"{target.name}.{os.getpid()}.partial")
    try:
        subprocess.run([compiler, *FLAGS, str(source), "-o", str(staged)], check=True, capture_output=True,
                       timeout=COMPILE_TIMEOUT_S)
    except (OSError, subprocess.SubprocessError) as err:
        _log.warning("compiling %s failed (%s); CasADi's virtual machine evaluates it instead", target.name, err)
        staged.unlink(missing_ok=True)
        return None
    os.replace(staged, target)
    return target


def library(functions: list[ca.Function], name: str) -> Path | None:
    """The shared library of `functions` in the cache folder, compiled now if it is not there; None
    where it cannot be had."""
    compiler = _compiler()
    if not enabled() or compiler is None:
        return None
    target = _target(functions, name)
    if target.exists():
        return target
    with tempfile.TemporaryDirectory() as tmp:
        return _compile(compiler, _source(functions, name, tmp), target)


def compiled(functions: list[ca.Function], name: str) -> list[ca.Function]:
    """`functions` compiled (same names, inputs and outputs), or themselves where that cannot be."""
    path = library(functions, name)
    if path is None:
        return list(functions)
    return [ca.external(f.name(), str(path)) for f in functions]


class Deferred:
    """Functions whose library is compiled in the background (`compiled_later`): `current()` gives
    them compiled once the library is there, and as they are until then."""

    def __init__(self, functions: list[ca.Function], target: Path | None) -> None:
        self._functions, self._target = list(functions), target
        self._fast: list[ca.Function] | None = None

    def current(self) -> list[ca.Function]:
        if self._fast is None and self._target is not None and self._target.exists():
            self._fast = [ca.external(f.name(), str(self._target)) for f in self._functions]
        return self._fast or self._functions


def compiled_later(functions: list[ca.Function], name: str) -> Deferred:
    """`functions`, compiled by a background process if their library is not in the cache folder yet
    (one process per library at a time), so no caller waits for a compile (`Deferred`). For functions
    whose compiled numbers are bitwise the virtual machine's (FLAGS), so switching changes nothing."""
    compiler = _compiler()
    if not enabled() or compiler is None:
        return Deferred(functions, None)
    target = _target(functions, name)
    if not target.exists():
        _compile_in_background(functions, name, target)
    return Deferred(functions, target)


def _compile_in_background(functions: list[ca.Function], name: str, target: Path) -> None:
    """Start `python -m bsb_explorer.native` on the C source of `functions` unless a compile of `target`
    is under way (its lock is younger than COMPILE_TIMEOUT_S) or has failed before (its `.failed`
    note); the source is generated only by the process that starts the compile."""
    lock, failed = target.with_suffix(".compiling"), target.with_suffix(".failed")
    if failed.exists():
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.close(os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        try:
            if time.time() - lock.stat().st_mtime < COMPILE_TIMEOUT_S:
                return
        except FileNotFoundError:  # it just finished
            return
        lock.unlink(missing_ok=True)  # a compile that died: the next caller starts another
        return
    kept = target.with_suffix(".c")
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copyfile(_source(functions, name, tmp), kept)
    _BACKGROUND.append(subprocess.Popen([sys.executable, "-m", "bsb_explorer.native", str(kept), str(target)],
                                        start_new_session=True, stdin=subprocess.DEVNULL,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))


def _main(source: Path, target: Path) -> None:
    """The background compile: `source` into `target`, then the source and the lock removed; a
    failure leaves a `.failed` note, so no later process tries it again."""
    try:
        compiler = _compiler()
        if compiler is None or _compile(compiler, source, target) is None:
            target.with_suffix(".failed").write_text(f"compiling {source.name} failed\n")
    finally:
        source.unlink(missing_ok=True)
        target.with_suffix(".compiling").unlink(missing_ok=True)


if __name__ == "__main__":
    _main(Path(sys.argv[1]), Path(sys.argv[2]))

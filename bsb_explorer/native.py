"""CasADi functions as machine code: generated C, compiled once per machine and kept in the cache
folder (`paths.cache_dir`), loaded with `casadi.external`.

CasADi evaluates a function it built by running its instructions in a virtual machine; compiled,
the same instructions run about ten times faster (`problems.sample_derivatives`). Compiling is an
acceleration only: where no C compiler is found, compiling fails or BSB_EXPLORER_NATIVE=0, the
functions are returned as they are and compute the same numbers.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from bsb_explorer.paths import cache_dir

FLAGS = ("-O1", "-shared", "-fPIC")
"""-O1: timed by compiling one OP3 sample's generated derivatives (1.8 MB of C) with each level, 11.5 s
to compile and 10x the virtual machine's speed; -O2 took 19.7 s for 10-30 % more, -O0 2.3 s for half
the speed of -O1."""
COMPILE_TIMEOUT_S = 600.0
_log = logging.getLogger(__name__)


def enabled() -> bool:
    """False when BSB_EXPLORER_NATIVE is 0 (the virtual machine then evaluates everything)."""
    return os.environ.get("BSB_EXPLORER_NATIVE", "1") != "0"


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "cc"))


def library(functions: list[ca.Function], name: str) -> Path | None:
    """The shared library of `functions` in the cache folder, compiled now if it is not there (keyed
    by the generated source, the flags and the CasADi version); None where it cannot be had."""
    compiler = _compiler()
    if not enabled() or compiler is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for function in functions:
            generator.add(function)
        source = Path(generator.generate(tmp + os.sep))
        key = hashlib.sha256(source.read_bytes() + " ".join(FLAGS).encode() + ca.__version__.encode())
        target = cache_dir() / f"{name}-{key.hexdigest()[:16]}.so"
        if target.exists():
            return target
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = Path(tmp) / target.name
        try:
            subprocess.run([compiler, *FLAGS, str(source), "-o", str(partial)], check=True, capture_output=True,
                           timeout=COMPILE_TIMEOUT_S)
        except (OSError, subprocess.SubprocessError) as err:
            _log.warning("compiling %s failed (%s); CasADi's virtual machine evaluates it instead", name, err)
            return None
        staged = target.with_name(f"{target.name}.{os.getpid()}.partial")
        shutil.move(partial, staged)
        os.replace(staged, target)  # atomic: processes that compile it at once each see a whole file
        return target


def compiled(functions: list[ca.Function], name: str) -> list[ca.Function]:
    """`functions` compiled (same names, inputs and outputs), or themselves where that cannot be."""
    path = library(functions, name)
    if path is None:
        return list(functions)
    return [ca.external(f.name(), str(path)) for f in functions]

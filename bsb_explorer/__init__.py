"""bsb-explorer: balanced state boundaries of a humanoid holding an object.

The public surface is small: validated conditions, one `solve` for every model, and the sweeps. The
names load on first use (PEP 562), so importing the package (a read-only route, `summary`) loads no
solver.
"""

from __future__ import annotations

import importlib
import os
from typing import Any

# IPOPT's MUMPS calls the OpenBLAS bundled with CasADi, whose threads (one per core) spin while they
# wait; on 2 cores, with a sweep's worker on each, they took more time than the solves. Measured on
# the OP3 widest-margin NLP (60 iterations, unpinned): 8-13 s with 7-9 s of it system time, 4.2-4.7 s
# with one thread. Set before CasADi loads its IPOPT plugin; a value the user set is kept.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

_PUBLIC = {
    "LiftingCondition": "conditions", "Op3Condition": "conditions", "ReducedCondition": "conditions",
    "settings": "engine", "solve": "engine", "sweep_reduced": "sweeps", "table1": "sweeps",
}
__all__ = list(_PUBLIC)
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    if name not in _PUBLIC:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
    globals()[name] = value  # the next access skips this function
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_PUBLIC])

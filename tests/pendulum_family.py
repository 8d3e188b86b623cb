"""A second problem family that lives only in the tests: the largest push a point-mass inverted pendulum
on a flat foot can still be stopped from (the linear inverted pendulum's capture point on the sole).

It exists to show that a new robot or task is one module plus its registration: nothing in the
package names it. Its NLP is tiny (one variable), solved by IPOPT through CasADi like the others.
"""

from __future__ import annotations

import math
import time
from typing import Annotated, Literal

from pydantic import Field

from bsb_explorer import registry
from bsb_explorer.conditions import Condition, Mass
from bsb_explorer.family import Family

GRAVITY = 9.8062
IPOPT = {"print_level": 0, "sb": "yes", "tol": 1e-10}


class PendulumCondition(Condition):
    """One push of a point-mass pendulum of CoM height `com_height` on a sole of half length `half_sole`."""

    model: Literal["pendulum"] = "pendulum"
    com_height: Annotated[float, Field(ge=0.05, le=1.0, allow_inf_nan=False, description="m")] = 0.25
    half_sole: Annotated[float, Field(ge=0.01, le=0.2, allow_inf_nan=False, description="m")] = 0.0635
    mass: Mass = 0.0
    direction: Literal["forward", "backward"] = "forward"


def settings() -> dict:
    return {"model": "pendulum", "gravity": GRAVITY, "ipopt": IPOPT}


def capture_bound(condition: PendulumCondition) -> float:
    """The analytic answer: the capture point x + v sqrt(h / g) reaches the toe (or heel)."""
    return condition.half_sole * math.sqrt(GRAVITY / condition.com_height)


def solve(condition: PendulumCondition) -> dict:
    """max sign * v  s.t.  |v sqrt(h / g)| <= half sole (the CoM starts over the sole centre)."""
    import casadi as ca

    v = ca.SX.sym("v")
    sign = 1.0 if condition.direction == "forward" else -1.0
    nlp = {"x": v, "f": -sign * v, "g": v * math.sqrt(condition.com_height / GRAVITY)}
    solver = ca.nlpsol("pendulum", "ipopt", nlp, {"ipopt": IPOPT, "print_time": False})
    start = time.perf_counter()
    sol = solver(x0=0.0, lbg=-condition.half_sole, ubg=condition.half_sole)
    stats = solver.stats()
    return {"model": "pendulum", "velocity": float(sol["x"]), "success": bool(stats["success"]),
            "status": stats["return_status"], "iterations": int(stats["iter_count"]),
            "solve_time_s": time.perf_counter() - start,
            "active": {"cop": True, "torque_t0": False}, "momentum_rates": {"Hdot": 0.0, "Ldot_x": 0.0}}


FAMILY = registry.register(Family(name="pendulum", condition=PendulumCondition, settings=settings,
                                  solve="pendulum_family:solve", module="pendulum_family"))

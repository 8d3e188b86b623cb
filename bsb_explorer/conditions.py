"""The conditions a BSB solve is asked for: one validated model per robot, shared by CLI, store and API.

A condition names everything that changes the answer of one NLP. Its hash, together with the solver
settings' hash, is the key under which the result is stored, so results of different settings never mix.
"""

from __future__ import annotations

import hashlib
import json
from typing import Annotated, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, field_validator

from .models import op3_files

Direction = Literal["forward", "backward"]
Mass = Annotated[float, Field(ge=0.0, le=10.0, allow_inf_nan=False, description="object mass, kg")]
Scale = Annotated[float, Field(ge=0.1, le=3.0, allow_inf_nan=False)]


def _registered(description: str) -> str:
    if description.startswith("file-") and not op3_files.is_registered(description):
        raise ValueError(f"{description} is not a registered description here: pass its file with --urdf PATH")
    return description


# A type rather than a model validator, so the API's query models derived from the field check it too.
Description = Annotated[str, Field(pattern=r"^(paper|urdf|file-[0-9a-f]{16})$",
                                   description="the OP3 description: the project's with the paper's masses or "
                                               "the ROBOTIS URDF's, or a file registered with --urdf"),
                        AfterValidator(_registered)]


def canonical(value: float) -> float:
    """One form of a float for keys: rounded to 9 decimals, and -0.0 as 0.0 (they compare and hash
    equal in Python, so caches keyed by either would keep whichever came first, yet serialise apart)."""
    return round(value, 9) + 0.0


class Condition(BaseModel):
    """A frozen, validated condition of one family; `key()` is what its results are stored under."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    @field_validator("*", mode="after")
    @classmethod
    def _canonical(cls, value: object) -> object:
        # Every float field of every condition, so a validated condition is already in its key's form.
        return canonical(value) if isinstance(value, float) else value

    def key(self) -> dict:
        """The condition as a plain dict with canonical floats, so equal conditions hash equally."""
        return {k: (canonical(v) if isinstance(v, float) else v) for k, v in self.model_dump().items()}


class ReducedCondition(Condition):
    """One BSB point of the 2-DoF reduced-order mechanism (paper Sec. 4.2)."""

    model: Literal["reduced"] = "reduced"
    torque_scale: Scale = Field(1.0, description="torque limit / tau_ref (3.56 N m)")
    bos_scale: Scale = Field(1.0, description="BoS / BoS_ref (0.127 m)")
    mass: Mass = 0.0
    direction: Direction = "forward"


class Op3Condition(Condition):
    """One BSB point of the sagittal OP3 model (paper Sec. 4.1, 7.2)."""

    model: Literal["op3"] = "op3"
    mass: Mass = 0.0
    hip_height: Annotated[float, Field(ge=0.10, le=0.21, allow_inf_nan=False, description="m")] = 0.19
    step_length: Annotated[float, Field(ge=0.0, le=0.127, allow_inf_nan=False, description="m")] = 0.0
    com_x: Annotated[
        float | None,
        Field(ge=-0.07, le=0.2, allow_inf_nan=False, description="initial CoM X, m; default BoS centre"),
    ] = None
    direction: Direction = "forward"
    description: Description = "paper"
    limits: Literal["default", "wide"] = Field(
        "default", description="joint ranges: ROBOTIS's, widened where the poses need (default), or the "
                               "project's earlier wide ones (models.op3.LIMITS)")


class LiftingCondition(Condition):
    """One lifting trajectory optimisation (paper Sec. 6, 8)."""

    model: Literal["lifting"] = "lifting"
    task: Literal["hold", "release"] = "hold"
    mass: Mass = 0.6
    constraint: Literal["bsb", "cop-margin"] = "bsb"


def stable_hash(obj: object) -> str:
    """A short, order-independent hash of a JSON-able object."""
    text = json.dumps(obj, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def condition_hash(condition: Condition, settings: dict) -> str:
    """The storage key of one solve: the condition together with the solver settings."""
    return stable_hash({"condition": condition.key(), "settings": settings})


def stamp(result: dict, condition: Condition, solver_settings: dict) -> dict:
    """A result with the condition and the hash of the settings it was solved with: its storage key."""
    return {**result, "condition": condition.key(), "settings_hash": stable_hash(solver_settings)}

"""The wire format of the REST API: query and body models (all validation lives here) and the
response models that document it in the OpenAPI.

Ranges and types come from the condition models of the registered families (`bsb_explorer.registry`,
read when this module is imported: a plugin family registers before the API is imported); the query
models here are those conditions with a parameter left out (the one a curve runs along) or made
optional (export filters). Every model forbids unknown fields, so a misspelt parameter is a 422 naming
it. Bodies are validated strictly: a JSON number is a number (an integer is a float), but "0.5" or true
is not; query strings are text, so the query models convert.
"""

from __future__ import annotations

import functools
import operator
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, create_model, model_validator

from .. import registry
from ..conditions import Op3Condition, ReducedCondition
from ..family import Family
from ..store import JOB_STATES

STRICT = ConfigDict(extra="forbid", frozen=True)
BODY = ConfigDict(extra="forbid", frozen=True, strict=True)
ModelName = Literal[registry.names()]  # type: ignore[valid-type]


def _fields(model: type[BaseModel], names: tuple[str, ...]) -> dict[str, Any]:
    """`model`'s fields `names`, with their types, ranges and defaults, for create_model."""
    return {n: (model.model_fields[n].annotation, model.model_fields[n]) for n in names}


def derive(name: str, model: type[BaseModel], keep: tuple[str, ...], doc: str, config: ConfigDict = STRICT,
           **extra: Any) -> type[BaseModel]:
    """A model of `model`'s fields `keep` (plus `extra` create_model fields)."""
    return create_model(name, __config__=config, __doc__=doc, **extra, **_fields(model, keep))


def body_model(model: type[BaseModel]) -> type[BaseModel]:
    """`model` (a condition) as a request body takes it: validated strictly, no bool or text for a
    number. A subclass, so handlers get a condition with its key()."""
    return type(model.__name__, (model,), {"model_config": BODY, "__doc__": model.__doc__,
                                           "__module__": __name__})


# -- queries --------------------------------------------------------------------------------------

ReducedCurveQuery = derive("ReducedCurveQuery", ReducedCondition, ("model", "torque_scale", "bos_scale", "direction"),
                           "A reduced-model curve: every parameter but the object mass.")
Op3HeightCurveQuery = derive("Op3HeightCurveQuery", Op3Condition,
                             ("mass", "step_length", "direction", "description", "limits"),
                             "OP3 BSB velocity against hip height (paper Fig. 9-10).")
Op3BasinQuery = derive("Op3BasinQuery", Op3Condition, ("mass", "hip_height", "step_length", "description", "limits"),
                       "OP3 forward and backward BSB velocity against the initial CoM X (the basin).")
Op3MassCurveQuery = derive(
    "Op3MassCurveQuery", Op3Condition, ("step_length", "direction", "description", "limits"),
    "OP3 BSB velocity against object mass, at the stored hip height whose initial CoM height is nearest com_y.",
    com_y=(Annotated[float, Field(ge=0.05, le=0.4, allow_inf_nan=False, description="initial CoM height, m")], 0.22),
)

# A point lookup may ask for the nearest stored point, so that a value off the grid is not a 404.
NEAREST = (bool, Field(False, description="answer the nearest stored point (this one when stored), by the "
                                          "largest absolute difference over the numeric fields, among the "
                                          "points whose text and null fields match exactly"))


def point_query(name: str, condition: type[BaseModel], doc: str) -> type[BaseModel]:
    """The query of one point of `condition`: every field, plus `nearest`."""
    return derive(name, condition, tuple(condition.model_fields), doc, nearest=NEAREST)


ReducedPointQuery = point_query("ReducedPointQuery", ReducedCondition, "One stored reduced-model point.")
Op3PointQuery = point_query("Op3PointQuery", Op3Condition, "One stored OP3 point.")


def _filter_fields() -> dict[str, Any]:
    """Every condition parameter of every model as an optional filter with its range."""
    fields: dict[str, Any] = {}
    for family in registry.families():
        for name, info in family.condition.model_fields.items():
            if name != "model" and name not in fields:
                kind = Annotated[info.annotation, *info.metadata] if info.metadata else info.annotation
                fields[name] = (kind | None, Field(None, description=info.description))
    return fields


_ExportFilters = create_model("_ExportFilters", __config__=STRICT, **_filter_fields())


class ExportQuery(_ExportFilters):
    """Stored points of one model as CSV, JSON or NDJSON, optionally filtered by any of its parameters."""

    format: Literal["csv", "json", "ndjson"] = "csv"
    model: ModelName = "reduced"

    @model_validator(mode="after")
    def _filters_belong_to_model(self) -> ExportQuery:
        own = registry.get(self.model).condition.model_fields
        for name in _ExportFilters.model_fields:
            if getattr(self, name) is not None and name not in own:
                raise ValueError(f"{name} is not a parameter of model {self.model}")
        return self

    def filters(self) -> dict:
        """The given filters as {column: value}."""
        return {n: v for n in _ExportFilters.model_fields if (v := getattr(self, n)) is not None}


class ViewerQuery(BaseModel):
    """Which page's 3D view: the key its frame connected with (ws://host:port/view/<key>)."""

    model_config = STRICT
    view: Annotated[str | None, Field(pattern=r"^[A-Za-z0-9_-]{16,64}$",
                                      description="the page's view key; none: frames connected without one")] = None


class ViewerSelectQuery(ViewerQuery):
    """Which page's 3D view, and which of a lifting result's optima it plays (none: its solution)."""

    optimum: Annotated[int | None, Field(ge=0, description="index in the lifting result's `optima`")] = None


class JobsQuery(BaseModel):
    """Which jobs to list."""

    model_config = STRICT
    state: Literal[JOB_STATES] | None = None  # type: ignore[valid-type]
    limit: Annotated[int, Field(ge=1, le=1000)] = 100


# -- the solve request ----------------------------------------------------------------------------

def _title(family: Family) -> str:
    return family.name[:1].upper() + family.name[1:]


# Every solve and sweep request may ask to run again what failed under the current settings.
FORCE = (bool, Field(False, description="run it again although it failed under the current settings "
                                        "(a remembered failure is the answer otherwise)"))


def _solve_model(family: Family) -> type[BaseModel]:
    """The request for one solve of `family`: {"model", "condition"}."""
    return create_model(f"{_title(family)}Solve", __config__=BODY, __doc__=f"One solve of the {family.name} model.",
                        model=(Literal[family.name], ...), sweep=(Literal[False], False), force=FORCE,
                        condition=(body_model(family.condition), ...))


def _sweep_model(family: Family) -> type[BaseModel]:
    """The request for a sweep of `family` over the object mass: its fixed fields, `sweep: true`."""
    condition = derive(f"{_title(family)}SweepCondition", family.condition, ("model", *family.sweep_fields),
                       f"A {family.name}-model sweep over the object mass.", config=BODY)
    return create_model(f"{_title(family)}Sweep", __config__=BODY,
                        __doc__=f"A sweep of the {family.name} model over the object mass, with its summary.",
                        model=(Literal[family.name], ...), sweep=(Literal[True], ...), force=FORCE,
                        condition=(condition, ...))


SOLVES = {f.name: _solve_model(f) for f in registry.families()}
SWEEPS = {f.name: _sweep_model(f) for f in registry.families() if f.sweep_fields}


def _union(members: list) -> Any:
    """The union of a list of types worked out at import time (one member per registered family)."""
    return functools.reduce(operator.or_, members)


SingleSolve = Annotated[_union(list(SOLVES.values())), Field(discriminator="model")]
"""One stored or solvable point, named as a solve request names it: {"model", "condition"}."""


def _request_tag(body: Any) -> str | None:
    """Which request a body is: its model, and "-sweep" when it asks for a sweep."""
    if not isinstance(body, dict):
        return None
    return f"{body.get('model')}-sweep" if body.get("sweep") is True else str(body.get("model"))


def _either(words: list[str]) -> str:
    return " or ".join(words) if len(words) < 3 else f"{', '.join(words[:-1])} or {words[-1]}"


SolveRequest = Annotated[
    _union([Annotated[m, Tag(n)] for n, m in SOLVES.items()]
           + [Annotated[m, Tag(f"{n}-sweep")] for n, m in SWEEPS.items()]),
    Discriminator(_request_tag, custom_error_type="model",
                  custom_error_message=f"model must be {_either(list(SOLVES))}; "
                                       f"sweep: true is for {_either(list(SWEEPS))} only"),
]


# The bodies POST /api/solves documents (OpenAPI `openapi_examples`).
SOLVE_EXAMPLES = {
    "reduced point": {"summary": "one reduced-model point", "value": {
        "model": "reduced",
        "condition": {"torque_scale": 0.5, "bos_scale": 1.0, "mass": 0.33, "direction": "forward"}}},
    "reduced sweep": {"summary": "a reduced-model sweep over the object mass", "value": {
        "model": "reduced", "sweep": True,
        "condition": {"torque_scale": 0.5, "bos_scale": 1.0, "direction": "forward"}}},
    "op3 point": {"summary": "one OP3 point", "value": {
        "model": "op3", "condition": {"mass": 0.5, "hip_height": 0.19, "step_length": 0.0, "com_x": None,
                                      "direction": "forward", "description": "paper", "limits": "default"}}},
    "lifting": {"summary": "one lifting optimisation", "value": {
        "model": "lifting", "condition": {"task": "hold", "mass": 0.6, "constraint": "bsb"}}},
}


# -- simulations (MuJoCo, issue 14) ---------------------------------------------------------------

SIMULATED = ("reduced", "op3", "lifting")
"""The families the MuJoCo simulation runs: a push of the reduced mechanism or the OP3, or the
tracking of a lifting trajectory."""
Variant = Literal["ideal", "servo"]
VelocityScale = Annotated[float, Field(ge=0.0, le=3.0, allow_inf_nan=False,
                                       description="k: the push as a multiple of the condition's BSB")]


class SimulationsQuery(BaseModel):
    """Stored validation rows of one model (and variant)."""

    model_config = STRICT
    model: Literal[SIMULATED]  # type: ignore[valid-type]
    variant: Variant | None = None


def _simulation_model(family: Family) -> type[BaseModel]:
    """The request for one simulated run of `family`; a lifting task has no push (velocity_scale null)."""
    scale = (type(None), None) if family.name == "lifting" else (VelocityScale, ...)
    return create_model(f"{_title(family)}Simulation", __config__=BODY,
                        __doc__=f"One MuJoCo run of the {family.name} model.",
                        model=(Literal[family.name], ...), condition=(body_model(family.condition), ...),
                        velocity_scale=scale, variant=(Variant, "ideal"))


SIMULATIONS = {f.name: _simulation_model(f) for f in registry.families() if f.name in SIMULATED}
SimulationRequest = Annotated[_union(list(SIMULATIONS.values())), Field(discriminator="model")]
SIMULATION_EXAMPLES = {
    "op3 push": {"summary": "an OP3 push of 0.9 x its BSB", "value": {
        "model": "op3", "velocity_scale": 0.9, "variant": "ideal",
        "condition": {"mass": 0.6, "hip_height": 0.19, "step_length": 0.0, "com_x": None, "direction": "forward",
                      "description": "paper"}}},
    "reduced push": {"summary": "a reduced-model push of 1.2 x its BSB", "value": {
        "model": "reduced", "velocity_scale": 1.2, "variant": "servo",
        "condition": {"torque_scale": 1.0, "bos_scale": 1.0, "mass": 0.5, "direction": "forward"}}},
    "lifting": {"summary": "a stored lifting trajectory tracked", "value": {
        "model": "lifting", "velocity_scale": None, "variant": "ideal",
        "condition": {"task": "release", "mass": 0.6, "constraint": "bsb"}}},
}


class SimulationRows(BaseModel):
    """Stored validation rows: per condition and variant, its BSB, the largest balancing k (bisected,
    `limit` to `limit_upper`) and every push (`pushes`: k, outcome, balanced, ...; a lifting row has
    one run with k null)."""

    model: str
    rows: list[dict[str, Any]]


# The secret a submitter holds for its jobs (as POST /api/solves returns it): URL-safe base64 text.
OwnerSecret = Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]{16,64}$")]


# -- responses (documentation; handlers send pre-serialised bytes) --------------------------------


class Outcome(BaseModel):
    """What one solve found: the BSB velocity, the solver's verdict and the limits at onset."""

    velocity: float | None = Field(description="BSB velocity at onset, m/s (None where infeasible)")
    success: bool | None
    status: str | None
    iterations: int | None
    solve_time_s: float | None
    active: dict[str, bool] | None = Field(description="which limits are active")
    momentum_rates: dict[str, float] | None = Field(description="Hdot and Ldot_x at onset")


class Point(Outcome):
    """One point of a curve: its position along the curve's axis and the solve's outcome."""

    model_config = ConfigDict(extra="allow")


class Curve(BaseModel):
    """Points along one axis with the sweep's summary; `stored` says the sweep finished."""

    condition: dict[str, Any]
    stored: bool
    points: list[Point]
    summary: dict[str, Any] | None


class Basin(BaseModel):
    forward: list[Point]
    backward: list[Point]
    condition: dict[str, Any]


class Stored(BaseModel):
    """Which stored result an answer is: its model, condition and solver-settings key."""

    model: str
    condition: dict[str, Any]
    settings_hash: str


class Result(Stored):
    """One full stored result (docs/CONTRACTS.md), trajectory and pose included."""

    model_config = ConfigDict(extra="allow")


class Nearest(BaseModel):
    """Which stored point a `nearest=true` lookup answered with, and how far it lies."""

    condition: dict[str, Any] = Field(description="the stored condition answered")
    distance: float = Field(description="the largest absolute difference over the numeric fields (0: exact)")


class PointResult(Outcome, Stored):
    """A point lookup's answer, the same top-level keys for every model (null where a model has none);
    `condition` is the stored one (the nearest one with nearest=true)."""

    mass: float | None = Field(description="reduced: the object mass, kg")
    com_y: float | None = Field(description="OP3: the initial CoM height, m")
    solver: str | None = Field(description="reduced: the NLP method that solved it")
    settings: dict[str, Any] | None = Field(description="OP3: the solver settings it was solved with")
    warm_start: dict[str, Any] | None = Field(description="OP3: the solution's spline control points")
    pose: dict[str, Any] | None = Field(description="joint names and the pose at onset")
    trajectory: dict[str, Any] | None = Field(description="the motion (docs/CONTRACTS.md)")
    nearest: Nearest | None = Field(description="nearest=true only: the stored condition and its distance (0: exact)")


POINT_KEYS = tuple(PointResult.model_fields)


class Missing(BaseModel):
    detail: str
    hint: str | None = None
    stored_grid: dict[str, list[float]] | None = Field(
        None, description="point lookups: each numeric field's stored values where the other fields match")


class Job(BaseModel):
    """A queued solve or sweep; `result` once done, `error` once failed."""

    id: int | None
    state: Literal[JOB_STATES]  # type: ignore[valid-type]
    progress: float = 0.0
    model: str | None = None
    condition: dict[str, Any] | None = None
    sweep: bool = False
    result: dict[str, Any] | None = None
    error: str | None = None
    worker: str | None = None
    created: float | None = None
    started: float | None = None
    finished: float | None = None
    owner_secret: str | None = Field(None, description="POST only: the secret that cancels this job and lists "
                                                       "it (header X-Owner-Secret); null for a job another "
                                                       "client submitted first")


class Jobs(BaseModel):
    jobs: list[Job]


class Health(BaseModel):
    status: Literal["ok"]
    db: str
    results: int
    jobs: dict[str, int]
    models: dict[str, int]


class Parameter(BaseModel):
    """The valid range of one parameter (min/max/default/step/grid) or its values."""

    model_config = ConfigDict(extra="allow")
    default: Any = None


class ModelInfo(BaseModel):
    name: str
    available: bool = Field(description="whether this build can solve it")
    parameters: dict[str, Parameter]
    constants: dict[str, float] = Field(description="physical constants its results are drawn with")


class Models(BaseModel):
    models: list[ModelInfo]


class SummaryRows(BaseModel):
    rows: list[dict[str, Any]]

"""Read routes of the stored BSBs: health, models and their parameter ranges, reduced-model curves
and points, the summary of every stored sweep, and export."""

from __future__ import annotations

import typing
from functools import lru_cache
from typing import Literal

from fastapi import APIRouter, Request
from fastapi.responses import Response
from pydantic import BaseModel
from pydantic.fields import FieldInfo

from ..conditions import MODELS, ReducedCondition
from ..precompute import MASS_STEP, SUITES
from ..store import Store, rows_to_csv
from .deps import OrjsonResponse, StoreDep, cached_response, query_openapi, read_query, result_response
from .schemas import Curve, ExportQuery, Health, Missing, Models, ReducedCurveQuery, Result, SummaryRows

router = APIRouter(prefix="/api", tags=["bsb"])
NOT_STORED = {404: {"model": Missing, "description": "not stored; queue it with POST /api/solves"}}


@router.get("/health", response_model=Health)
def health(store: StoreDep) -> Response:
    """Liveness, the database in use (its file name: where it lies is no business of a client) and
    what it holds."""
    counts = store.counts()
    return OrjsonResponse({"status": "ok", "db": store.path.name, "results": sum(counts["results"].values()),
                           "jobs": counts["jobs"], "models": counts["results"]})


def _parameter(info: FieldInfo, grid: list | None, step: float | None) -> dict:
    """The valid range (or values) of one condition parameter, with the precomputed grid if any."""
    out: dict = {"default": info.default, "description": info.description}
    if typing.get_origin(info.annotation) is Literal:
        out["values"] = list(typing.get_args(info.annotation))
    for constraint in info.metadata:
        for bound, name in (("ge", "min"), ("le", "max")):
            if (value := getattr(constraint, bound, None)) is not None:
                out[name] = value
    if grid is not None and "values" not in out:
        out["grid"] = grid
        if step is None and len(grid) > 1:
            step = round(grid[1] - grid[0], 9)
    if step is not None:
        out["step"] = step
    return out


def _model_info(store: Store, name: str) -> dict:
    grid = SUITES[name].grid if name in SUITES else {}
    parameters = {
        field: _parameter(info, grid.get(field), MASS_STEP if field == "mass" else None)
        for field, info in MODELS[name].model_fields.items() if field != "model"
    }
    return {"name": name, "available": store.available(name), "parameters": parameters}


@router.get("/models", response_model=Models)
async def models(request: Request) -> Response:
    """Every model, whether this build solves it, and the valid range of each parameter."""
    store = request.app.state.store
    # depends on no stored row (no row has model None): only a write by another process clears it
    cached = store.cached_json(("models",), {"model": None},
                               lambda: {"models": [_model_info(store, m) for m in MODELS]})
    return cached_response(request, cached, "no models")


@lru_cache(maxsize=4096)
def _curve_keys(query: BaseModel) -> tuple[dict, tuple]:
    """A (frozen, hashable) curve query's condition and its response-cache key, worked out once."""
    fixed = Store.curve_condition("reduced", query.model_dump())
    return fixed, ("curve", *sorted(fixed.items()))


@router.get("/bsb/curve", response_model=Curve, responses=NOT_STORED,
            openapi_extra=query_openapi(ReducedCurveQuery))
async def curve(request: Request) -> Response:
    """BSB velocity against object mass of one (torque scale, BoS scale, direction) with the summary:
    transition (refined and analytic), critical and max feasible mass, peak velocity."""
    store: Store = request.app.state.store
    fixed, key = _curve_keys(read_query(request, ReducedCurveQuery))
    cached = store.cached_json(key, fixed, lambda: store.curve("reduced", fixed))
    return cached_response(request, cached, "no stored curve for this condition")


@router.get("/bsb/point", response_model=Result, responses=NOT_STORED,
            openapi_extra=query_openapi(ReducedCondition))
async def point(request: Request) -> Response:
    """One stored reduced-model solution with its trajectory and pose."""
    return result_response(request, read_query(request, ReducedCondition), "no stored solution for this condition")


@router.get("/summary", response_model=SummaryRows)
async def summary(request: Request) -> Response:
    """Critical and transition masses of every stored sweep."""
    store = request.app.state.store
    cached = store.cached_json(("summary",), {}, lambda: {"rows": store.summary()})
    return cached_response(request, cached, "no summary")


@router.get("/export", responses={200: {"content": {"text/csv": {}, "application/json": {}}}},
            openapi_extra=query_openapi(ExportQuery))
def export(request: Request, store: StoreDep) -> Response:
    """Stored points of one model (no trajectories), filtered like the curve route, as CSV or JSON."""
    query = read_query(request, ExportQuery)
    rows = store.export_rows(query.model, query.filters())
    if query.format == "json":
        return OrjsonResponse({"rows": rows})
    return Response(rows_to_csv(rows, query.model), media_type="text/csv",
                    headers={"Content-Disposition": f'attachment; filename="bsb-{query.model}.csv"'})

"""Read routes of every family: health, models and their parameter ranges, the summary of every stored
sweep, and export. Each family's own read routes are its `Family.routes` module."""

from __future__ import annotations

import typing
from typing import Literal

from fastapi import APIRouter, Request
from fastapi.responses import Response
from pydantic.fields import FieldInfo

from .. import registry
from ..family import MASS_STEP
from ..store import Store, rows_to_csv
from .deps import OrjsonResponse, StoreDep, cached_response, query_openapi, read_query
from .schemas import ExportQuery, Health, Missing, Models, SummaryRows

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
    family = registry.get(name)
    parameters = {
        field: _parameter(info, family.suite.get(field), MASS_STEP if field == "mass" else None)
        for field, info in family.condition.model_fields.items() if field != "model"
    }
    return {"name": name, "available": store.available(name), "parameters": parameters}


@router.get("/models", response_model=Models)
async def models(request: Request) -> Response:
    """Every model, whether this build solves it, and the valid range of each parameter."""
    store = request.app.state.store
    # depends on no stored row (no row has model None): only a write by another process clears it
    cached = request.app.state.cache.json(("models",), {"model": None},
                               lambda: {"models": [_model_info(store, m) for m in registry.names()]})
    return cached_response(request, cached, "no models")


@router.get("/summary", response_model=SummaryRows)
async def summary(request: Request) -> Response:
    """Critical and transition masses of every stored sweep."""
    store = request.app.state.store
    cached = request.app.state.cache.json(("summary",), {}, lambda: {"rows": store.summary()})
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

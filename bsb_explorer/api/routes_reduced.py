"""Read routes of the stored reduced-model results: a curve over the object mass with its summary, and
one point."""

from __future__ import annotations

from functools import lru_cache

from fastapi import APIRouter, Request
from fastapi.responses import Response
from pydantic import BaseModel

from ..store import Store
from .deps import cached_response, point_response, query_openapi, read_query
from .routes_bsb import NOT_STORED
from .schemas import Curve, PointResult, ReducedCurveQuery, ReducedPointQuery

router = APIRouter(prefix="/api", tags=["bsb"])
CURVE_EXAMPLE = {"model": "reduced", "torque_scale": 0.5, "bos_scale": 1.0, "direction": "forward"}


@lru_cache(maxsize=4096)
def _curve_keys(query: BaseModel) -> tuple[dict, tuple]:
    """A (frozen, hashable) curve query's condition and its response-cache key, worked out once."""
    fixed = Store.curve_condition("reduced", query.model_dump())
    return fixed, ("curve", *sorted(fixed.items()))


@router.get("/bsb/curve", response_model=Curve, responses=NOT_STORED,
            summary="Reduced model: BSB velocity against object mass",
            openapi_extra=query_openapi(ReducedCurveQuery, CURVE_EXAMPLE))
async def curve(request: Request) -> Response:
    """BSB velocity against object mass of one (torque scale, BoS scale, direction) with the summary:
    transition (refined and analytic), critical and max feasible mass, peak velocity."""
    store: Store = request.app.state.store
    fixed, key = _curve_keys(read_query(request, ReducedCurveQuery))
    cached = request.app.state.cache.json(key, fixed, lambda: store.curve("reduced", fixed))
    return cached_response(request, cached, "no stored curve for this condition")


@router.get("/bsb/point", response_model=PointResult, responses=NOT_STORED, summary="Reduced model: one stored point",
            openapi_extra=query_openapi(ReducedPointQuery, CURVE_EXAMPLE | {"mass": 0.6, "nearest": True}))
async def point(request: Request) -> Response:
    """One stored reduced-model solution with its trajectory and pose."""
    return point_response(request, read_query(request, ReducedPointQuery), "no stored solution for this condition")

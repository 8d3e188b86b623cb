"""Read routes of the stored OP3 results (paper Sec. 7.2): BSB velocity against hip height, against
object mass at a CoM height, the forward/backward basin against initial CoM X, and one point. Each
answers 404 until such rows are stored."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from ..readings import curve_reading, op3_com_height
from .deps import cached_response, point_response, query_openapi, read_query
from .routes_bsb import NOT_STORED
from .schemas import Basin, Curve, Op3BasinQuery, Op3HeightCurveQuery, Op3MassCurveQuery, Op3PointQuery, PointResult

router = APIRouter(prefix="/api/op3", tags=["op3"])
EXAMPLE = {"mass": 0.5, "hip_height": 0.19, "step_length": 0.0, "direction": "forward", "description": "paper",
           "limits": "default"}


def _renamed(points: list[dict], column: str, name: str) -> list[dict]:
    for p in points:
        p[name] = p.pop(column)
    return points


@router.get("/height-curve", response_model=Curve, responses=NOT_STORED, summary="OP3: BSB velocity against hip height",
            openapi_extra=query_openapi(Op3HeightCurveQuery, EXAMPLE))
async def height_curve(request: Request) -> Response:
    """BSB velocity against hip height (each point with its initial CoM height com_y), initial CoM
    at the BoS centre."""
    query, store = read_query(request, Op3HeightCurveQuery), request.app.state.store
    fixed = store.rounded("op3", query.model_dump() | {"com_x": None})

    def build() -> dict | None:
        points = store.points("op3", fixed, order_by="hip_height", axes=("hip_height", "com_y0"))
        return {"condition": fixed, "stored": True, "points": _renamed(points, "com_y0", "com_y"),
                "summary": None} if points else None

    cached = request.app.state.cache.json(("op3-height", *sorted(fixed.items())), fixed, build)
    return cached_response(request, cached, "no stored OP3 points for this condition")


@router.get("/mass-curve", response_model=Curve, responses=NOT_STORED, summary="OP3: BSB velocity against object mass",
            openapi_extra=query_openapi(Op3MassCurveQuery, EXAMPLE | {"com_y": 0.22}))
async def mass_curve(request: Request) -> Response:
    """BSB velocity against object mass at the stored hip height whose initial CoM height is nearest
    `com_y`, with the sweep's summary, its critical mass and the interval within 0.5 % of the peak
    (read from the points), and in `com_y_reading` the paper's reading at `com_y` itself: each
    mass's BSB from a polynomial fit over every stored hip height, with its critical mass."""
    query, store = read_query(request, Op3MassCurveQuery), request.app.state.store
    base = store.rounded("op3", query.model_dump(exclude={"com_y"}) | {"com_x": None})

    def build() -> dict | None:
        heights = store.axis_means("op3", base, "hip_height", "com_y0")
        if not heights:
            return None
        hip_height, com_y = min(heights, key=lambda h: abs(h[1] - query.com_y))
        curve = store.curve("op3", base | {"hip_height": hip_height})
        return {**curve, "com_y": com_y, **curve_reading(curve["points"]),
                "com_y_reading": op3_com_height(store, base, query.com_y)}

    cached = request.app.state.cache.json(("op3-mass", query.com_y, *sorted(base.items())), base, build)
    return cached_response(request, cached, "no stored OP3 points for this condition")


@router.get("/basin", response_model=Basin, responses=NOT_STORED,
            summary="OP3: forward and backward BSB against the initial CoM X",
            openapi_extra=query_openapi(Op3BasinQuery, EXAMPLE))
async def basin(request: Request) -> Response:
    """Forward and backward BSB velocity against the initial CoM X."""
    query, store = read_query(request, Op3BasinQuery), request.app.state.store
    fixed = store.rounded("op3", query.model_dump())

    def build() -> dict | None:
        sides = {d: _renamed(store.points("op3", fixed | {"direction": d}, order_by="com_x0", axes=("com_x0",)),
                             "com_x0", "com_x") for d in ("forward", "backward")}
        return {"condition": fixed, **sides} if any(sides.values()) else None

    cached = request.app.state.cache.json(("op3-basin", *sorted(fixed.items())), fixed, build)
    return cached_response(request, cached, "no stored OP3 basin for this condition")


@router.get("/point", response_model=PointResult, responses=NOT_STORED, summary="OP3: one stored point",
            openapi_extra=query_openapi(Op3PointQuery, EXAMPLE | {"nearest": True}))
async def point(request: Request) -> Response:
    """One stored OP3 solution with its trajectory and pose."""
    return point_response(request, read_query(request, Op3PointQuery), "no stored OP3 solution for this condition")

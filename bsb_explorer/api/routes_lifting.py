"""Read route of the stored lifting optimisations (paper Sec. 6, 8); 404 until one is stored."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import Response

from ..conditions import LiftingCondition
from .deps import query_openapi, read_query, result_response
from .routes_bsb import NOT_STORED
from .schemas import Result

router = APIRouter(prefix="/api", tags=["lifting"])


@router.get("/lifting", response_model=Result, responses=NOT_STORED, summary="One stored lifting optimisation",
            openapi_extra=query_openapi(LiftingCondition, {"task": "hold", "constraint": "bsb", "mass": 0.6}))
async def lifting(request: Request) -> Response:
    """The stored lifting result of one task, constraint and object mass, with its trajectory."""
    condition = read_query(request, LiftingCondition)
    return result_response(request, condition, "no stored lifting result for this condition")

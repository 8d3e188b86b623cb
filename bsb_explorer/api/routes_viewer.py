"""The 3D view over REST: which stored motion a page's viser view plays, and where the viewer listens.

The viewer (`bsb_explorer.viewer.Viewer`) is the app's `state.viewer`; a server started without one
answers 404 here, and the page then leaves its 3D panel out. Each page names its own view by the key
its frame connected with (`?view=<key>`), so one page's selection never moves another's view.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Request
from fastapi.responses import Response
from pydantic import BaseModel, Field

from .deps import HINT, OrjsonResponse, StoreDep, query_openapi, read_query
from .schemas import (
    SIMULATION_EXAMPLES,
    SOLVE_EXAMPLES,
    Missing,
    SimulationRequest,
    SingleSolve,
    ViewerQuery,
    ViewerSelectQuery,
)

router = APIRouter(prefix="/api/viewer", tags=["viewer"])

# A selection names one stored point exactly as a single solve request does: {"model", "condition"}.
ViewerSelect = SingleSolve


class ViewerState(BaseModel):
    """Where the viser viewer listens and which motion it shows."""

    url: str
    port: int
    selected: dict[str, Any] | None = Field(description="{model, condition} of the motion this view shows, or None")
    token_required: bool = Field(description="whether the frame must connect with ?token=<the write token>")


VIEW_EXAMPLE = {"view": "k3Jx9QvR2mT7LwPa"}
NO_VIEWER = {404: {"model": Missing, "description": "this server runs no 3D view, or the motion is not stored"}}


def _state(viewer: Any, view: str | None) -> dict:
    return {"url": viewer.url, "port": viewer.port, "selected": viewer.selected_for(view),
            "token_required": getattr(viewer, "token", None) is not None}


def _no_viewer() -> Response:
    return OrjsonResponse({"detail": "this server runs no 3D view"}, status_code=404)


@router.get("", response_model=ViewerState, responses=NO_VIEWER, summary="Where the 3D view listens and what it shows",
            openapi_extra=query_openapi(ViewerQuery, VIEW_EXAMPLE))
def viewer_state(request: Request) -> Response:
    """The viewer's address (the page embeds it) and the motion the `view` shows."""
    query = read_query(request, ViewerQuery)
    viewer = request.app.state.viewer
    return _no_viewer() if viewer is None else OrjsonResponse(_state(viewer, query.view))


@router.post("/select", response_model=ViewerState, summary="Show a stored motion in a page's 3D view",
             openapi_extra=query_openapi(ViewerSelectQuery, VIEW_EXAMPLE),
             responses={**NO_VIEWER, 409: {"model": Missing, "description": "stored, but infeasible: no motion"}})
def select(body: Annotated[ViewerSelect, Body(openapi_examples={"reduced": SOLVE_EXAMPLES["reduced point"]})],
           request: Request, store: StoreDep) -> Response:
    """Show the stored motion of one condition in the page's view (`view`), looping from its start;
    for a lifting result, `optimum` picks one of its reported optima instead of its solution."""
    query = read_query(request, ViewerSelectQuery)
    viewer = request.app.state.viewer
    if viewer is None:
        return _no_viewer()
    result = store.get_result(body.condition)
    if result is None:
        return OrjsonResponse({"detail": "no stored solution for this condition", "hint": HINT}, status_code=404)
    if query.optimum is not None:
        optima = result.get("optima") or []
        if query.optimum >= len(optima):
            return OrjsonResponse({"detail": [{"loc": ["query", "optimum"], "type": "less_than",
                                               "msg": f"the stored result reports {len(optima)} optima"}]},
                                  status_code=422)
        result = {**result, "trajectory": optima[query.optimum]["trajectory"], "optimum": query.optimum}
    if not (result.get("trajectory") or {}).get("t"):
        return OrjsonResponse({"detail": f"the stored solution has no motion to show ({result.get('status')})"},
                              status_code=409)
    viewer.show(result, view=query.view)
    return OrjsonResponse(_state(viewer, query.view))


@router.post("/simulation", response_model=ViewerState, summary="Show a stored simulated run beside its plan",
             openapi_extra=query_openapi(ViewerQuery, VIEW_EXAMPLE), responses=NO_VIEWER)
def select_simulation(body: Annotated[SimulationRequest, Body(openapi_examples=SIMULATION_EXAMPLES)],
                      request: Request, store: StoreDep) -> Response:
    """Play a stored MuJoCo run (POST /api/simulations makes one) in the page's view, with the stored
    solution of its condition as a translucent ghost and an arrow for the push."""
    query = read_query(request, ViewerQuery)
    viewer = request.app.state.viewer
    if viewer is None:
        return _no_viewer()
    run = store.simulation_run(body.condition, body.velocity_scale, body.variant)
    if run is None:
        return OrjsonResponse({"detail": "no stored run of this simulation", "hint": "POST /api/simulations "
                               "queues it; show it once its job is done"}, status_code=404)
    result = store.get_result(body.condition)
    if result is None or not (result.get("trajectory") or {}).get("t"):
        return OrjsonResponse({"detail": "no stored motion of this condition to draw as the plan", "hint": HINT},
                              status_code=404)
    viewer.show_simulation(result, run, view=query.view)
    return OrjsonResponse(_state(viewer, query.view))

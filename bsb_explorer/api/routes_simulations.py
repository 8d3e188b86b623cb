"""MuJoCo simulations over REST (issue 14): the stored validation sweeps, and single runs (a push of
k x BSB, or a lifting trajectory tracked) answered from the store or queued. A queued run is a job of
the solve queue (kind "simulation"), followed with GET /api/solves/{id}; done, its `result` is the run
with its motion (`t`, `q`, `com`, `com_velocity`, outcome, ...)."""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import APIRouter, Body, Request
from fastapi.responses import Response

from ..store import QueueFull
from .deps import ClientDep, OrjsonResponse, OwnerDep, QueueDep, StoreDep, owner_hash, query_openapi, read_query
from .routes_jobs import job_view
from .schemas import SIMULATION_EXAMPLES, Job, Missing, SimulationRequest, SimulationRows, SimulationsQuery

router = APIRouter(prefix="/api", tags=["simulations"])


@router.get("/simulations", response_model=SimulationRows, summary="Stored validation sweeps of one model",
            openapi_extra=query_openapi(SimulationsQuery, {"model": "op3", "variant": "ideal"}))
def simulations(request: Request, store: StoreDep) -> Response:
    """Every stored validation row of `model` (and `variant`) under the current settings: the BSB,
    the largest balancing k and each push's outcome; empty until the simulation suite is built."""
    query = read_query(request, SimulationsQuery)
    return OrjsonResponse({"model": query.model, "rows": store.simulations(query.model, query.variant)})


@router.post("/simulations", status_code=202, response_model=Job, summary="Queue a simulated run",
             responses={200: {"model": Job, "description": "already stored: the run, no job"},
                        401: {"model": Missing}, 429: {"model": Missing, "description": "too many queued jobs"}})
def submit_simulation(body: Annotated[SimulationRequest, Body(openapi_examples=SIMULATION_EXAMPLES)],
                      request: Request, store: StoreDep, queue: QueueDep, client: ClientDep,
                      owner: OwnerDep = None) -> Response:
    """Simulate one push of `velocity_scale` x the condition's BSB (or track a lifting task's stored
    trajectory) in `variant`; a stored run answers 200 at once, else the job (202) whose result is the run."""
    condition, k, variant = body.condition, body.velocity_scale, body.variant
    stored = store.simulation_run(condition, k, variant)
    if stored is not None:
        return OrjsonResponse(Job(id=None, state="done", progress=1.0, model=body.model, condition=condition.key(),
                                  result=stored).model_dump(), status_code=200)
    secret = owner or secrets.token_urlsafe(24)
    options = {"client": client, "max_queued": request.app.state.max_queued_per_client, "owner": owner_hash(secret)}
    try:
        job, _ = queue.submit_simulation(condition, k, variant, **options)
    except QueueFull as e:
        return OrjsonResponse({"detail": str(e)}, status_code=429)
    mine = job["owner"] == options["owner"]
    return OrjsonResponse(job_view(store, job, with_result=False) | {"owner_secret": secret if mine else None},
                          status_code=202)

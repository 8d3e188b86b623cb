"""The solve queue over REST: submit a condition or a sweep (deduplicated; answered from the store
when already solved, or with its failure under the current settings unless forced), follow a job,
list one's own jobs, cancel a queued or running one.

Each POST answers with an owner secret (or takes the one the client sends in X-Owner-Secret): it
lists the client's jobs and cancels them; the server's token does both for every job."""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import APIRouter, Body, Path, Request
from fastapi.responses import Response

from ..store import QueueFull, Store
from .deps import (
    ClientDep,
    OperatorDep,
    OrjsonResponse,
    OwnerDep,
    QueueDep,
    StoreDep,
    owner_hash,
    query_openapi,
    read_query,
)
from .schemas import SOLVE_EXAMPLES, Job, Jobs, JobsQuery, Missing, SolveRequest

router = APIRouter(prefix="/api", tags=["solves"])
JobId = Annotated[int, Path(ge=1, le=2**63 - 1)]
UNKNOWN = {404: {"model": Missing, "description": "no such job"}}


def job_view(store: Store, job: dict, with_result: bool = True) -> dict:
    """A job row as the API shows it; a done job carries its stored result (point or curve)."""
    view = {k: job[k] for k in ("id", "state", "model", "error", "worker", "created", "started", "finished")}
    view |= {"progress": float(job["progress"]), "condition": job["payload"].get("condition"),
             "sweep": job["kind"] == "sweep", "result": None}
    if with_result and job["state"] == "done":
        if job["kind"] == "sweep":
            view["result"] = store.curve(job["model"], job["payload"]["condition"])
        elif job["kind"] == "solve":
            view["result"] = store.result_by_key(job["key"])
        elif job["kind"] == "simulation":
            view["result"] = store.simulation_run_by_key(job["key"])
    return view


@router.post("/solves", status_code=202, response_model=Job, summary="Queue a solve or a sweep",
             responses={200: {"model": Job, "description": "already stored: the result, no job; or the job that "
                                                          "failed under the current settings (force: true re-runs)"},
                        401: {"model": Missing}, 429: {"model": Missing, "description": "too many queued jobs"}})
def submit(body: Annotated[SolveRequest, Body(openapi_examples=SOLVE_EXAMPLES)], request: Request,
           store: StoreDep, queue: QueueDep, client: ClientDep,
           owner: OwnerDep = None) -> Response:
    """Queue one solve, or a sweep over the object mass; the same request again returns the same
    job, one already stored answers 200 with the result, and one that failed under the current
    settings answers 200 with that failed job unless `force` is true."""
    sweep = body.sweep
    fixed = body.condition.model_dump()
    if sweep:
        stored = store.curve(body.model, fixed) if store.curve_summary(body.model, fixed) is not None else None
    else:
        stored = store.get_result(body.condition)
    if stored is not None:
        condition = stored["condition"]
        return OrjsonResponse(Job(id=None, state="done", progress=1.0, model=body.model, condition=condition,
                                  sweep=sweep, result=stored).model_dump(), status_code=200)
    key = store.curve_key(body.model, fixed) if sweep else store.result_key(body.condition)
    if not body.force and (failed := store.last_failure(key)) is not None:
        return OrjsonResponse(job_view(store, failed, with_result=False), status_code=200)
    secret = owner or secrets.token_urlsafe(24)
    options = {"client": client, "max_queued": request.app.state.max_queued_per_client, "owner": owner_hash(secret)}
    try:
        if sweep:
            job, _ = queue.submit_sweep(body.model, fixed, **options)
        else:
            job, _ = queue.submit_solve(body.condition, **options)
    except QueueFull as e:
        return OrjsonResponse({"detail": str(e)}, status_code=429)
    # A job someone else submitted first is shared, but stays theirs to cancel.
    mine = job["owner"] == options["owner"]
    view = job_view(store, job, with_result=False) | {"owner_secret": secret if mine else None}
    return OrjsonResponse(view, status_code=202)


@router.get("/solves", response_model=Jobs, summary="List one's own jobs",
            openapi_extra=query_openapi(JobsQuery, {"state": "queued", "limit": 100}))
def list_jobs(request: Request, store: StoreDep, operator: OperatorDep, owner: OwnerDep = None) -> Response:
    """The caller's newest jobs (those of its X-Owner-Secret; every job with the server's token),
    without results, optionally in one state."""
    query = read_query(request, JobsQuery)
    if operator:
        jobs = store.jobs(query.state, query.limit)
    else:
        jobs = [] if owner is None else store.jobs(query.state, query.limit, owner=owner_hash(owner))
    return OrjsonResponse({"jobs": [job_view(store, j, with_result=False) for j in jobs]})


@router.get("/solves/{job_id}", response_model=Job, responses=UNKNOWN, summary="Follow a job")
def get_job(job_id: JobId, store: StoreDep) -> Response:
    """State, progress (0..1), and the result once done or the error once failed."""
    job = store.job(job_id)
    if job is None:
        return OrjsonResponse({"detail": f"no job {job_id}"}, status_code=404)
    return OrjsonResponse(job_view(store, job))


@router.delete("/solves/{job_id}", response_model=Job, summary="Cancel a queued or running job",
               responses={**UNKNOWN, 401: {"model": Missing},
                          403: {"model": Missing,
                                "description": "neither the job's owner secret nor the server's token"},
                          409: {"model": Missing, "description": "ended or cancelled before"}})
def cancel(job_id: JobId, store: StoreDep, queue: QueueDep, operator: OperatorDep, owner: OwnerDep = None) -> Response:
    """Cancel a queued job, or a running one (its worker is stopped and replaced); needs the job's
    owner secret (X-Owner-Secret) or the server's token."""
    job = store.job(job_id)
    if job is None:
        return OrjsonResponse({"detail": f"no job {job_id}"}, status_code=404)
    if not operator and (owner is None or job["owner"] != owner_hash(owner)):
        return OrjsonResponse({"detail": "cancelling needs the job's owner secret (X-Owner-Secret) "
                                         "or the server's token"}, status_code=403)
    job, was = queue.cancel(job_id)
    if was is None:
        return OrjsonResponse({"detail": f"job {job_id} is {job['state']}; only a queued or running job can be "
                                         "cancelled"}, status_code=409)
    return OrjsonResponse(job_view(store, job, with_result=False))

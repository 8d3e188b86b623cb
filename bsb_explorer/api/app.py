"""The FastAPI application: routers, the job queue's lifetime, the page, plotly.js and the API docs.

`create_app` builds everything around one database file; the queue's executor starts with the app
(lifespan) and stops with it, its running jobs going back to the queue.
"""

from __future__ import annotations

import asyncio
import gc
import importlib
import importlib.util
import inspect
import math
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

import orjson
import plotly
from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, Response
from fastapi.staticfiles import StaticFiles
from fastapi_offline import FastAPIOffline

from .. import paths, registry
from ..jobs import JobQueue, make_executor
from ..store import ModelUnavailable, Store
from . import routes_bsb, routes_jobs, routes_simulations
from .cache import ResponseCache
from .deps import OrjsonResponse
from .fast_reads import FastReads
from .guard import LOOPBACK_NAMES, MAX_BODY, Guard

PLOTLY_JS = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
# Recent FastAPI traces, meters and logs every request through OpenTelemetry unless told not to, which
# costs about as much as serving a cached curve; older versions have no such option.
NO_TELEMETRY = ({"telemetry": {"tracing": False, "metrics": False, "logs": False, "operation_spans": False}}
                if "telemetry" in inspect.signature(FastAPI.__init__).parameters else {})
MAX_QUEUED_PER_CLIENT = 50
MAX_EXPORTS = 2  # exports streamed at once (each keeps a core busy); the others wait for a slot
# A 422 names every bad field but echoes only short inputs, and at most this many errors: an answer
# must not grow with what was sent.
MAX_ERRORS = 20
MAX_ECHO_CHARS = 80


def _renderable(obj: Any) -> Any:
    """`obj` with what JSON cannot hold (non-finite floats, integers beyond 64 bits) as strings."""
    if isinstance(obj, dict):
        return {k: _renderable(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_renderable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj) or isinstance(obj, int) and not -2**63 <= obj < 2**64:
        return str(obj)
    return obj


def _brief(error: dict) -> dict:
    """A validation error with its `input` left out where that is long (a padding field, a huge
    object); the location and message name the field."""
    error = dict(error)
    if "input" in error and len(orjson.dumps(_renderable(error["input"]), default=str)) > MAX_ECHO_CHARS:
        del error["input"]
    return error


class PageFiles(StaticFiles):
    """The page's files (its scripts as JavaScript), asking the browser for an origin-keyed agent cluster
    (Origin-Agent-Cluster).

    The 3D view is another origin of the same site (the viewer's port), which Chromium would otherwise
    run in the page's renderer process: viser's WebGL drawing then shares the charts' main thread. With
    the page's origin keyed on its own, the viewer frame gets a process of its own.
    """

    def file_response(self, full_path: Any, *args: Any, **kwargs: Any) -> Response:
        response = super().file_response(full_path, *args, **kwargs)
        response.headers["Origin-Agent-Cluster"] = "?1"
        # The page is ES modules, which browsers refuse unless served as JavaScript; the type guessed
        # from the host's tables (/etc/mime.types, the Windows registry) need not say so.
        if isinstance(response, FileResponse) and Path(full_path).suffix == ".js":
            response.headers["Content-Type"] = "text/javascript; charset=utf-8"
        return response


def create_app(db_path: str | Path, workers: int | None = None, dask_scheduler: str | None = None,
               token: str | None = None, viewer: Any = None, *,
               max_queued_per_client: int = MAX_QUEUED_PER_CLIENT,
               allowed_hosts: Any = LOOPBACK_NAMES, max_body: int = MAX_BODY, warm_up: bool = False) -> FastAPI:
    """The app over the database at `db_path`, running jobs on `workers` local processes (None: one per
    core; 0: none, jobs only queue) or the Dask cluster at `dask_scheduler`. With a `token`, POST and
    DELETE need `Authorization: Bearer <token>`. `viewer` is the 3D view the viewer routes drive.
    Requests for a Host name not in `allowed_hosts` (None: any) and bodies over `max_body` bytes are
    refused before the app sees them (api/guard.py). With `warm_up`, local workers build the families'
    on-demand NLPs while idle (`jobs.make_executor`), so the first solve a page asks for skips the build."""
    store = Store(db_path)
    queue = JobQueue(store)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        for model in registry.names():  # hash the settings now rather than in the first request
            store.available(model)
        # The ~100,000 objects loaded by now (engine, FastAPI, pydantic) would be traversed by every
        # full collection, about 30 ms that lands on whichever requests are in flight: the p99.
        gc.collect()
        gc.freeze()
        queue.start(make_executor(workers, dask_scheduler, warm_up))
        try:
            yield
        finally:
            queue.stop()
            store.close()

    # /docs (Swagger UI) loads its JavaScript and CSS from the fastapi-offline package rather than a
    # CDN, so it works on a network without internet. No /redoc: its page fetches a logo from a CDN.
    app = FastAPIOffline(title="bsb-explorer", version="0.1.0", redoc_url=None, lifespan=lifespan,
                         default_response_class=OrjsonResponse, **NO_TELEMETRY,
                         description="Balanced state boundaries of a humanoid holding an object: stored results "
                                     "and a solve queue. See docs/API.md.")
    app.state.store = store
    app.state.cache = ResponseCache(store)
    app.state.queue = queue
    app.state.token = token
    app.state.viewer = viewer
    app.state.max_queued_per_client = max_queued_per_client
    app.state.exports = asyncio.Semaphore(MAX_EXPORTS)

    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError) -> Response:
        # FastAPI's own handler fails to render the inf, nan or huge integer it is rejecting (a 500
        # for a 422): echo such inputs as text.
        errors = [_brief(e) for e in exc.errors()[:MAX_ERRORS]]
        return OrjsonResponse({"detail": _renderable(jsonable_encoder(errors))}, status_code=422)

    @app.exception_handler(ModelUnavailable)
    async def model_unavailable(request: Request, exc: ModelUnavailable) -> Response:
        return OrjsonResponse({"detail": str(exc)}, status_code=404)

    # The write token, the Host allow-list and the body limit are checked in front of routing, and
    # then repeated reads of cached answers are served (the last middleware added runs first).
    app.add_middleware(FastReads, cache=app.state.cache)
    app.add_middleware(Guard, token=token, allowed_hosts=allowed_hosts, max_body=max_body)
    app.include_router(routes_bsb.router)
    for family in registry.families():  # each family's own read routes
        if family.routes is not None:
            app.include_router(importlib.import_module(family.routes).router)
    app.include_router(routes_jobs.router)
    app.include_router(routes_simulations.router)
    # The dashboard's viewer routes, where that module is part of the build.
    if importlib.util.find_spec(f"{__package__}.routes_viewer") is not None:
        from . import routes_viewer

        app.include_router(routes_viewer.router)

    @app.get("/static/plotly.min.js", include_in_schema=False)
    async def plotly_js() -> Response:
        # From the installed plotly package: the page works offline, with no CDN.
        return FileResponse(PLOTLY_JS, media_type="text/javascript",
                            headers={"Cache-Control": "public, max-age=86400"})

    static = paths.static_dir()
    if static.is_dir():
        app.mount("/", PageFiles(directory=static, html=True), name="static")
    return app

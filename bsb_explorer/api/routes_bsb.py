"""Read routes of every family: health, models and their parameter ranges, the summary of every stored
sweep, and export (streamed). Each family's own read routes are its `Family.routes` module."""

from __future__ import annotations

import asyncio
import hashlib
import typing
from collections.abc import AsyncIterator, Iterator
from typing import Literal

import orjson
from fastapi import APIRouter, BackgroundTasks, Request
from fastapi.concurrency import iterate_in_threadpool, run_in_threadpool
from fastapi.responses import Response, StreamingResponse
from pydantic.fields import FieldInfo

from .. import registry
from ..family import MASS_STEP
from ..store import Store, csv_chunks
from .deps import OrjsonResponse, StoreDep, cached_response, query_openapi, read_query
from .guard import HEAD_SCOPE_KEY
from .schemas import ExportQuery, Health, Missing, Models, SummaryRows

router = APIRouter(prefix="/api", tags=["bsb"])
NOT_STORED = {404: {"model": Missing, "description": "not stored; queue it with POST /api/solves"}}


@router.get("/health", response_model=Health, summary="Liveness and what the database holds")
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
    return {"name": name, "available": store.available(name), "parameters": parameters,
            "constants": family.constants() if family.constants else {}}


@router.get("/models", response_model=Models, summary="Models and the valid range of each parameter")
async def models(request: Request) -> Response:
    """Every model, whether this build solves it, and the valid range of each parameter."""
    store = request.app.state.store
    # depends on no stored row (no row has model None): only a write by another process clears it
    cached = request.app.state.cache.json(("models",), {"model": None},
                               lambda: {"models": [_model_info(store, m) for m in registry.names()]})
    return cached_response(request, cached, "no models")


@router.get("/summary", response_model=SummaryRows, summary="Critical and transition masses of every stored sweep")
async def summary(request: Request) -> Response:
    """Critical and transition masses of every stored sweep."""
    store = request.app.state.store
    cached = request.app.state.cache.json(("summary",), {}, lambda: {"rows": store.summary()})
    return cached_response(request, cached, "no summary")


def _json_chunks(batches: Iterator[list[dict]]) -> Iterator[bytes]:
    """`{"rows": [...]}`, one chunk per batch of rows."""
    yield b'{"rows":['
    for i, rows in enumerate(batches):
        if rows:
            yield (b"," if i else b"") + orjson.dumps(rows, option=orjson.OPT_SERIALIZE_NUMPY)[1:-1]
    yield b"]}"


def _ndjson_chunks(batches: Iterator[list[dict]]) -> Iterator[bytes]:
    """One JSON row per line."""
    for rows in batches:
        yield b"".join(orjson.dumps(row, option=orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_APPEND_NEWLINE) for row in rows)


EXPORT_TYPES = {"csv": "text/csv", "json": "application/json", "ndjson": "application/x-ndjson"}
EXPORT_WAIT_S = 30.0  # how long an export waits for one of the app's export slots before a 503


class _Slot:
    """One of the app's export slots, given back once, by whichever of the stream's end or the
    response's end comes first."""

    def __init__(self, semaphore: asyncio.Semaphore) -> None:
        self._semaphore: asyncio.Semaphore | None = semaphore

    def release(self) -> None:
        if self._semaphore is not None:
            self._semaphore.release()
            self._semaphore = None


async def _stream(chunks: Iterator[bytes | str], batches: Iterator, slot: _Slot) -> AsyncIterator[bytes | str]:
    """`chunks` (encoded `batches`) advanced in a worker thread, one at a time: SQLite reads and
    encoding stay off the event loop, and the next chunk is read only once the last is sent, so
    memory stays at one batch."""
    try:
        async for chunk in iterate_in_threadpool(chunks):
            yield chunk
    finally:
        slot.release()
        await run_in_threadpool(lambda: (chunks.close(), batches.close()))  # and the export's connection


@router.get("/export", summary="Stored points of one model as CSV, JSON or NDJSON",
            responses={200: {"content": {t: {} for t in EXPORT_TYPES.values()}},
                                  503: {"model": Missing, "description": "every export slot is busy"}},
            openapi_extra=query_openapi(ExportQuery, {"format": "csv", "model": "reduced", "torque_scale": 0.5}))
async def export(request: Request) -> Response:
    """Stored points of one model (no trajectories), filtered like the curve route, as CSV, JSON or
    NDJSON, streamed (a few exports at a time; the others wait for a slot). The ETag changes with
    every write of results; `If-None-Match` with it gives 304."""
    query = read_query(request, ExportQuery)
    store: Store = request.app.state.store
    filters = query.filters()
    digest = hashlib.blake2b(repr((store.generation(), store.settings(query.model)[1], query.format, query.model,
                                   sorted(filters.items()))).encode(), digest_size=12).hexdigest()
    headers = {"ETag": f'"{digest}"', "Cache-Control": "no-cache",
               "Content-Disposition": f'attachment; filename="bsb-{query.model}.{query.format}"'}
    if request.headers.get("if-none-match") == headers["ETag"]:
        return Response(status_code=304, headers=headers)
    if request.scope.get(HEAD_SCOPE_KEY):  # the head of the same (streamed) answer: no slot, no rows read
        return StreamingResponse(iter(()), media_type=EXPORT_TYPES[query.format], headers=headers)
    semaphore: asyncio.Semaphore = request.app.state.exports
    try:
        await asyncio.wait_for(semaphore.acquire(), EXPORT_WAIT_S)
    except TimeoutError:
        return OrjsonResponse({"detail": "every export slot is busy; try again"}, status_code=503,
                              headers={"Retry-After": "5"})
    slot = _Slot(semaphore)
    batches = store.export_batches(query.model, filters)
    chunks = {"csv": lambda: csv_chunks(batches, query.model), "json": lambda: _json_chunks(batches),
              "ndjson": lambda: _ndjson_chunks(batches)}[query.format]()
    release = BackgroundTasks()
    release.add_task(slot.release)
    return StreamingResponse(_stream(chunks, batches, slot), media_type=EXPORT_TYPES[query.format], headers=headers,
                             background=release)

"""What the routers share: the store and queue of the app, the client's identity, query strings read
through the schemas, and the responses built from cached, pre-serialised JSON (with ETag / 304)."""

from __future__ import annotations

import hashlib
from functools import lru_cache
from typing import Annotated, Any, TypeVar
from urllib.parse import parse_qsl

import orjson
from fastapi import Depends, Header, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel, ValidationError

from .. import registry
from ..conditions import canonical
from ..jobs import JobQueue
from ..store import Store
from .cache import Cached
from .fast_reads import cached_headers
from .guard import bearer_matches
from .schemas import POINT_KEYS, OwnerSecret

HINT = "POST /api/solves"


class OrjsonResponse(JSONResponse):
    """JSON through orjson (numpy values allowed)."""

    def render(self, content: Any) -> bytes:
        return orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY)


# Dependencies are async so that FastAPI calls them inline instead of hopping to its thread pool.
async def get_store(request: Request) -> Store:
    return request.app.state.store


async def get_queue(request: Request) -> JobQueue:
    return request.app.state.queue


async def client_id(request: Request) -> str:
    """Who is asking, for the per-client cap on queued jobs: the peer address, which uvicorn takes
    from X-Forwarded-For only when the peer is a proxy named by --forwarded-allow-ips."""
    return request.client.host if request.client else "unknown"


async def is_operator(request: Request) -> bool:
    """Whether the request carries the server's token: it may see and cancel every job."""
    token: str | None = request.app.state.token
    return token is not None and bearer_matches(request.headers.get("authorization"), token)


def owner_hash(secret: str) -> str:
    """What the store keeps of an owner secret: its hash, so the file holds nothing to present."""
    return hashlib.sha256(secret.encode()).hexdigest()[:32]


StoreDep = Annotated[Store, Depends(get_store)]
QueueDep = Annotated[JobQueue, Depends(get_queue)]
ClientDep = Annotated[str, Depends(client_id)]
OperatorDep = Annotated[bool, Depends(is_operator)]
OwnerDep = Annotated[OwnerSecret | None, Header(alias="X-Owner-Secret",
                                                description="the secret POST /api/solves returned")]


def cached_response(request: Request, cached: Cached, missing: str) -> Response:
    """200 with the cached body and its ETag, 304 when the client has that ETag, or 404 with a hint
    to queue the solve when nothing is stored."""
    if cached.body is None:
        return OrjsonResponse({"detail": missing, "hint": HINT}, status_code=404)
    request.app.state.cache.alias(request.scope["path"], request.scope["query_string"], cached)
    headers = {k.decode(): v.decode() for k, v in cached_headers(cached)}
    if request.headers.get("if-none-match") == cached.etag:
        return Response(status_code=304, headers=headers)
    return Response(cached.body, media_type="application/json", headers=headers)


@lru_cache(maxsize=4096)
def _result_keys(condition: Any) -> tuple[dict, tuple]:
    """A (frozen, hashable) condition's rounded key and its response-cache key, worked out once."""
    key = condition.key()
    return key, ("result", *sorted(key.items()))


def result_response(request: Request, condition: Any, missing: str) -> Response:
    """The full stored result of a condition (cached), or 404 with the hint."""
    store: Store = request.app.state.store
    key, cache_key = _result_keys(condition)
    cached = request.app.state.cache.json(cache_key, key, lambda: store.get_result(condition))
    return cached_response(request, cached, missing)


@lru_cache(maxsize=4096)
def _point_keys(query: BaseModel) -> tuple[Any, dict, tuple]:
    """A (frozen, hashable) point query's condition, with its `_result_keys`, worked out once."""
    condition = registry.get(query.model).condition.model_validate(query.model_dump(exclude={"nearest"}))
    return (condition, *_result_keys(condition))


def point_shape(result: dict | None, nearest: dict | None = None) -> dict | None:
    """A stored point as every model's point lookup answers it: the keys of `PointResult`, null where
    this model's results have none."""
    return None if result is None else {k: result.get(k) for k in POINT_KEYS} | {"nearest": nearest}


def point_response(request: Request, query: BaseModel, missing: str) -> Response:
    """The stored point of a point query (cached); with `nearest`, the nearest stored one and its
    distance (0 when this one is stored); else a miss is 404 with the hint and the stored grid about it."""
    store: Store = request.app.state.store
    condition, key, cache_key = _point_keys(query)
    if query.nearest:
        def build() -> dict | None:
            found = store.nearest(condition)
            if found is None:
                return None
            result = store.result_by_key(found[0])
            return point_shape(result, {"condition": result["condition"], "distance": canonical(found[1])})

        # Any new point of this model may be nearer, so any write of it drops the answer.
        cached = request.app.state.cache.json(("nearest", *cache_key), {"model": condition.model}, build)
        return cached_response(request, cached, missing)
    cached = request.app.state.cache.json(cache_key, key, lambda: point_shape(store.get_result(condition)))
    if cached.body is None:
        return OrjsonResponse({"detail": missing, "hint": HINT, "stored_grid": store.stored_grid(condition)},
                              status_code=404)
    return cached_response(request, cached, missing)


Q = TypeVar("Q", bound=BaseModel)


@lru_cache(maxsize=4096)
def _validated(model: type[Q], query_string: str) -> Q | tuple:
    pairs = parse_qsl(query_string, keep_blank_values=True)
    fields = dict(pairs)
    if len(fields) < len(pairs):  # a parameter given twice: which one was meant is not ours to guess
        seen: set[str] = set()
        repeated = [name for name, _ in pairs if name in seen or seen.add(name)]
        return tuple({"type": "repeated_parameter", "loc": (name,), "msg": "given more than once", "input": None}
                     for name in dict.fromkeys(repeated))
    try:
        return model.model_validate(fields)
    except ValidationError as e:
        return tuple(e.errors(include_url=False))


def read_query(request: Request, model: type[Q]) -> Q:
    """The query string validated as `model`, for the hot read routes. FastAPI's own query-model path
    costs about 0.1 ms a request; this validates with the same schema once per distinct query string
    and raises the same 422. Routes declare the parameters with `query_openapi(model)`."""
    result = _validated(model, request.scope["query_string"].decode("latin-1"))
    if isinstance(result, tuple):
        raise RequestValidationError([{**e, "loc": ("query", *e["loc"])} for e in result])
    return result


def query_openapi(model: type[BaseModel], example: dict | None = None) -> dict:
    """The OpenAPI `parameters` of a query model, for a route that reads it with `read_query`, each
    with its value in `example` as its example."""
    schema = model.model_json_schema()
    required = set(schema.get("required", ()))
    example = example or {}
    return {"parameters": [{"name": name, "in": "query", "required": name in required, "schema": prop,
                            **({"description": prop["description"]} if "description" in prop else {}),
                            **({"example": example[name]} if name in example else {})}
                           for name, prop in schema["properties"].items()]}

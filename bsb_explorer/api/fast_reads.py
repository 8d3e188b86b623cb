"""Repeated GETs of cached answers served before routing (pure ASGI, inside the Guard).

The hot read routes (stored curves and points) answer from `ResponseCache`; even then FastAPI's
routing, dependency solving and response classes cost several times the lookup. A request whose path
and raw query string were served from a live cache entry before (`ResponseCache.alias`) is answered
here with the same body and headers, or 304 for a matching If-None-Match; everything else, and every
first request, goes through the app as usual.
"""

from __future__ import annotations

from .cache import Cached, ResponseCache
from .guard import ASGIApp, Receive, Scope, Send


def cached_headers(cached: Cached) -> list[tuple[bytes, bytes]]:
    """The headers of a cached 200 or 304 (the client must revalidate: new solves change answers)."""
    return [(b"etag", cached.etag.encode()), (b"cache-control", b"no-cache")]


class FastReads:
    """Answers GETs that `cache` knows from a live entry; passes everything else to `app`."""

    def __init__(self, app: ASGIApp, cache: ResponseCache) -> None:
        self.app = app
        self.cache = cache

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        cached = (self.cache.lookup(scope["path"], scope["query_string"])
                  if scope["type"] == "http" and scope["method"] == "GET" else None)
        if cached is None:
            await self.app(scope, receive, send)
            return
        etag = cached.etag.encode()
        if any(name == b"if-none-match" and value == etag for name, value in scope["headers"]):
            await send({"type": "http.response.start", "status": 304, "headers": cached_headers(cached)})
            await send({"type": "http.response.body", "body": b""})
            return
        await send({"type": "http.response.start", "status": 200,
                    "headers": [(b"content-length", str(len(cached.body)).encode()),
                                (b"content-type", b"application/json"), *cached_headers(cached)]})
        await send({"type": "http.response.body", "body": cached.body})

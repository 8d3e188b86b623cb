"""What every request passes before the app sees it (one pure ASGI middleware, cheap on the read path):

- the Host allow-list: a page on another name that resolves here (DNS rebinding) gets 400, so it
  cannot drive a loopback server whose writes need no token;
- the write token, checked from the headers before any body is read (off loopback a stranger's
  body is never parsed);
- the body limit: a declared length over `max_body` is 413 before reading, a streamed one is
  counted and cut off at the limit;
- a strict JSON parse of write bodies: duplicate keys, deep nesting and overlong numbers are 422
  naming the body (and the key), where Python's parser would keep the last key, or fail with a 400;
- HEAD on every GET route, answered as GET without the body (the scope says HEAD_SCOPE_KEY, so a
  route whose body is costly, the export, can skip making it).

Everything else (types, ranges, unknown fields) is the pydantic schemas' job.
"""

from __future__ import annotations

import json
import secrets
from collections.abc import Awaitable, Callable, Iterable
from typing import Any

import orjson

Scope = dict[str, Any]
Message = dict[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

MAX_BODY = 8192  # bytes; the largest valid solve request is about 200
MAX_DEPTH = 8  # a solve request nests 2 deep
MAX_NUMBER_CHARS = 64  # a float's repr needs at most 24
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
WRITE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
HEAD_SCOPE_KEY = "bsb_explorer.head"


def bearer_matches(authorization: str | None, token: str) -> bool:
    """Whether an Authorization header carries `token` (the scheme is case-insensitive, RFC 7235),
    compared in constant time."""
    scheme, _, given = (authorization or "").partition(" ")
    return scheme.lower() == "bearer" and secrets.compare_digest(given.strip().encode(), token.encode())


def host_name(host: str) -> str:
    """The name part of a Host header value: lower case, without port or IPv6 brackets."""
    host = host.strip().lower()
    if host.startswith("["):
        return host[1:host.find("]")] if "]" in host else host
    name, _, _port = host.partition(":") if host.count(":") == 1 else (host, "", "")
    return name


class BodyError(ValueError):
    """A body that is not one well-formed, plain JSON document; `loc` names where."""

    def __init__(self, loc: tuple, msg: str) -> None:
        super().__init__(msg)
        self.loc = loc
        self.msg = msg


class _Pairs(list):
    """A JSON object's (key, value) pairs as parsed, so that repeated keys are still visible."""


def _number(text: str) -> str:
    if len(text) > MAX_NUMBER_CHARS:
        raise BodyError(("body",), f"a number of more than {MAX_NUMBER_CHARS} characters")
    return text


def _plain(node: Any, loc: tuple, depth: int) -> Any:
    """`node` with objects as dicts, checked for repeated keys and nesting beyond MAX_DEPTH."""
    if isinstance(node, list):
        if depth >= MAX_DEPTH:
            raise BodyError(loc, f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(node, _Pairs):
            out: dict = {}
            for key, value in node:
                if key in out:
                    raise BodyError((*loc, key), f"duplicate key {key!r}")
                out[key] = _plain(value, (*loc, key), depth + 1)
            return out
        return [_plain(value, (*loc, i), depth + 1) for i, value in enumerate(node)]
    return node


def strict_json(body: bytes) -> Any:
    """The JSON document in `body`; raises BodyError. NaN, Infinity and 1e400 pass: the schemas
    reject them naming the field."""
    try:
        tree = json.loads(body, object_pairs_hook=_Pairs, parse_int=lambda s: int(_number(s)),
                          parse_float=lambda s: float(_number(s)))
    except RecursionError:
        raise BodyError(("body",), f"nested deeper than {MAX_DEPTH} levels") from None
    except json.JSONDecodeError as e:
        raise BodyError(("body",), f"invalid JSON: {e.msg} at character {e.pos}") from None
    except UnicodeDecodeError:
        raise BodyError(("body",), "not UTF-8 text") from None
    return _plain(tree, ("body",), 0)


def is_json(content_type: str | None) -> bool:
    """Whether FastAPI parses a body of this type as JSON (none given counts, as FastAPI does)."""
    if not content_type:
        return True
    kind = content_type.split(";", 1)[0].strip().lower()
    return kind == "application/json" or kind.startswith("application/") and kind.endswith("+json")


async def _answer(send: Send, status: int, detail: Any, headers: Iterable[tuple[bytes, bytes]] = ()) -> None:
    body = orjson.dumps({"detail": detail})
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
                            *headers]})
    await send({"type": "http.response.body", "body": body})


# An answer sent before a body was read closes the connection: the unread body must not be taken
# for the next request.
CLOSE = (b"connection", b"close")


class Guard:
    """The checks above around `app`. `allowed_hosts` None allows any Host (a server behind a proxy
    that checks it); `token` None lets writes through without one (loopback)."""

    def __init__(self, app: ASGIApp, token: str | None, allowed_hosts: Iterable[str] | None = LOOPBACK_NAMES,
                 max_body: int = MAX_BODY) -> None:
        self.app = app
        self.token = token
        self.allowed = None if allowed_hosts is None else frozenset(host_name(h) for h in allowed_hosts)
        self.max_body = max_body

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope["headers"])  # the last of repeated headers; Host must not repeat
        if self.allowed is not None and host_name(headers.get(b"host", b"").decode("latin-1")) not in self.allowed:
            await _answer(send, 400, "this server does not answer to that Host name", [CLOSE])
            return
        method = scope["method"]
        if method == "HEAD":
            await self.app({**scope, "method": "GET", HEAD_SCOPE_KEY: True}, receive, _without_body(send))
            return
        length = headers.get(b"content-length")
        if method not in WRITE_METHODS:
            if length is not None and length.strip() not in (b"", b"0"):
                await _answer(send, 413, "this route takes no body", [CLOSE])
                return
            await self.app(scope, receive, send)
            return
        if self.token is not None and not bearer_matches(headers.get(b"authorization", b"").decode("latin-1"),
                                                         self.token):
            await _answer(send, 401, "a token is required: Authorization: Bearer <token>",
                          [(b"www-authenticate", b"Bearer"), CLOSE])
            return
        if length is not None and (not length.strip().isdigit() or int(length) > self.max_body):
            await _answer(send, 413, f"the body is limited to {self.max_body} bytes", [CLOSE])
            return
        body = await self._read(receive)
        if body is None:
            await _answer(send, 413, f"the body is limited to {self.max_body} bytes", [CLOSE])
            return
        if body and is_json(headers.get(b"content-type", b"").decode("latin-1")):
            try:
                strict_json(body)
            except BodyError as e:
                await _answer(send, 422, [{"type": "json_invalid", "loc": list(e.loc), "msg": e.msg}])
                return
        await self.app(scope, _replay(body, receive), send)

    async def _read(self, receive: Receive) -> bytes | None:
        """The whole body, or None once it passes the limit (reading stops there)."""
        parts, size = [], 0
        while True:
            message = await receive()
            if message["type"] != "http.request":  # the client went away: let the app see that
                return b"".join(parts)
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body:
                return None
            parts.append(chunk)
            if not message.get("more_body", False):
                return b"".join(parts)


def _replay(body: bytes, receive: Receive) -> Receive:
    """A `receive` that gives the buffered body once, then defers to the real one (disconnects)."""
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if not sent:
            sent = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay


def _without_body(send: Send) -> Send:
    """A `send` that passes the head of a GET answer (its Content-Length included) but no body: HEAD."""
    async def head_only(message: Message) -> None:
        if message["type"] == "http.response.body":
            if not message.get("more_body", False):
                await send({"type": "http.response.body", "body": b""})
            return
        await send(message)

    return head_only

"""The read routes' cache of serialised responses, with their ETags, kept honest against the store.

Entries live in an LRU keyed by query, each tagged with the condition values it depends on; a write of
a result by this process's store drops exactly the entries whose condition it matches (the store tells
its write listeners), and a write by another process, seen through the store's generation counter,
drops them all.

A served 200 also records its request's path and query string as an alias of its entry, so that
`FastReads` answers the same request again straight from the entry, before FastAPI routes and
validates it (which costs several times what the cache lookup does). An alias leads only to a live
entry: whatever drops the entry drops the fast answer with it.
"""

from __future__ import annotations

import hashlib
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import orjson

from ..store import Store

SYNC_S = 0.25
"""How often the cache looks for writes by other processes; our own writes drop their entries at once."""


@dataclass(frozen=True)
class Cached:
    """A serialised response and its ETag under its cache key; `body` None caches a known absence."""

    body: bytes | None
    etag: str | None
    key: tuple = ()


class _Entries:
    """LRU of serialised responses, each tagged with the condition values it depends on.

    `generation` follows the database's write counter: an entry built while a write landed is not
    stored (it may predate the write), and an unexplained jump of the counter clears everything.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self.generation: int | None = None
        self._entries: OrderedDict[tuple, tuple[Cached, dict]] = OrderedDict()
        self._lock = threading.Lock()

    def sync(self, generation: int) -> int:
        """Adopt the database's generation, dropping everything if someone else wrote."""
        with self._lock:
            if generation != self.generation:
                self._entries.clear()
                self.generation = generation
            return generation

    def get(self, key: tuple) -> Cached | None:
        with self._lock:
            hit = self._entries.get(key)
            if hit is not None:
                self._entries.move_to_end(key)
                return hit[0]
            return None

    def put(self, key: tuple, value: Cached, depends: dict, generation: int) -> None:
        with self._lock:
            if generation == self.generation:
                self._entries[key] = (value, depends)
                if len(self._entries) > self.size:
                    self._entries.popitem(last=False)

    def written(self, before: int, rows: list[dict]) -> None:
        """Our own write moved the generation from `before` to `before + 1`: drop what it touched."""
        with self._lock:
            if self.generation != before:
                return  # a foreign write came between: the next read clears everything anyway
            self.generation = before + 1
            stale = [k for k, (_, dep) in self._entries.items()
                     if any(all(row.get(c) == v for c, v in dep.items()) for row in rows)]
            for k in stale:
                del self._entries[k]


class ResponseCache:
    """Serialised responses of one store's reads."""

    def __init__(self, store: Store, size: int = 2048) -> None:
        self.store = store
        self._entries = _Entries(size)
        self._synced = -SYNC_S
        self._aliases: OrderedDict[tuple[str, bytes], tuple] = OrderedDict()
        self._alias_size = 2 * size
        store.on_write(self._entries.written)

    def _sync(self) -> int:
        """The generation entries are valid for, looking for foreign writes every SYNC_S."""
        now = time.monotonic()
        if now - self._synced >= SYNC_S:
            self._synced = now
            self._entries.sync(self.store.generation())
        return self._entries.generation

    def alias(self, path: str, query: bytes, cached: Cached) -> None:
        """Have `FastReads` answer this path and raw query string from `cached`'s entry while it lives
        (called once the route has validated the query and served the entry)."""
        if cached.body is not None and self._aliases.get((path, query)) != cached.key:
            self._aliases[(path, query)] = cached.key
            if len(self._aliases) > self._alias_size:
                self._aliases.popitem(last=False)

    def lookup(self, path: str, query: bytes) -> Cached | None:
        """The live entry a request for this path and raw query string was last served from, if any."""
        key = self._aliases.get((path, query))
        if key is None:
            return None
        self._sync()
        return self._entries.get(key)

    def json(self, key: tuple, depends: dict, build: Callable[[], object | None]) -> Cached:
        """The serialised `build()` (None = absent), cached under `key` until a result or curve whose
        condition matches every item of `depends` (e.g. {"model": "reduced", "torque_scale": 1.0}) is
        written. `key` must identify the query fully."""
        generation = self._sync()
        hit = self._entries.get(key)
        if hit is not None:
            return hit
        value = build()
        if value is None:
            cached = Cached(None, None, key)
        else:
            body = orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY)
            cached = Cached(body, '"' + hashlib.blake2b(body, digest_size=12).hexdigest() + '"', key)
        self._entries.put(key, cached, depends, generation)
        return cached

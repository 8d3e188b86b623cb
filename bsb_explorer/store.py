"""The results store: one SQLite file (WAL) with the solved BSB points, the swept curves and the job queue.

Tables (schema version in `PRAGMA user_version`, upgraded by `_MIGRATIONS`):
- `results`: one solved point per row, keyed by `condition_hash(condition, settings)`, with every
  condition parameter as its own column, the outcome (velocity, success, status, iterations, solve
  time, active constraints, momentum rates, onset CoM) and the trajectory and pose as a compressed
  orjson blob (`blobs`: zlib, or zstd with a dictionary of its model trained when the file is
  shipped). The settings hash is a column too, and every query filters on the current one (the
  families' pure-data settings, or whatever settings the store is given), so results of different
  solver settings never mix.
- `curves`: the summary of one sweep (transition, critical mass, ...), keyed like results but without
  the swept parameter; a curve row means the sweep finished.
- `jobs`: the durable solve queue (see jobs.py for how it runs).
- `dictionaries`: those zstd dictionaries, by the id every blob's frame names.
- `meta`: build id of a shipped database and the write generation that keeps caches honest.

Serialised read responses are cached in an LRU keyed by query; a write of a result drops exactly the
entries whose condition it matches, and a write by another process (seen through the generation
counter) drops them all.
"""

from __future__ import annotations

import csv
import hashlib
import io
import os
import sqlite3
import threading
import time
import typing
from collections import OrderedDict
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import orjson
import sqlite_utils
import zstandard

from . import blobs, registry
from .conditions import condition_hash, stable_hash

SCHEMA_VERSION = 2
JOB_STATES = ("queued", "running", "done", "failed", "cancelled")
ACTIVE_STATES = ("queued", "running")
# The outcome fields a result dict carries beside its condition (docs/CONTRACTS.md).
_OUTCOME = {"velocity": float, "success": int, "status": str, "iterations": int, "solve_time_s": float}
_OUTCOME_JSON = ("active", "momentum_rates")
_KNOWN = {"model", "condition", "settings_hash", *_OUTCOME, *_OUTCOME_JSON}
# What a point of a curve carries; the trajectory stays in the blob until a single point is asked for.
POINT_FIELDS = (*_OUTCOME, *_OUTCOME_JSON)
# Significant digits of the numbers in a stored trajectory (the objective, limits and momenta keep full
# precision in their columns). The ~22,000 reduced-order solves are animated, never plotted joint by
# joint: 3 digits keep the shipped file near its 50 MB budget. The few OP3 and lifting solves are
# plotted over time, where 3 digits would show as steps.
BLOB_DIGITS = {"reduced": 3}
DEFAULT_BLOB_DIGITS = 4


def blob_digits(model: str) -> int:
    return BLOB_DIGITS.get(model, DEFAULT_BLOB_DIGITS)


PAGE_SIZE = 8192
"""Page size of a new or shipped file. Rows of ~1.7 kB (zstd blob and columns) packed into 1 kB
pages left a sixth of the file unused; on the full database 8 kB pages came out smallest (47.6 MB
against 53.7 MB at 1 kB, 54.3 MB at 4 kB, 50.3 MB at 16 kB)."""

# How often the response cache looks for writes by other processes; our own writes drop their
# entries at once.
SYNC_S = 0.25


def _dumps(obj: object) -> bytes:
    return orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY)


def _significant(obj: Any, digits: int) -> Any:
    """`obj` with every float array rounded to `digits` significant digits (as numpy arrays)."""
    if isinstance(obj, dict):
        return {k: _significant(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)) and obj:
        first = obj[0][0] if isinstance(obj[0], (list, tuple)) and obj[0] else obj[0]
        if isinstance(first, float):
            try:
                a = np.asarray(obj, dtype=float)
            except ValueError:  # ragged: round its rows one by one
                return [_significant(v, digits) for v in obj]
            with np.errstate(divide="ignore", invalid="ignore"):
                exponent = np.floor(np.log10(np.abs(a)))
            scale = 10.0 ** (digits - 1 - np.where(np.isfinite(exponent), exponent, 0))
            return np.round(a * scale) / scale
        return [_significant(v, digits) for v in obj]
    return obj


def condition_columns() -> dict[str, type]:
    """Every condition parameter of every model and its column type (float or str), read from the
    pydantic models so a new parameter gets its column without a hand-written migration."""
    columns: dict[str, type] = {}
    for family in registry.families():
        for name, field in family.condition.model_fields.items():
            if name != "model":
                columns[name] = float if float in (field.annotation, *typing.get_args(field.annotation)) else str
    return columns


def _v1(db: sqlite_utils.Database) -> None:
    """The first schema: results, curves, jobs, meta."""
    conditions = condition_columns()
    db["results"].create(
        {"key": str, "model": str, "settings_hash": str, **conditions, **_OUTCOME,
         "active": str, "momentum_rates": str, "com_x0": float, "com_y0": float, "blob": bytes, "created": float},
        pk="key",
    )
    db["results"].create_index(["model", "settings_hash", "torque_scale", "bos_scale", "direction", "mass"])
    db["results"].create_index(["model", "settings_hash", "step_length", "masses", "hip_height", "mass"])
    db["curves"].create({"key": str, "model": str, "settings_hash": str, **conditions, "summary": str,
                         "created": float}, pk="key")
    db["jobs"].create(
        {"id": int, "key": str, "kind": str, "model": str, "payload": str, "state": str, "progress": float,
         "priority": int, "client": str, "timeout_s": float, "worker": str, "error": str, "attempts": int,
         "created": float, "started": float, "finished": float},
        pk="id",
        not_null={"key", "kind", "state"},
        defaults={"progress": 0.0, "priority": 0, "attempts": 0},
    )
    db["jobs"].create_index(["state", "priority", "id"])
    # The database itself forbids two live jobs for one key, whatever process submits them.
    db.execute("CREATE UNIQUE INDEX jobs_live_key ON jobs(key) WHERE state IN ('queued', 'running')")
    db["meta"].create({"key": str, "value": str}, pk="key")
    db["meta"].insert({"key": "generation", "value": "0"})


def _v2(db: sqlite_utils.Database) -> None:
    """The zstd dictionaries of the result blobs."""
    db["dictionaries"].create({"id": int, "model": str, "data": bytes}, pk="id")


_MIGRATIONS: list[Callable[[sqlite_utils.Database], None]] = [_v1, _v2]
assert len(_MIGRATIONS) == SCHEMA_VERSION


def rows_to_csv(rows: list[dict], model: str) -> str:
    """`Store.export_rows` as CSV text (a header only when there are no rows)."""
    text = io.StringIO()
    columns = list(rows[0]) if rows else ["model", *registry.get(model).parameters()]
    writer = csv.DictWriter(text, columns, restval="", extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    return text.getvalue()


class ModelUnavailable(LookupError):
    """A model no family of this build is registered for, so nothing of it can be stored or looked up."""


class QueueFull(Exception):
    """A client already has as many queued jobs as it may."""


@dataclass(frozen=True)
class Cached:
    """A serialised response and its ETag; `body` None caches a known absence."""

    body: bytes | None
    etag: str | None


class _ResponseCache:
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


def _q(*names: str) -> str:
    """Column names quoted for SQL (`constraint` is a keyword)."""
    return ", ".join(f'"{n}"' for n in names)


def _where(filters: dict) -> tuple[str, list]:
    """`col = ?` for each filter, `col IS NULL` for None."""
    parts, params = [], []
    for col, value in filters.items():
        if value is None:
            parts.append(f'"{col}" IS NULL')
        else:
            parts.append(f'"{col}" = ?')
            params.append(value)
    return " AND ".join(parts) or "1", params


def _dicts(cursor: sqlite3.Cursor) -> list[dict]:
    """A cursor's rows as dicts."""
    names = [d[0] for d in cursor.description]
    return [dict(zip(names, row)) for row in cursor.fetchall()]


def _outcome(row: dict) -> dict:
    """A row's outcome columns back to Python values, in place: success a bool, JSON parsed."""
    if row.get("success") is not None:
        row["success"] = bool(row["success"])
    for k in _OUTCOME_JSON:
        if k in row:
            row[k] = orjson.loads(row[k])
    return row


class Store:
    """The results and jobs of one SQLite file; safe to share between threads (one connection each)."""

    def __init__(self, path: str | Path, readonly: bool = False, cache_size: int = 2048,
                 settings: Callable[[str], dict] = registry.settings) -> None:
        """The store of the file at `path`; `settings(model)` gives the solver settings whose hash the
        store files new results under and serves (default: the registered families' own)."""
        self.path = Path(path)
        self._solver_settings = settings
        self.readonly = readonly
        self._local = threading.local()
        self._connections: list[sqlite3.Connection] = []
        self._lock = threading.Lock()
        self._settings: dict[str, tuple[dict, str]] = {}
        self._dictionaries: dict[int, zstandard.ZstdCompressionDict] = {}
        self._encoders: dict[str, zstandard.ZstdCompressionDict | None] = {}
        self._cache = _ResponseCache(cache_size)
        self._synced = -SYNC_S
        if readonly:
            version = self.db.execute("PRAGMA user_version").fetchone()[0]
            if version != SCHEMA_VERSION:
                raise RuntimeError(f"{self.path} has schema version {version}, this package reads {SCHEMA_VERSION}")
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._migrate()

    # -- connections and schema -------------------------------------------------------------------

    @property
    def db(self) -> sqlite_utils.Database:
        """This thread's connection."""
        db = getattr(self._local, "db", None)
        if db is None:
            if self.readonly:
                # A shipped file in a read-only folder cannot get the -shm file even a reader of a WAL
                # database needs: read it as immutable. Elsewhere read-only mode sees live writes.
                mode = "mode=ro" if os.access(self.path.parent, os.W_OK) else "immutable=1"
                conn = sqlite3.connect(f"file:{self.path}?{mode}", uri=True, check_same_thread=False)
            else:
                # isolation_level None: every statement commits on its own unless inside _write().
                conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None, check_same_thread=False)
                conn.execute(f"PRAGMA page_size={PAGE_SIZE}")  # no effect on an existing file
                conn.execute("PRAGMA journal_mode=WAL")
                # NORMAL in WAL mode loses nothing when the process is killed, only on power loss.
                conn.execute("PRAGMA synchronous=NORMAL")
            with self._lock:
                self._connections.append(conn)
            db = self._local.db = sqlite_utils.Database(conn)
        return db

    @contextmanager
    def _write(self) -> Iterator[sqlite_utils.Database]:
        """One write transaction, taking the write lock up front so a read-then-write never deadlocks."""
        db = self.db
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
        except BaseException:
            db.conn.execute("ROLLBACK")
            raise
        db.conn.execute("COMMIT")

    def _migrate(self) -> None:
        with self._write() as db:
            version = db.execute("PRAGMA user_version").fetchone()[0]
            if version > SCHEMA_VERSION:
                raise RuntimeError(f"{self.path} has schema version {version}, newer than this package's")
            for number, migration in enumerate(_MIGRATIONS[version:], start=version + 1):
                migration(db)
                db.execute(f"PRAGMA user_version = {number}")
            for table in ("results", "curves"):
                have = db[table].columns_dict
                for name, kind in condition_columns().items():
                    if name not in have:
                        db[table].add_column(name, kind)

    def close(self) -> None:
        """Close every thread's connection (call once no thread uses the store any more)."""
        with self._lock:
            for conn in self._connections:
                conn.close()
            self._connections.clear()
        self._local = threading.local()

    # -- keys -------------------------------------------------------------------------------------

    def settings(self, model: str) -> tuple[dict, str]:
        """The current solver settings of `model` and their hash; raises ModelUnavailable for a model
        no family is registered for."""
        if model not in self._settings:
            try:
                chosen = self._solver_settings(model)
            except registry.UnknownFamily as e:
                raise ModelUnavailable(f"model {model!r} is not available in this build ({e})") from None
            self._settings[model] = (chosen, stable_hash(chosen))
        return self._settings[model]

    def available(self, model: str) -> bool:
        """Whether this build can solve (and so look up) `model`."""
        try:
            self.settings(model)
        except ModelUnavailable:
            return False
        return True

    def result_key(self, condition: Any) -> str:
        """The storage key of one solve of `condition` under the current settings."""
        return condition_hash(condition, self.settings(condition.model)[0])

    @staticmethod
    def curve_condition(model: str, fixed: dict) -> dict:
        """The condition of a sweep over the object mass: every parameter but the mass, defaults filled
        in and rounded, so the same sweep has one form however it was asked for."""
        condition = registry.parse_condition(model, {k: v for k, v in fixed.items() if k != "model"}).key()
        del condition["mass"]
        return condition

    def curve_key(self, model: str, fixed: dict) -> str:
        """The storage key of a sweep: its condition and the settings."""
        return stable_hash({"curve": self.curve_condition(model, fixed), "settings": self.settings(model)[0]})

    @staticmethod
    def rounded(model: str, fields: dict) -> dict:
        """`fields` rounded as the condition's own key() does, so they compare equal to stored columns."""
        full = registry.parse_condition(model, {k: v for k, v in fields.items() if k != "model"}).key()
        return {k: full[k] for k in fields if k != "model"} | {"model": model}

    # -- results ----------------------------------------------------------------------------------

    def _result_row(self, result: dict) -> dict:
        condition = registry.parse_condition(result["model"], result["condition"])
        expected = self.settings(condition.model)[1]
        if result["settings_hash"] != expected:
            raise ValueError(f"result solved with settings {result['settings_hash']}, the engine's are {expected}")
        com = (result.get("trajectory") or {}).get("com") or [[None, None]]
        extra = {k: v for k, v in result.items() if k not in _KNOWN}
        return {
            "key": self.result_key(condition), "model": condition.model, "settings_hash": expected,
            **{k: v for k, v in condition.key().items() if k != "model"},
            **{k: None if result.get(k) is None else cast(result[k]) for k, cast in _OUTCOME.items()},
            **{k: _dumps(result.get(k)).decode() for k in _OUTCOME_JSON},
            "com_x0": com[0][0], "com_y0": com[0][1],
            "blob": blobs.encode(_dumps(_significant(extra, blob_digits(condition.model))),
                                 self._encoding_dictionary(condition.model)),
            "created": time.time(),
        }

    def put_results(self, results: Iterable[dict], curve: tuple[dict, dict] | None = None) -> int:
        """Store solved points (replacing any with the same key) and, for a finished sweep, its
        `curve` = (fixed condition with "model", summary), all in one transaction; returns the count."""
        rows = [self._result_row(r) for r in results]
        touched = list(rows)  # what the response cache must forget: rows name model and condition
        with self._write() as db:
            before = int(db.execute("SELECT value FROM meta WHERE key = 'generation'").fetchone()[0])
            if rows:
                db["results"].insert_all(rows, replace=True)
            if curve is not None:
                fixed, summary = curve
                model = fixed["model"]
                condition = self.curve_condition(model, fixed)
                db["curves"].insert(
                    {"key": self.curve_key(model, condition), "settings_hash": self.settings(model)[1],
                     **condition, "summary": _dumps(summary).decode(), "created": time.time()},
                    replace=True,
                )
                touched.append(condition)
            db.execute("UPDATE meta SET value = ? WHERE key = 'generation'", [str(before + 1)])
        self._cache.written(before, touched)
        return len(rows)

    def put_sweep(self, sweep: dict) -> int:
        """Store a sweep's points and summary (`sweeps.sweep_*` return value; its condition names the model)."""
        return self.put_results(sweep["points"], curve=(sweep["condition"], sweep["summary"]))

    def _decode(self, row: dict) -> dict:
        """A stored row back as the result dict it was stored from."""
        model = row["model"]
        names = registry.get(model).parameters()
        _outcome(row)
        out = {"model": model, "condition": {"model": model, **{n: row[n] for n in names}},
               "settings_hash": row["settings_hash"], **{k: row[k] for k in POINT_FIELDS}}
        return out | orjson.loads(blobs.decode(row["blob"], self._dictionary))

    # -- blob dictionaries ------------------------------------------------------------------------

    def _dictionary(self, ident: int) -> zstandard.ZstdCompressionDict:
        """The zstd dictionary `ident` (kept: it only ever comes from this file's table)."""
        if ident not in self._dictionaries:
            row = self.db.execute("SELECT data FROM dictionaries WHERE id = ?", [ident]).fetchone()
            if row is None:
                raise LookupError(f"{self.path} lacks the zstd dictionary {ident} of a stored blob")
            self._dictionaries[ident] = blobs.load(row[0])
        return self._dictionaries[ident]

    def _encoding_dictionary(self, model: str) -> zstandard.ZstdCompressionDict | None:
        """The dictionary new blobs of `model` are written with: one trained for it, if any. Looked up
        once per store (dictionaries change only in `finalize` and `merge_from`, which reset this);
        a stale None elsewhere only means a zlib blob, which reads as well."""
        if model not in self._encoders:
            row = self.db.execute("SELECT id FROM dictionaries WHERE model = ? ORDER BY id LIMIT 1",
                                  [model]).fetchone()
            self._encoders[model] = None if row is None else self._dictionary(row[0])
        return self._encoders[model]

    def _retrain_dictionaries(self) -> None:
        """Train one dictionary per model on its stored blobs, re-encode them all with it (at the
        model's digits), and drop dictionaries no blob uses any more."""
        rows = self.db.execute("SELECT key, model, blob FROM results WHERE blob IS NOT NULL").fetchall()
        payloads: dict[str, list[tuple[str, bytes]]] = {}
        for key, model, blob in rows:
            value = _significant(orjson.loads(blobs.decode(blob, self._dictionary)), blob_digits(model))
            payloads.setdefault(model, []).append((key, _dumps(value)))
        self._encoders.clear()
        with self._write() as db:
            db.execute("DELETE FROM dictionaries")
            for model, items in payloads.items():
                dictionary = blobs.train([p for _, p in items])
                if dictionary is not None:
                    db["dictionaries"].insert({"id": dictionary.dict_id(), "model": model,
                                               "data": dictionary.as_bytes()}, replace=True)
                    self._dictionaries[dictionary.dict_id()] = dictionary
                db.conn.executemany("UPDATE results SET blob = ? WHERE key = ?",
                                    [(blobs.encode(p, dictionary), key) for key, p in items])

    def get_result(self, condition: Any) -> dict | None:
        """The full stored result (with trajectory and pose) of `condition`, or None."""
        return self.result_by_key(self.result_key(condition))

    def result_by_key(self, key: str) -> dict | None:
        """The full stored result under a storage key, or None."""
        rows = _dicts(self.db.execute("SELECT * FROM results WHERE key = ?", [key]))
        return self._decode(rows[0]) if rows else None

    def _current(self, model: str, filters: dict) -> tuple[str, list]:
        """The WHERE clause of `model`'s rows under the current settings that match `filters`."""
        return _where(self.rounded(model, filters) | {"settings_hash": self.settings(model)[1]})

    def points(self, model: str, filters: dict, order_by: str | tuple[str, ...],
               axes: tuple[str, ...] = (), extra: tuple[str, ...] = ()) -> list[dict]:
        """Stored points of `model` (current settings) matching `filters`, sorted by `order_by`, each as
        {axes..., outcome fields..., extra...}; `axes` may name condition columns or com_x0 / com_y0."""
        where, params = self._current(model, filters)
        order = _q(*((order_by,) if isinstance(order_by, str) else order_by))
        sql = f"SELECT {_q(*axes, *POINT_FIELDS, *extra)} FROM results WHERE {where} ORDER BY {order}"
        return [_outcome(row) for row in _dicts(self.db.execute(sql, params))]

    def axis_means(self, model: str, filters: dict, axis: str, column: str) -> list[tuple[float, float]]:
        """(axis value, mean of `column`) over the stored points matching `filters`, e.g. the onset CoM
        height of every stored hip height."""
        where, params = self._current(model, filters)
        sql = f"SELECT {_q(axis)}, avg({_q(column)}) FROM results WHERE {where} GROUP BY {_q(axis)} ORDER BY {_q(axis)}"
        return [tuple(r) for r in self.db.execute(sql, params).fetchall() if r[1] is not None]

    def curve_summary(self, model: str, fixed: dict) -> dict | None:
        """The summary of a finished sweep over the condition `fixed`, or None if none finished."""
        row = self.db.execute("SELECT summary FROM curves WHERE key = ?", [self.curve_key(model, fixed)]).fetchone()
        return None if row is None else orjson.loads(row[0])

    def curve(self, model: str, fixed: dict) -> dict | None:
        """The points over the object mass of the condition `fixed`, with the sweep's summary:
        {"condition", "stored", "points", "summary"}; `stored` says the sweep finished. None if
        nothing of it is stored."""
        condition = self.curve_condition(model, fixed)
        points = self.points(model, condition, order_by="mass", axes=("mass",))
        summary = self.curve_summary(model, condition)
        if not points and summary is None:
            return None
        return {"condition": condition, "stored": summary is not None, "points": points, "summary": summary}

    def summary(self) -> list[dict]:
        """One row per finished sweep under current settings: its fixed condition and summary."""
        out = []
        for (model,) in self.db.execute("SELECT DISTINCT model FROM curves").fetchall():
            if model not in registry.names():
                continue  # a family this build does not register: nothing of it is served
            names = registry.get(model).parameters()
            rows = self.db.execute(
                f"SELECT {_q(*names)}, summary FROM curves WHERE model = ? AND settings_hash = ? ORDER BY {_q(*names)}",
                [model, self.settings(model)[1]],
            ).fetchall()
            for *values, summary in rows:
                fixed = {n: v for n, v in zip(names, values) if v is not None}
                out.append({"model": model, **fixed, **orjson.loads(summary)})
        return out

    def export_rows(self, model: str, filters: dict) -> list[dict]:
        """Flat rows of stored points of `model` for CSV/JSON export: condition columns, outcome, and
        one column per active-constraint flag and momentum rate (`active.cop`, `momentum_rates.Hdot`)."""
        names = registry.get(model).parameters()
        rows = self.points(model, filters, order_by=names, axes=("model", *names), extra=("settings_hash",))
        for row in rows:
            for k in _OUTCOME_JSON:
                for name, value in (row.pop(k) or {}).items():
                    row[f"{k}.{name}"] = value
        return rows

    def counts(self) -> dict:
        """Results and curves per model under the current solver settings (what the routes serve),
        and jobs per state."""
        results, curves = self._current_counts("results"), self._current_counts("curves")
        jobs = dict(self.db.execute("SELECT state, count(*) FROM jobs GROUP BY state").fetchall())
        return {"results": results, "curves": curves, "jobs": {s: jobs.get(s, 0) for s in JOB_STATES}}

    def solve_seconds(self, model: str) -> float:
        """The summed solve time of `model`'s results under the current settings."""
        where, params = self._current(model, {})
        return self.db.execute(f"SELECT sum(solve_time_s) FROM results WHERE {where}", params).fetchone()[0] or 0.0

    def _current_counts(self, table: str) -> dict[str, int]:
        rows = self.db.execute(f"SELECT model, settings_hash, count(*) FROM {table} GROUP BY model, settings_hash")
        return {model: n for model, digest, n in rows.fetchall() if digest == self._current_hash(model)}

    def _current_hash(self, model: str) -> str | None:
        """The settings hash `model` is served under, None for a model this build does not solve."""
        return self.settings(model)[1] if self.available(model) else None

    # -- response cache ---------------------------------------------------------------------------

    def cached_json(self, key: tuple, depends: dict, build: Callable[[], object | None]) -> Cached:
        """The serialised `build()` (None = absent), cached under `key` until a result or curve whose
        condition matches every item of `depends` (e.g. {"model": "reduced", "torque_scale": 1.0}) is
        written. `key` must identify the query fully."""
        now = time.monotonic()
        if now - self._synced >= SYNC_S:
            self._synced = now
            self._cache.sync(int(self.db.execute("SELECT value FROM meta WHERE key = 'generation'").fetchone()[0]))
        generation = self._cache.generation
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        value = build()
        if value is None:
            cached = Cached(None, None)
        else:
            body = _dumps(value)
            cached = Cached(body, '"' + hashlib.blake2b(body, digest_size=12).hexdigest() + '"')
        self._cache.put(key, cached, depends, generation)
        return cached

    # -- jobs -------------------------------------------------------------------------------------

    @staticmethod
    def _jobs(cursor: sqlite3.Cursor) -> list[dict]:
        jobs = _dicts(cursor)
        for job in jobs:
            job["payload"] = orjson.loads(job["payload"])
        return jobs

    def submit_job(self, kind: str, key: str, payload: dict, model: str | None = None, priority: int = 0,
                   client: str | None = None, timeout_s: float | None = None,
                   max_queued: int | None = None) -> tuple[dict, bool]:
        """Queue a job unless one with the same `key` is queued or running; returns (job, created).
        Raises QueueFull when `client` already has `max_queued` queued jobs."""
        with self._write() as db:
            live = self._jobs(db.execute("SELECT * FROM jobs WHERE key = ? AND state IN ('queued', 'running')", [key]))
            if live:
                return live[0], False
            if max_queued is not None and client is not None:
                (n,) = db.execute("SELECT count(*) FROM jobs WHERE client = ? AND state = 'queued'",
                                  [client]).fetchone()
                if n >= max_queued:
                    raise QueueFull(f"{client} has {n} queued jobs, the most allowed")
            (job,) = self._jobs(db.execute(
                "INSERT INTO jobs (key, kind, model, payload, state, priority, client, timeout_s, created) "
                "VALUES (?, ?, ?, ?, 'queued', ?, ?, ?, ?) RETURNING *",
                [key, kind, model, _dumps(payload).decode(), priority, client, timeout_s, time.time()],
            ))
        return job, True

    def claim_job(self, worker: str) -> dict | None:
        """Take the next queued job (lowest priority number, then oldest) and mark it running."""
        jobs = self._jobs(self.db.execute(
            "UPDATE jobs SET state = 'running', started = ?, worker = ?, progress = 0 WHERE id = "
            "(SELECT id FROM jobs WHERE state = 'queued' ORDER BY priority, id LIMIT 1) RETURNING *",
            [time.time(), worker],
        ))
        return jobs[0] if jobs else None

    def update_job(self, job_id: int, **fields: Any) -> None:
        """Set progress or worker of a running job."""
        assert set(fields) <= {"progress", "worker"}
        self.db["jobs"].update(job_id, fields)

    def finish_job(self, job_id: int, state: str, error: str | None = None) -> None:
        """Mark a running job done or failed."""
        assert state in ("done", "failed")
        self.db.execute(
            "UPDATE jobs SET state = ?, error = ?, finished = ?, "
            "progress = CASE WHEN ? = 'done' THEN 1 ELSE progress END WHERE id = ? AND state = 'running'",
            [state, error, time.time(), state, job_id],
        )

    def release_job(self, job_id: int) -> None:
        """Put a running job back in the queue (its runner stopped under it)."""
        self.db.execute("UPDATE jobs SET state = 'queued', worker = NULL WHERE id = ? AND state = 'running'", [job_id])

    def cancel_job(self, job_id: int) -> tuple[dict | None, bool]:
        """Cancel a queued job; returns the job as it is afterwards (None if unknown) and whether this
        call cancelled it (False for one running, ended or cancelled before)."""
        cursor = self.db.execute("UPDATE jobs SET state = 'cancelled', finished = ? WHERE id = ? AND state = 'queued'",
                                 [time.time(), job_id])
        return self.job(job_id), cursor.rowcount == 1

    def requeue_interrupted(self, max_attempts: int = 3) -> int:
        """At start: put the jobs a dead process left running back in the queue; one interrupted
        `max_attempts` times fails instead, so a job that kills its host cannot loop for ever."""
        with self._write() as db:
            db.execute(
                "UPDATE jobs SET state = 'failed', finished = ?, error = 'interrupted ' || (attempts + 1) || ' times' "
                "WHERE state = 'running' AND attempts + 1 >= ?", [time.time(), max_attempts])
            cursor = db.execute(
                "UPDATE jobs SET state = 'queued', attempts = attempts + 1, worker = NULL WHERE state = 'running'")
        return cursor.rowcount

    def job(self, job_id: int) -> dict | None:
        """One job row, or None."""
        jobs = self._jobs(self.db.execute("SELECT * FROM jobs WHERE id = ?", [job_id]))
        return jobs[0] if jobs else None

    def jobs(self, state: str | None = None, limit: int = 100, ids: list[int] | None = None) -> list[dict]:
        """The newest jobs, optionally only those in one state or with the given ids."""
        where, params = _where({"state": state} if state else {})
        if ids is not None:
            where += f" AND id IN ({', '.join('?' * len(ids))})"
            params += ids
            limit = len(ids)
        sql = f"SELECT * FROM jobs WHERE {where} ORDER BY id DESC LIMIT ?"
        return self._jobs(self.db.execute(sql, [*params, limit]))

    # -- shipping ---------------------------------------------------------------------------------

    def meta(self, key: str) -> str | None:
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", [key]).fetchone()
        return None if row is None else row[0]

    def set_meta(self, key: str, value: str) -> None:
        self.db["meta"].insert({"key": key, "value": value}, replace=True)

    def merge_from(self, source: str | Path) -> int:
        """Copy results and curves missing here from another store's file (a newer shipped database
        into the user's copy); returns the number of results added."""
        added = 0
        # ATTACH cannot happen inside a transaction, hence outside _write().
        self.db.execute("ATTACH DATABASE ? AS src", [f"file:{source}?immutable=1"])
        try:
            with self._write() as db:
                for table in ("dictionaries", "results", "curves"):  # the dictionaries their blobs name
                    theirs = {r[1] for r in db.execute(f"PRAGMA src.table_info({table})").fetchall()}
                    if not theirs:  # a file from before that table
                        continue
                    cols = _q(*(c for c in db[table].columns_dict if c in theirs))
                    n = db.execute(f"INSERT OR IGNORE INTO {table} ({cols}) SELECT {cols} FROM src.{table}").rowcount
                    added += n if table == "results" else 0
                db.execute("UPDATE meta SET value = value + 1 WHERE key = 'generation'")
        finally:
            self.db.execute("DETACH DATABASE src")
        self._encoders.clear()  # the source's dictionaries may be the first of a model here
        return added

    def finalize(self) -> None:
        """Make the file fit to ship: drop the jobs (the manifest records failures) and the results of
        superseded solver settings, compact it, and leave WAL mode so it reads from a read-only folder
        as one self-contained file."""
        # Leaving WAL mode needs the only connection to the file.
        self.close()
        self.db.execute("DELETE FROM jobs")
        # Results of superseded solver settings can never be served by this build: they only take space.
        stored = self.db.execute("SELECT DISTINCT model FROM results UNION SELECT model FROM curves")
        for model in {r[0] for r in stored}:
            current = self._current_hash(model)
            if current is None:  # which of its settings is current is not known here: keep them all
                continue
            for table in ("results", "curves"):
                self.db.execute(f"DELETE FROM {table} WHERE model = ? AND settings_hash != ?", [model, current])
        # One precision per model however the file was built, and dictionaries fitted to what it holds.
        self._retrain_dictionaries()
        self.db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        self.db.execute("PRAGMA journal_mode=DELETE")  # a page size change needs a rollback journal
        self.db.execute(f"PRAGMA page_size={PAGE_SIZE}")
        self.db.execute("VACUUM")

    def integrity(self) -> str:
        """`PRAGMA integrity_check`: "ok" for a sound file."""
        return self.db.execute("PRAGMA integrity_check").fetchone()[0]

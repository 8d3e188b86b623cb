"""The results store: one SQLite file (WAL) with the solved BSB points, the swept curves and the job queue.

Tables (schema version in `PRAGMA user_version`, upgraded by `schema.MIGRATIONS`):
- `results`: one solved point per row, keyed by `condition_hash(condition, settings)`, with every
  condition parameter as its own column, the outcome (velocity, success, status, iterations, solve
  time, active constraints, momentum rates, onset CoM) and the trajectory and pose as a compressed
  orjson blob (`blobs`: zlib, or zstd with a dictionary of its model trained when the file is
  shipped). The settings hash is a column too, and every query filters on the current one (the
  families' pure-data settings, or whatever settings the store is given), so results of different
  solver settings never mix.
- `curves`: the summary of one sweep (transition, critical mass, ...), keyed like results but without
  the swept parameter; a curve row means the sweep finished.
- `jobs`: the durable solve queue (see jobs.py for how it runs), with random ids and owners.
- `dictionaries`: those zstd dictionaries, by the id every blob's frame names.
- `meta`: build id of a shipped database and the write generation that keeps caches honest.
- `simulations` (made on first write, outside the schema versions): MuJoCo validation rows
  (`simulations`, issue 14).
- `duals` (made on first write, outside the schema versions): the solver multipliers of stored
  results, which start the solves of conditions not stored (`duals`).

One module per concern: `schema` (the file, migrations, SQL helpers), `results` (keys, writes,
queries), `job_rows` (the queue's rows), `shipping` (meta, merge, finalize), `simulations` and
`duals` (their tables). `Store` joins them over one connection per thread. Nothing outside this
package writes SQL.
"""

from __future__ import annotations

import sqlite3
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import sqlite_utils
import zstandard

from .. import registry
from ..blobs import digits as blob_digits
from ..simulation.settings import settings as simulation_settings
from .duals import Duals
from .files import copy_database
from .job_rows import ACTIVE_STATES, JOB_STATES, JobRows, QueueFull
from .results import POINT_FIELDS, ModelUnavailable, Results, csv_chunks, rows_to_csv
from .schema import KEYED_VERSION, PAGE_SIZE, SCHEMA_VERSION, condition_columns, connect, migrate, schema_version
from .shipping import FileInUse, Shipping
from .simulations import Simulations

__all__ = ["ACTIVE_STATES", "JOB_STATES", "PAGE_SIZE", "POINT_FIELDS", "SCHEMA_VERSION", "FileInUse",
           "ModelUnavailable", "QueueFull", "Store", "blob_digits", "condition_columns", "copy_database", "csv_chunks",
           "rows_to_csv"]

WriteListener = Callable[[int, list[dict]], None]
"""Told of each write of results: (the generation before it, the rows and curve conditions written)."""


class Store(Results, JobRows, Shipping, Simulations, Duals):
    """The results and jobs of one SQLite file; safe to share between threads (one connection each)."""

    def __init__(self, path: str | Path, readonly: bool = False,
                 settings: Callable[[str], dict] = registry.settings,
                 simulation_settings: Callable[[], dict] = simulation_settings) -> None:
        """The store of the file at `path`; `settings(model)` gives the solver settings whose hash the
        store files new results under and serves (default: the registered families' own), and
        `simulation_settings()` those of the MuJoCo runs, hashed with them for simulation rows."""
        self.path = Path(path)
        self._solver_settings = settings
        self._simulation_settings = simulation_settings
        self._simulation_hashes: dict[str, str] = {}
        self.readonly = readonly
        self._local = threading.local()
        self._connections: list[sqlite3.Connection] = []
        self._lock = threading.Lock()
        self._settings: dict[str, tuple[dict, str]] = {}
        self._dictionaries: dict[int, zstandard.ZstdCompressionDict] = {}
        self._encoders: dict[str, zstandard.ZstdCompressionDict | None] = {}
        self._listeners: list[WriteListener] = []
        if readonly:
            version = schema_version(self.db)
            if version != SCHEMA_VERSION:
                raise RuntimeError(f"{self.path} has schema version {version}, this package reads {SCHEMA_VERSION}")
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self._write() as db:
                if 0 < migrate(db, self.path) < KEYED_VERSION:
                    self.rekey(db)

    @property
    def db(self) -> sqlite_utils.Database:
        """This thread's connection."""
        db = getattr(self._local, "db", None)
        if db is None:
            conn = connect(self.path, self.readonly)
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

    def on_write(self, listener: WriteListener) -> None:
        """Have `listener` told of every write of results by this store (a response cache)."""
        self._listeners.append(listener)

    def _written(self, before: int, touched: list[dict]) -> None:
        for listener in self._listeners:
            listener(before, touched)

    def close(self) -> None:
        """Close every thread's connection (call once no thread uses the store any more)."""
        with self._lock:
            for conn in self._connections:
                conn.close()
            self._connections.clear()
        self._local = threading.local()

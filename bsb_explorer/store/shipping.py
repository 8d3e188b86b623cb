"""Shipping the file: the meta table (build id, write generation), merging a newer shipped file into a
user's copy, and `finalize`, which drops jobs and superseded results, re-encodes the blobs with zstd
dictionaries trained per model, and compacts the file."""

from __future__ import annotations

import sqlite3
from collections.abc import Callable
from pathlib import Path

import orjson
import sqlite_utils
import zstandard

from .. import blobs
from .duals import DUALS_COLUMNS
from .duals import TABLE as DUALS
from .schema import PAGE_SIZE, dumps, q


class FileInUse(RuntimeError):
    """`finalize` needs the only connection to the file, and another process holds one."""


class Shipping:
    """Meta rows, merging and finalizing (a part of `Store`)."""

    db: sqlite_utils.Database
    _dictionaries: dict[int, zstandard.ZstdCompressionDict]
    _encoders: dict[str, zstandard.ZstdCompressionDict | None]
    _write: Callable
    _dictionary: Callable
    _current_hash: Callable
    close: Callable
    path: Path
    clear_jobs: Callable[[], None]
    _drop_orphan_duals: Callable

    def generation(self) -> int:
        """The write counter: every write of results moves it on, so a cache can tell it is stale."""
        return int(self.meta("generation"))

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
                for table in ("dictionaries", "results", "curves", DUALS):  # the dictionaries their blobs name
                    theirs = {r[1] for r in db.execute(f"PRAGMA src.table_info({table})").fetchall()}
                    if not theirs:  # a file from before that table
                        continue
                    if table == DUALS:
                        db[DUALS].create(DUALS_COLUMNS, pk="key", if_not_exists=True)
                    cols = q(*(c for c in db[table].columns_dict if c in theirs))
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
        self.close()
        # Leaving WAL mode needs the only connection to the file, so it comes first: beside another
        # build or a server on the same file, finalize then stops before it has changed anything (it
        # used to drop the other build's queued jobs and only then fail on the lock).
        timeout = self.db.execute("PRAGMA busy_timeout").fetchone()[0]
        self.db.execute("PRAGMA busy_timeout=0")  # another build holds the file for hours: no use waiting
        try:
            self.db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
            self.db.execute("PRAGMA journal_mode=DELETE")  # a page size change needs a rollback journal
        except sqlite3.OperationalError as err:
            raise FileInUse(f"{self.path} is open in another process (a build or a server): "
                            "finalize it once that has ended") from err
        finally:
            self.db.execute(f"PRAGMA busy_timeout={int(timeout)}")
        self.clear_jobs()
        # Results of superseded solver settings can never be served by this build: they only take space.
        stored = self.db.execute("SELECT DISTINCT model FROM results UNION SELECT model FROM curves")
        for model in {r[0] for r in stored}:
            current = self._current_hash(model)
            if current is None:  # which of its settings is current is not known here: keep them all
                continue
            for table in ("results", "curves"):
                self.db.execute(f"DELETE FROM {table} WHERE model = ? AND settings_hash != ?", [model, current])
        self._drop_orphan_duals(self.db)
        # One precision per model however the file was built, and dictionaries fitted to what it holds.
        self._retrain_dictionaries()
        self.db.execute(f"PRAGMA page_size={PAGE_SIZE}")
        self.db.execute("VACUUM")

    def integrity(self) -> str:
        """`PRAGMA integrity_check`: "ok" for a sound file."""
        return self.db.execute("PRAGMA integrity_check").fetchone()[0]

    def _retrain_dictionaries(self) -> None:
        """Train one dictionary per model on its stored blobs, re-encode them all with it (at the
        model's digits), and drop dictionaries no blob uses any more."""
        rows = self.db.execute("SELECT key, model, blob FROM results WHERE blob IS NOT NULL").fetchall()
        payloads: dict[str, list[tuple[str, bytes]]] = {}
        for key, model, blob in rows:
            value = blobs.stored_form(orjson.loads(blobs.decode(blob, self._dictionary)), model)
            payloads.setdefault(model, []).append((key, dumps(value)))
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

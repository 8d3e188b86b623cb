"""The store's file: its schema (version in `PRAGMA user_version`, upgraded by `MIGRATIONS`), how a
connection to it is opened, and the SQL helpers the other store modules share."""

from __future__ import annotations

import os
import sqlite3
import typing
from collections.abc import Callable
from pathlib import Path

import orjson
import sqlite_utils

from .. import registry

SCHEMA_VERSION = 3
KEYED_VERSION = 3
"""Files of an older version store keys hashed from other condition field names (`_v3`)."""
# The outcome fields a result dict carries beside its condition (docs/CONTRACTS.md), each a column.
OUTCOME = {"velocity": float, "success": int, "status": str, "iterations": int, "solve_time_s": float}
OUTCOME_JSON = ("active", "momentum_rates")  # JSON text columns
PAGE_SIZE = 8192
"""Page size of a new or shipped file. Rows of ~1.7 kB (zstd blob and columns) packed into 1 kB
pages left a sixth of the file unused; on the full database 8 kB pages came out smallest (47.6 MB
against 53.7 MB at 1 kB, 54.3 MB at 4 kB, 50.3 MB at 16 kB)."""

def dumps(obj: object) -> bytes:
    return orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY)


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
        {"key": str, "model": str, "settings_hash": str, **conditions, **OUTCOME,
         "active": str, "momentum_rates": str, "com_x0": float, "com_y0": float, "blob": bytes, "created": float},
        pk="key",
    )
    db["results"].create_index(["model", "settings_hash", "torque_scale", "bos_scale", "direction", "mass"])
    db["results"].create_index(["model", "settings_hash", "step_length", "description", "hip_height", "mass"])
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


def _v3(db: sqlite_utils.Database) -> None:
    """The OP3 condition's `masses` named for what it holds, the OP3 `description` (SQLite carries the
    index along). Keys hash the condition's field names, so rows under the current settings are
    re-keyed as the file is opened (`Results.rekey`, for files older than `KEYED_VERSION`)."""
    for table in ("results", "curves"):
        if "masses" in db[table].columns_dict:
            db.execute(f'ALTER TABLE "{table}" RENAME COLUMN masses TO description')


MIGRATIONS: list[Callable[[sqlite_utils.Database], None]] = [_v1, _v2, _v3]
assert len(MIGRATIONS) == SCHEMA_VERSION


def q(*names: str) -> str:
    """Column names quoted for SQL (`constraint` is a keyword)."""
    return ", ".join(f'"{n}"' for n in names)


def where(filters: dict) -> tuple[str, list]:
    """`col = ?` for each filter, `col IS NULL` for None."""
    parts, params = [], []
    for col, value in filters.items():
        if value is None:
            parts.append(f'"{col}" IS NULL')
        else:
            parts.append(f'"{col}" = ?')
            params.append(value)
    return " AND ".join(parts) or "1", params


def dicts(cursor: sqlite3.Cursor) -> list[dict]:
    """A cursor's rows as dicts."""
    names = [d[0] for d in cursor.description]
    return [dict(zip(names, row)) for row in cursor.fetchall()]




def connect(path: Path, readonly: bool) -> sqlite3.Connection:
    """A connection to the file: read-only, or in WAL mode with autocommit (writes batch in `BEGIN`)."""
    if readonly:
        # A shipped file in a read-only folder cannot get the -shm file even a reader of a WAL
        # database needs: read it as immutable. Elsewhere read-only mode sees live writes.
        mode = "mode=ro" if os.access(path.parent, os.W_OK) else "immutable=1"
        return sqlite3.connect(f"file:{path}?{mode}", uri=True, check_same_thread=False)
    # isolation_level None: every statement commits on its own unless inside a transaction.
    conn = sqlite3.connect(path, timeout=30.0, isolation_level=None, check_same_thread=False)
    conn.execute(f"PRAGMA page_size={PAGE_SIZE}")  # no effect on an existing file
    conn.execute("PRAGMA journal_mode=WAL")
    # NORMAL in WAL mode loses nothing when the process is killed, only on power loss.
    conn.execute("PRAGMA synchronous=NORMAL")
    return conn


def schema_version(db: sqlite_utils.Database) -> int:
    return db.execute("PRAGMA user_version").fetchone()[0]


def migrate(db: sqlite_utils.Database, path: Path) -> int:
    """Bring the file (inside a write transaction) to SCHEMA_VERSION, and give every condition
    parameter of every registered family its column and every job its owner column; returns the
    version the file had (0: new)."""
    version = schema_version(db)
    if version > SCHEMA_VERSION:
        raise RuntimeError(f"{path} has schema version {version}, newer than this package's")
    for number, migration in enumerate(MIGRATIONS[version:], start=version + 1):
        migration(db)
        db.execute(f"PRAGMA user_version = {number}")
    for table in ("results", "curves"):
        have = db[table].columns_dict
        for name, kind in condition_columns().items():
            if name not in have:
                db[table].add_column(name, kind)
    # Job owners, added to a file of the same schema version (older builds and the shipped file still read it).
    if "owner" not in db["jobs"].columns_dict:
        db["jobs"].add_column("owner", str)
        db["jobs"].create_index(["owner", "created"])
    return version

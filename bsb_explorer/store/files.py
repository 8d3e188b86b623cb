"""Whole database files: a consistent copy of one, whatever state its writer is in. Needs nothing of the
rest of the store, so the path helpers can use it."""

from __future__ import annotations

import os
import sqlite3
from contextlib import closing
from pathlib import Path


def copy_database(source: str | Path, target: str | Path) -> None:
    """Copy the database at `source` to `target` with SQLite's backup API, so a live or WAL-mode source
    (a build still writing) copies consistently. A source in a read-only folder (a shipped file in
    site-packages, where SQLite cannot make its -shm/-wal files) is read as immutable instead."""
    mode = "mode=ro" if os.access(Path(source).parent, os.W_OK) else "immutable=1"
    src = sqlite3.connect(f"file:{source}?{mode}", uri=True)
    with closing(src), closing(sqlite3.connect(target)) as dst:
        src.backup(dst)

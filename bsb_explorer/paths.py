"""Where the package's data lives: the page (static/), the shipped database (precomputed/) and the
user's writable copy of it.

In a checkout, static/ and precomputed/ sit next to the package; a non-editable install packages them
as `bsb_explorer/static` and `bsb_explorer/precomputed` (pyproject's package-dir). Both layouts are
resolved here and nowhere else. The installed package is never written to: the server works on a copy
of the shipped database in the user data directory.
"""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
DB_NAME = "bsb.sqlite"
MANIFEST_NAME = "MANIFEST.json"


def _resource(name: str) -> Path:
    """`bsb_explorer/<name>` when installed, else `<checkout>/<name>`."""
    installed = PACKAGE / name
    return installed if installed.is_dir() else PACKAGE.parent / name


def static_dir() -> Path:
    """The page: index.html, its ES modules (main.js the entry), style.css."""
    return _resource("static")


def precomputed_dir() -> Path:
    """The folder of the shipped database and its manifest."""
    return _resource("precomputed")


def shipped_db() -> Path:
    """The database built by `bsb-explorer precompute` and shipped with the package (may be absent)."""
    return precomputed_dir() / DB_NAME


def data_dir() -> Path:
    """The user's writable data folder: $BSB_EXPLORER_DATA, else $XDG_DATA_HOME/bsb-explorer, else
    ~/.local/share/bsb-explorer."""
    if env := os.environ.get("BSB_EXPLORER_DATA"):
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(xdg) / "bsb-explorer"


def cache_dir() -> Path:
    """Where rebuildable machine-specific files go (compiled derivatives, `native`): $BSB_EXPLORER_CACHE,
    else $XDG_CACHE_HOME/bsb-explorer, else ~/.cache/bsb-explorer."""
    if env := os.environ.get("BSB_EXPLORER_CACHE"):
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(xdg) / "bsb-explorer"


def user_db() -> Path:
    """The user's working database, a copy of the shipped one plus whatever the user solved."""
    return data_dir() / DB_NAME


def writable_db(db: str | Path | None = None) -> Path:
    """The database a server writes to: `db` if given, else the user copy, made from the shipped
    database the first time (SQLite's backup API, so a live or WAL-mode source copies consistently)."""
    from .store.files import copy_database

    if db is not None:
        return Path(db)
    target = user_db()
    source = shipped_db()
    if not target.exists() and source.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_suffix(".partial")
        copy_database(source, partial)
        partial.replace(target)
    return target


def readable_db(db: str | Path | None = None) -> Path:
    """The database a read-only command uses: `db` if given, else the user copy if it exists, else the
    shipped database."""
    if db is not None:
        return Path(db)
    return user_db() if user_db().exists() else shipped_db()

"""The `duals` table: the solver multipliers of stored results, for warm starts only.

A continuation step started from a neighbour's primal and dual solution takes a fraction of a cold
solve's iterations; from the primal solution alone it takes about as many (docs/BENCHMARKS.md). So a
solve queued for a condition not stored starts from its nearest stored neighbour's multipliers as
well as its motion. They are thousands of numbers that no answer of the API carries, so they live
beside the results rather than in their blobs: one row per result key, made on first write (files
written before it read unchanged), dropped with their result by `finalize`.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
import sqlite_utils

TABLE = "duals"
DUALS_COLUMNS = {"key": str, "blob": bytes}


FORMAT = 1
"""Blob layout: a little-endian int32 header (format, size and count of g's multipliers, size and count
of x's), then for g and for x the kept indices as int32 gaps and their values as float32, zlib-compressed.
float32 holds a multiplier to 6e-8 of itself, far finer than what a warm start needs (`DUAL_FLOOR`
leaves out everything below 1e-6); against full-precision JSON it stores the shipped suite's in
1.7 MB rather than 4.7 MB."""


def pack(duals: dict[str, Any]) -> bytes:
    """A result's sparse multipliers (`{"size_g", "g", "lam_g", "size_x", "x", "lam_x"}`: sizes,
    indices and values, `problems.op3_bsb.sparse_duals`) as a compressed blob."""
    header = [FORMAT]
    body = []
    for name in ("g", "x"):
        index = np.asarray(duals[name], dtype=np.int64)
        header += [int(duals[f"size_{name}"]), index.size]
        body += [np.diff(index, prepend=0).astype("<i4").tobytes(),
                 np.asarray(duals[f"lam_{name}"], dtype="<f4").tobytes()]
    return zlib.compress(np.asarray(header, dtype="<i4").tobytes() + b"".join(body), 9)


def unpack(blob: bytes) -> dict[str, Any]:
    """The sparse multipliers `pack` stored (values as float64 arrays)."""
    data = zlib.decompress(blob)
    header = np.frombuffer(data[:20], dtype="<i4")
    if header[0] != FORMAT:
        raise ValueError(f"multipliers of format {header[0]}, this package reads {FORMAT}")
    out: dict[str, Any] = {}
    at = 20
    for name, (size, count) in zip(("g", "x"), (header[1:3], header[3:5])):
        gaps = np.frombuffer(data[at:at + 4 * count], dtype="<i4")
        values = np.frombuffer(data[at + 4 * count:at + 8 * count], dtype="<f4")
        at += 8 * count
        out |= {f"size_{name}": int(size), name: np.cumsum(gaps).tolist(), f"lam_{name}": values.astype(float).tolist()}
    return out


class Duals:
    """The `duals` table (a part of `Store`, which provides `db`, `nearest` and `result_by_key`)."""

    db: sqlite_utils.Database
    nearest: Callable[..., tuple[str, float] | None]
    result_by_key: Callable[[str], dict | None]

    @staticmethod
    def _put_duals(db: sqlite_utils.Database, rows: Iterable[tuple[str, dict]]) -> None:
        """Store (result key, sparse multipliers) pairs, replacing, inside the caller's transaction."""
        records = [{"key": key, "blob": pack(duals)} for key, duals in rows]
        if records:
            db[TABLE].insert_all(records, pk="key", replace=True, columns=DUALS_COLUMNS)

    def nearest_with_duals(self, condition: Any, scales: dict[str, float]) -> dict | None:
        """The stored successful result nearest `condition` that has multipliers (`Results.nearest`
        with `scales`: fields not in it match exactly, a null one in `condition` only a null one), with
        them under `warm_start` (as `problems.op3_bsb.solve_op3` reads a warm start), or None."""
        if TABLE not in self.db.table_names():
            return None
        found = self.nearest(condition, scales, among=TABLE)
        result = None if found is None else self.result_by_key(found[0])
        if result is None or "warm_start" not in result:
            return None
        blob = self.db.execute(f"SELECT blob FROM {TABLE} WHERE key = ?", [found[0]]).fetchone()[0]
        return {"condition": result["condition"], "success": True,
                "warm_start": {"x": result["warm_start"]["x"], "duals": unpack(blob)}}

    def duals_count(self) -> int:
        """How many results have multipliers stored."""
        if TABLE not in self.db.table_names():
            return 0
        return self.db.execute(f"SELECT count(*) FROM {TABLE}").fetchone()[0]

    @staticmethod
    def _drop_orphan_duals(db: sqlite_utils.Database) -> None:
        """Drop the multipliers whose result is gone (superseded settings, `finalize`)."""
        if TABLE in db.table_names():
            db.execute(f"DELETE FROM {TABLE} WHERE key NOT IN (SELECT key FROM results)")


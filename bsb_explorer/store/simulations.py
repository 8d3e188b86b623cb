"""Validation rows of the MuJoCo simulation (issue 14): one per condition and variant, with the pushes
and the largest balancing k (`simulation.validate`). The `simulations` table is made on first write,
outside the schema versions, so files written before it (the shipped one) read unchanged."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

import orjson
import sqlite_utils

from .. import registry
from ..conditions import stable_hash
from .schema import dicts, dumps


class Simulations:
    """The `simulations` table (a part of `Store`, which provides `db`, `_write` and `settings`)."""

    db: sqlite_utils.Database
    _write: Callable
    settings: Callable[[str], tuple[dict, str]]

    def put_simulations(self, rows: Iterable[dict]) -> int:
        """Store validation rows (or a lifting task's run, `validate.lift_row`), keyed by condition, variant
        and the settings hash of the condition's family (replacing)."""
        records = []
        for row in rows:
            condition = registry.parse_condition(row["condition"]["model"], row["condition"])
            settings_hash = self.settings(condition.model)[1]
            key = stable_hash({"condition": condition.key(), "settings": settings_hash, "variant": row["variant"]})
            records.append({
                "key": key, "model": condition.model, "settings_hash": settings_hash, "variant": row["variant"],
                **{k: v for k, v in condition.key().items() if k != "model"},
                "bsb_velocity": row.get("bsb_velocity"), "limit": row.get("limit"),
                "limit_upper": row.get("limit_upper"), "error": row.get("error"),
                "pushes": dumps(row.get("grid", []) + row.get("bisection", []) + row.get("runs", [])).decode(),
                "created": time.time(),
            })
        with self._write() as db:
            db["simulations"].insert_all(records, pk="key", replace=True, alter=True)
        return len(records)

    def simulations(self, model: str, variant: str | None = None) -> list[dict]:
        """Stored validation rows of `model` (and `variant`) under the current BSB settings."""
        if "simulations" not in self.db.table_names():
            return []
        sql = "SELECT * FROM simulations WHERE model = ? AND settings_hash = ?"
        args = [model, self.settings(model)[1]]
        if variant is not None:
            sql, args = sql + " AND variant = ?", [*args, variant]
        rows = dicts(self.db.execute(sql, args))
        for row in rows:
            row["pushes"] = orjson.loads(row["pushes"])
        return rows

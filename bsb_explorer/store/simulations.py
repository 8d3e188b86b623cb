"""The MuJoCo simulation's rows (issue 14), in two tables made on first write, outside the schema
versions, so files written before them (the shipped one) read unchanged:
- `simulations`: validation rows, one per condition and variant, with the pushes and the largest
  balancing k (`simulation.validate`), or a lifting task's run (`validate.lift_row`);
- `simulation_runs`: single simulated runs with their motion (`cases`; what a queued simulation
  makes), keyed by condition, push scale and variant, the run as a compressed blob of 4 significant
  digits (0.1 mm on the CoM height).
Both file a row under `simulation_hash`: the BSB family's settings hash and the simulation's own
settings (`simulation.settings`) together, so a change of either retires the rows it makes stale."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

import orjson
import sqlite_utils

from .. import blobs, registry
from ..conditions import stable_hash
from .schema import condition_columns, dicts, dumps

RUN_COLUMNS = {"key": str, "model": str, "settings_hash": str, "variant": str}
"""Columns both tables key on; each declares its own, typed, so a first row's null (a lifting task's
limit, a basin's com_x) does not give a column TEXT affinity, which would turn later numbers into text."""


class Simulations:
    """The `simulations` table (a part of `Store`, which provides `db`, `_write`, `settings`,
    `_simulation_settings` and its cache `_simulation_hashes`)."""

    db: sqlite_utils.Database
    _write: Callable
    settings: Callable[[str], tuple[dict, str]]
    _simulation_settings: Callable[[], dict]
    _simulation_hashes: dict[str, str]

    def simulation_hash(self, model: str) -> str:
        """The hash the simulation rows of `model` are filed under and served by (once per model, as
        `settings` is)."""
        if model not in self._simulation_hashes:
            self._simulation_hashes[model] = stable_hash({"bsb": self.settings(model)[1],
                                                          "simulation": self._simulation_settings()})
        return self._simulation_hashes[model]

    def put_simulations(self, rows: Iterable[dict]) -> int:
        """Store validation rows (or a lifting task's run, `validate.lift_row`), keyed by condition, variant
        and the settings hash of the condition's family (replacing)."""
        records = []
        for row in rows:
            condition = registry.parse_condition(row["condition"]["model"], row["condition"])
            settings_hash = self.simulation_hash(condition.model)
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
            db["simulations"].create({**RUN_COLUMNS, **condition_columns(), "bsb_velocity": float, "limit": float,
                                      "limit_upper": float, "error": str, "pushes": str, "created": float},
                                     pk="key", if_not_exists=True)
            db["simulations"].insert_all(records, pk="key", replace=True, alter=True)
        return len(records)

    def simulations(self, model: str, variant: str | None = None) -> list[dict]:
        """Stored validation rows of `model` (and `variant`) under the current BSB settings."""
        if "simulations" not in self.db.table_names():
            return []
        sql = "SELECT * FROM simulations WHERE model = ? AND settings_hash = ?"
        args = [model, self.simulation_hash(model)]
        if variant is not None:
            sql, args = sql + " AND variant = ?", [*args, variant]
        rows = dicts(self.db.execute(sql, args))
        for row in rows:
            row["pushes"] = orjson.loads(row["pushes"])
        return rows

    def simulation_counts(self) -> dict[str, int]:
        """Stored rows per "model/variant" under the current settings of each model."""
        if "simulations" not in self.db.table_names():
            return {}
        rows = self.db.execute("SELECT model, variant, settings_hash, COUNT(*) FROM simulations "
                               "GROUP BY model, variant, settings_hash").fetchall()
        return {f"{m}/{v}": n for m, v, h, n in rows if h == self.simulation_hash(m)}

    def simulation_run_key(self, condition, velocity_scale: float | None, variant: str) -> str:
        """The storage key of one simulated run (a lifting task's has no push scale)."""
        k = None if velocity_scale is None else round(float(velocity_scale), 9)
        return stable_hash({"condition": condition.key(), "settings": self.simulation_hash(condition.model),
                            "variant": variant, "k": k})

    def put_simulation_run(self, run: dict) -> str:
        """Store one simulated run (`cases.simulate_*`'s result, which names its condition); returns its key."""
        condition = registry.parse_condition(run["condition"]["model"], run["condition"])
        key = self.simulation_run_key(condition, run.get("velocity_scale"), run["variant"])
        record = {"key": key, "model": condition.model, "settings_hash": self.simulation_hash(condition.model),
                  "variant": run["variant"], "velocity_scale": run.get("velocity_scale"), "outcome": run["outcome"],
                  "blob": blobs.encode(dumps(blobs.significant(run, blobs.DEFAULT_DIGITS))),
                  "created": time.time()}
        with self._write() as db:
            db["simulation_runs"].create({**RUN_COLUMNS, "velocity_scale": float, "outcome": str, "blob": bytes,
                                          "created": float}, pk="key", if_not_exists=True)
            db["simulation_runs"].insert(record, pk="key", replace=True, alter=True)
        return key

    def simulation_run(self, condition, velocity_scale: float | None, variant: str) -> dict | None:
        """The stored run of `condition` pushed with `velocity_scale` x BSB in `variant`, or None."""
        return self.simulation_run_by_key(self.simulation_run_key(condition, velocity_scale, variant))

    def simulation_run_by_key(self, key: str) -> dict | None:
        if "simulation_runs" not in self.db.table_names():
            return None
        row = self.db.execute("SELECT blob FROM simulation_runs WHERE key = ?", [key]).fetchone()
        return None if row is None else orjson.loads(blobs.decode(row[0], lambda ident: None))

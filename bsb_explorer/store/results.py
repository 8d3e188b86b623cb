"""Solved points and swept curves: their storage keys (the condition and the current settings' hash),
writing them (blobs encoded per model), and every query the routes, the CLI and the exports read."""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import orjson
import sqlite_utils
import zstandard

from .. import blobs, registry
from ..conditions import condition_hash, stable_hash
from ..family import resolve
from .schema import OUTCOME, OUTCOME_JSON, connect, dicts, dumps, q, where

# The keys of a result dict that have columns of their own, and its multipliers (the `duals` table); the
# rest goes into the blob.
_KNOWN = {"model", "condition", "settings_hash", "duals", *OUTCOME, *OUTCOME_JSON}
# What a point of a curve carries; the trajectory stays in the blob until a single point is asked for.
POINT_FIELDS = (*OUTCOME, *OUTCOME_JSON)
def csv_chunks(batches: Iterable[list[dict]], model: str) -> Iterator[str]:
    """`Store.export_batches` as CSV text, one chunk per batch: the header (the first row's columns,
    or the condition's alone when there are no rows) with the first."""
    text = io.StringIO()
    writer = None
    for rows in batches:
        if writer is None:
            columns = list(rows[0]) if rows else ["model", *registry.get(model).parameters()]
            writer = csv.DictWriter(text, columns, restval="", extrasaction="ignore")
            writer.writeheader()
        writer.writerows(rows)
        yield text.getvalue()
        text.seek(0)
        text.truncate()
    if writer is None:
        yield from csv_chunks([[]], model)


def rows_to_csv(rows: list[dict], model: str) -> str:
    """`Store.export_rows` as CSV text (a header only when there are no rows)."""
    return "".join(csv_chunks([rows], model))


class ModelUnavailable(LookupError):
    """A model no family of this build is registered for, so nothing of it can be stored or looked up."""


def _outcome(row: dict) -> dict:
    """A row's outcome columns back to Python values, in place: success a bool, JSON parsed."""
    if row.get("success") is not None:
        row["success"] = bool(row["success"])
    for k in OUTCOME_JSON:
        if k in row:
            row[k] = orjson.loads(row[k])
    return row



class Results:
    """The results and curves of the store (a part of `Store`, which provides `db`, `_write` and the
    settings given to it)."""

    db: sqlite_utils.Database
    _solver_settings: Callable[[str], dict]
    _settings: dict[str, tuple[dict, str]]
    _dictionaries: dict[int, zstandard.ZstdCompressionDict]
    _encoders: dict[str, zstandard.ZstdCompressionDict | None]
    _write: Callable
    _written: Callable[[int, list[dict]], None]
    job_counts: Callable[[], dict[str, int]]
    _put_duals: Callable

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

    def rekey(self, db: sqlite_utils.Database) -> int:
        """Recompute the storage keys of the rows under the current settings from their columns (keys
        hash the condition's field names, so a renamed field leaves them stale); returns the count.
        Rows of other settings keep their keys: they are never served and are dropped on shipping."""
        changed = 0
        for family in registry.families():
            model, names = family.name, family.parameters()
            keys = {"results": lambda c, m=model: self.result_key(registry.parse_condition(m, c)),
                    "curves": lambda c, m=model: self.curve_key(m, {**c, "mass": 0.0})}
            for table, key_of in keys.items():
                rows = db.execute(f"SELECT key, {q(*names)} FROM {table} WHERE model = ? AND settings_hash = ?",
                                  [model, self.settings(model)[1]]).fetchall()
                for old, *values in rows:
                    key = key_of(dict(zip(names, values)))
                    if key != old:
                        db.execute(f"UPDATE {table} SET key = ? WHERE key = ?", [key, old])
                        changed += 1
        return changed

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
            **{k: None if result.get(k) is None else cast(result[k]) for k, cast in OUTCOME.items()},
            **{k: dumps(result.get(k)).decode() for k in OUTCOME_JSON},
            "com_x0": com[0][0], "com_y0": com[0][1],
            "blob": blobs.encode(dumps(blobs.stored_form(extra, condition.model)),
                                 self._encoding_dictionary(condition.model)),
            "created": time.time(),
        }

    def put_results(self, results: Iterable[dict], curve: tuple[dict, dict] | None = None) -> int:
        """Store solved points (replacing any with the same key) and, for a finished sweep, its
        `curve` = (fixed condition with "model", summary), all in one transaction; returns the count."""
        results = list(results)
        rows = [self._result_row(r) for r in results]
        touched = list(rows)  # what the response cache must forget: rows name model and condition
        with self._write() as db:
            before = int(db.execute("SELECT value FROM meta WHERE key = 'generation'").fetchone()[0])
            if rows:
                db["results"].insert_all(rows, replace=True)
                self._put_duals(db, [(row["key"], r["duals"]) for row, r in zip(rows, results) if r.get("duals")])
            if curve is not None:
                fixed, summary = curve
                model = fixed["model"]
                condition = self.curve_condition(model, fixed)
                db["curves"].insert(
                    {"key": self.curve_key(model, condition), "settings_hash": self.settings(model)[1],
                     **condition, "summary": dumps(summary).decode(), "created": time.time()},
                    replace=True,
                )
                touched.append(condition)
            db.execute("UPDATE meta SET value = ? WHERE key = 'generation'", [str(before + 1)])
        self._written(before, touched)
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

    def get_result(self, condition: Any) -> dict | None:
        """The full stored result (with trajectory and pose) of `condition`, or None."""
        return self.result_by_key(self.result_key(condition))

    def result_by_key(self, key: str) -> dict | None:
        """The full stored result under a storage key, or None."""
        rows = dicts(self.db.execute("SELECT * FROM results WHERE key = ?", [key]))
        return self._decode(rows[0]) if rows else None

    @staticmethod
    def _split(condition: Any) -> tuple[dict, dict]:
        """A condition's key as (numeric fields, the rest: text and null fields), neither with "model"."""
        key = {k: v for k, v in condition.key().items() if k != "model"}
        numeric = {k: v for k, v in key.items() if isinstance(v, int | float) and not isinstance(v, bool)}
        return numeric, {k: v for k, v in key.items() if k not in numeric}

    def nearest(self, condition: Any, scales: dict[str, float] | None = None,
                among: str | None = None) -> tuple[str, float] | None:
        """The storage key of the stored point (current settings) nearest `condition`, and its
        distance, among the points whose text and null fields match exactly; None if there is none.
        Distance: the largest absolute difference over the numeric fields, or, given `scales`, the sum
        of |difference| / scale over the fields it names (the other numeric fields then match exactly).
        `among` (a table keyed like results) keeps to the solved points that have a row there."""
        numeric, exact = self._split(condition)
        if scales is not None:
            exact |= {k: v for k, v in numeric.items() if k not in scales}
            numeric = {k: v for k, v in numeric.items() if k in scales}
        where, params = self._current(condition.model, exact)
        if scales is None:
            # max(0, ...) rather than max(...): SQLite's max of a single argument is the aggregate.
            distance, args = "max(0, " + ", ".join(f'abs("{k}" - ?)' for k in numeric) + ")", list(numeric.values())
        else:
            distance = " + ".join(f'abs("{k}" - ?) / ?' for k in numeric) or "0"
            args = [a for k, v in numeric.items() for a in (v, scales[k])]
        # A row whose field is null (an OP3 Fig. 6 point's CoM X) has a null distance, which would sort first.
        present = "".join(f' AND "{k}" IS NOT NULL' for k in numeric)
        if among is not None:
            present += f" AND success = 1 AND key IN (SELECT key FROM {among})"
        order = q(*numeric) if numeric else "key"
        sql = f"SELECT key, {distance} AS d FROM results WHERE {where}{present} ORDER BY d, {order} LIMIT 1"
        row = self.db.execute(sql, [*args, *params]).fetchone()
        return None if row is None else (row[0], row[1])

    def stored_grid(self, condition: Any) -> dict[str, list[float]]:
        """For each numeric field of `condition`, the values stored (current settings) where every
        other field matches exactly, e.g. {"mass": [...]} of a condition's curve; empty lists left out."""
        numeric, exact = self._split(condition)
        grid = {}
        for name in numeric:
            where, params = self._current(condition.model, exact | {k: v for k, v in numeric.items() if k != name})
            values = [r[0] for r in self.db.execute(
                f'SELECT DISTINCT "{name}" FROM results WHERE {where} ORDER BY "{name}"', params)]
            if values:
                grid[name] = values
        return grid

    def _current(self, model: str, filters: dict) -> tuple[str, list]:
        """The WHERE clause of `model`'s rows under the current settings that match `filters`."""
        return where(self.rounded(model, filters) | {"settings_hash": self.settings(model)[1]})

    def _points_sql(self, model: str, filters: dict, order_by: str | tuple[str, ...],
                    axes: tuple[str, ...] = (), extra: tuple[str, ...] = ()) -> tuple[str, list]:
        where, params = self._current(model, filters)
        order = q(*((order_by,) if isinstance(order_by, str) else order_by))
        return f"SELECT {q(*axes, *POINT_FIELDS, *extra)} FROM results WHERE {where} ORDER BY {order}", params

    def points(self, model: str, filters: dict, order_by: str | tuple[str, ...],
               axes: tuple[str, ...] = (), extra: tuple[str, ...] = ()) -> list[dict]:
        """Stored points of `model` (current settings) matching `filters`, sorted by `order_by`, each as
        {axes..., outcome fields..., extra...}; `axes` may name condition columns or com_x0 / com_y0."""
        sql, params = self._points_sql(model, filters, order_by, axes, extra)
        return [_outcome(row) for row in dicts(self.db.execute(sql, params))]

    def axis_means(self, model: str, filters: dict, axis: str, column: str) -> list[tuple[float, float]]:
        """(axis value, mean of `column`) over the stored points matching `filters`, e.g. the onset CoM
        height of every stored hip height."""
        where, params = self._current(model, filters)
        sql = f"SELECT {q(axis)}, avg({q(column)}) FROM results WHERE {where} GROUP BY {q(axis)} ORDER BY {q(axis)}"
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
        """One row per finished sweep under current settings: its fixed condition and summary, as the
        family reads them (`Family.readings`: from the stored points, and across sweeps)."""
        out = []
        for (model,) in self.db.execute("SELECT DISTINCT model FROM curves").fetchall():
            if model not in registry.names():
                continue  # a family this build does not register: nothing of it is served
            family = registry.get(model)
            names = family.parameters()
            rows = self.db.execute(
                f"SELECT {q(*names)}, summary FROM curves WHERE model = ? AND settings_hash = ? ORDER BY {q(*names)}",
                [model, self.settings(model)[1]],
            ).fetchall()
            sweeps = [{"model": model, **{n: v for n, v in zip(names, values) if v is not None},
                       **orjson.loads(summary)} for *values, summary in rows]
            out += resolve(family.readings)(self, sweeps) if family.readings and sweeps else sweeps
        return out

    def export_rows(self, model: str, filters: dict) -> list[dict]:
        """Flat rows of stored points of `model` for CSV/JSON export: condition columns, outcome, and
        one column per active-constraint flag and momentum rate (`active.cop`, `momentum_rates.Hdot`)."""
        return [row for rows in self.export_batches(model, filters) for row in rows]

    def export_batches(self, model: str, filters: dict, size: int = 500) -> Iterator[list[dict]]:
        """`export_rows` `size` rows at a time, read through a read-only connection of its own (the
        iterator may be advanced from any thread, and holds no more than one batch)."""
        names = registry.get(model).parameters()
        sql, params = self._points_sql(model, filters, order_by=names, axes=("model", *names),
                                       extra=("settings_hash",))
        conn = connect(self.path, readonly=True)
        try:
            cursor = conn.execute(sql, params)
            columns = [d[0] for d in cursor.description]
            while batch := cursor.fetchmany(size):
                rows = [_outcome(dict(zip(columns, values, strict=True))) for values in batch]
                for row in rows:
                    for k in OUTCOME_JSON:
                        for name, value in (row.pop(k) or {}).items():
                            row[f"{k}.{name}"] = value
                yield rows
        finally:
            conn.close()

    def counts(self) -> dict:
        """Results and curves per model under the current solver settings (what the routes serve),
        and jobs per state."""
        results, curves = self._current_counts("results"), self._current_counts("curves")
        return {"results": results, "curves": curves, "jobs": self.job_counts()}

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

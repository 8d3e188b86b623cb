"""The durable job queue's rows: queued -> running -> done | failed, or cancelled while queued or
running; deduplicated by key (see `bsb_explorer.jobs` for how they run). Ids are random (unguessable,
and below 2**53 so that JavaScript reads them exactly); `owner` is the hash of the secret its
submitter holds; a failed row stays the answer to its key until a forced resubmission."""

from __future__ import annotations

import secrets
import sqlite3
import time
from collections.abc import Callable
from typing import Any

import orjson
import sqlite_utils

from .schema import dicts, dumps, where

JOB_STATES = ("queued", "running", "done", "failed", "cancelled")
ACTIVE_STATES = ("queued", "running")


class QueueFull(Exception):
    """A client already has as many queued jobs as it may."""


class JobRows:
    """The jobs table of the store (a part of `Store`)."""

    db: sqlite_utils.Database
    _write: Callable

    @staticmethod
    def _jobs(cursor: sqlite3.Cursor) -> list[dict]:
        jobs = dicts(cursor)
        for job in jobs:
            job["payload"] = orjson.loads(job["payload"])
        return jobs

    def submit_job(self, kind: str, key: str, payload: dict, model: str | None = None, priority: int = 0,
                   client: str | None = None, timeout_s: float | None = None,
                   max_queued: int | None = None, owner: str | None = None) -> tuple[dict, bool]:
        """Queue a job unless one with the same `key` is queued or running; returns (job, created).
        Raises QueueFull when `client` already has `max_queued` queued jobs. `owner`: the hash of the
        secret that may cancel it."""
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
                "INSERT INTO jobs (id, key, kind, model, payload, state, priority, client, timeout_s, created, owner) "
                "VALUES (?, ?, ?, ?, ?, 'queued', ?, ?, ?, ?, ?) RETURNING *",
                [self._new_job_id(db), key, kind, model, dumps(payload).decode(), priority, client, timeout_s,
                 time.time(), owner],
            ))
        return job, True

    @staticmethod
    def _new_job_id(db: sqlite_utils.Database) -> int:
        """A random id no job has: 53 bits, so no one finds another's job by counting."""
        while True:
            job_id = secrets.randbelow(2**53 - 1) + 1
            if db.execute("SELECT 1 FROM jobs WHERE id = ?", [job_id]).fetchone() is None:
                return job_id

    def last_failure(self, key: str) -> dict | None:
        """The newest failed job for `key` (a storage key: under the current settings), or None
        while a job for it is queued or running (a forced re-run)."""
        jobs = self._jobs(self.db.execute(
            "SELECT * FROM jobs WHERE key = ? AND state = 'failed' AND NOT EXISTS "
            "(SELECT 1 FROM jobs l WHERE l.key = ? AND l.state IN ('queued', 'running')) "
            "ORDER BY finished DESC LIMIT 1", [key, key]))
        return jobs[0] if jobs else None

    def claim_job(self, worker: str, per_client: int | None = None) -> dict | None:
        """Take the next queued job and mark it running: lowest priority number first, then the job
        of the client with the fewest running jobs, then the oldest. A client (a job with a client)
        that already runs `per_client` jobs waits, so one client's long jobs cannot hold every worker."""
        running = "(SELECT count(*) FROM jobs r WHERE r.state = 'running' AND r.client = q.client)"
        limit = f"AND (q.client IS NULL OR {running} < ?)" if per_client is not None else ""
        jobs = self._jobs(self.db.execute(
            "UPDATE jobs SET state = 'running', started = ?, worker = ?, progress = 0 WHERE id = "
            f"(SELECT id FROM jobs q WHERE state = 'queued' {limit} "
            f"ORDER BY priority, {running}, created, id LIMIT 1) RETURNING *",
            [time.time(), worker, *([per_client] if per_client is not None else [])],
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

    def cancel_job(self, job_id: int) -> tuple[dict | None, str | None]:
        """Cancel a queued or running job (whoever runs it must then stop it); returns the job as it
        is afterwards (None if unknown) and the state this call cancelled it from (None for a job that
        had ended or was cancelled before)."""
        with self._write() as db:
            row = db.execute("SELECT state FROM jobs WHERE id = ?", [job_id]).fetchone()
            was = row[0] if row is not None and row[0] in ACTIVE_STATES else None
            if was is not None:
                db.execute("UPDATE jobs SET state = 'cancelled', finished = ? WHERE id = ?", [time.time(), job_id])
        return self.job(job_id), was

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

    def prune_jobs(self, before: float) -> int:
        """Delete the jobs that ended (done, failed, cancelled) before the time `before`; returns the
        count. A failure pruned is forgotten: the same request then runs the solve again."""
        cursor = self.db.execute("DELETE FROM jobs WHERE state IN ('done', 'failed', 'cancelled') AND finished < ?",
                                 [before])
        return cursor.rowcount

    def job(self, job_id: int) -> dict | None:
        """One job row, or None."""
        jobs = self._jobs(self.db.execute("SELECT * FROM jobs WHERE id = ?", [job_id]))
        return jobs[0] if jobs else None

    def jobs(self, state: str | None = None, limit: int = 100, ids: list[int] | None = None,
             owner: str | None = None) -> list[dict]:
        """The newest jobs, optionally only those in one state, with the given ids or of one owner."""
        clause, params = where({"state": state} if state else {})
        if owner is not None:
            clause += " AND owner = ?"
            params.append(owner)
        if ids is not None:
            clause += f" AND id IN ({', '.join('?' * len(ids))})"
            params += ids
            limit = len(ids)
        sql = f"SELECT * FROM jobs WHERE {clause} ORDER BY created DESC, id DESC LIMIT ?"
        return self._jobs(self.db.execute(sql, [*params, limit]))

    def job_counts(self) -> dict[str, int]:
        """How many jobs are in each state."""
        jobs = dict(self.db.execute("SELECT state, count(*) FROM jobs GROUP BY state").fetchall())
        return {s: jobs.get(s, 0) for s in JOB_STATES}

    def clear_jobs(self) -> None:
        """Forget every job, whatever its state (a copied or shipped file starts with an empty queue)."""
        self.db.execute("DELETE FROM jobs")

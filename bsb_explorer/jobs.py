"""The solve queue: durable job rows in the store, run by an Executor.

A job is a row of the store's `jobs` table (queued -> running -> done | failed, or cancelled while
queued or running: a running job's worker is then killed and replaced), deduplicated by the key of
what it produces (the result's or the curve's storage key), so the same condition asked twice is one
job. `JobQueue` runs one dispatcher thread per executor slot:
each claims the next queued row, hands its task to the executor, writes the returned result into the
store and marks the row. A client (the submitter's address) runs at most `slots - 1` jobs at a time
when there are several slots, so one client's long jobs leave a worker to the others. Only this process
writes the database; workers only compute, so a remote
Dask worker needs no access to the file.

Executors: `LocalExecutor` keeps one worker process per slot and talks to it over a pipe, so a worker
that crashes or passes its wall-time limit is killed and replaced and only its own job fails;
`DaskExecutor` submits the same task functions to a distributed cluster. On-demand solves and
precompute sweeps use the same path.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing as mp
import os
import queue
import signal
import sys
import threading
import time
import traceback
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any, Protocol

from . import registry
from .conditions import stable_hash
from .family import resolve
from .store import ACTIVE_STATES, Store

log = logging.getLogger(__name__)
Progress = Callable[[int, int], None]
ERROR_CHARS = 4000  # the tail of a traceback kept in a failed job's error
WORKER_NICE = 10
CANCEL_POLL_S = 0.1  # how soon a running job's worker is stopped after a cancel
_DONE = object()


def solve_task(payload: dict, progress: Progress) -> dict:
    """One NLP: `engine.solve` of the payload's condition, with the stored inputs it was queued with."""
    from . import engine

    family = registry.ensure(payload["model"], payload.get("family"))
    return engine.solve(family.parse(payload["condition"]), inputs=payload.get("inputs"))


def sweep_task(payload: dict, progress: Progress) -> dict:
    """A sweep over the object mass of one fixed condition: the family's own sweep (`Family.sweep`)."""
    family = registry.ensure(payload["model"], payload.get("family"))
    if family.sweep is None:
        raise ValueError(f"no sweep for model {family.name!r}")
    return resolve(family.sweep)(payload["condition"], progress)


def chain_task(payload: dict, progress: Progress) -> list[dict]:
    """Conditions solved in order, each from its predecessor's solution (`Family.chain`), e.g. a basin's
    continuation along the initial CoM X."""
    family = registry.ensure(payload["model"], payload.get("family"))
    if family.chain is None:
        raise ValueError(f"no continuation for model {family.name!r}")
    return resolve(family.chain)([family.parse(c) for c in payload["conditions"]], progress)


@dataclass(frozen=True)
class Kind:
    """What a job of one kind runs and what becomes of its return value."""

    name: str  # its key in KINDS, and in a family's `time_limits`
    target: str  # "module:function", called in the worker as function(payload, progress)
    timeout_s: float  # default wall-time limit
    priority: int  # lower runs first: a user's point before a precompute sweep
    save: Callable[[Store, dict], Any] | None  # writes the return value; None stores nothing

    def limit(self, model: str | None) -> float:
        """The wall-time limit of this kind's job for `model`: its family's (`Family.time_limits`), else
        the kind's default."""
        limits = registry.get(model).time_limits if model in registry.names() else {}
        return limits.get(self.name, self.timeout_s)


JOB_RETENTION_S = 7 * 86400.0  # a week: a remembered failure outlives a class session, not a term

KINDS: dict[str, Kind] = {
    "solve": Kind("solve", "bsb_explorer.jobs:solve_task", 300.0, 0, lambda store, result: store.put_results([result])),
    "sweep": Kind("sweep", "bsb_explorer.jobs:sweep_task", 3600.0, 1, Store.put_sweep),
    "chain": Kind("chain", "bsb_explorer.jobs:chain_task", 3600.0, 1, Store.put_results),
    # an OP3 push below the BSB plans from its start (a few NLPs of up to ~30 s at load 6, measured)
    "simulation": Kind("simulation", "bsb_explorer.simulation.cases:simulation_task", 300.0, 0,
                       Store.put_simulation_run),
}


def register_test_kind(name: str, target: str, timeout_s: float = 60.0) -> None:
    """Test hook only: a job kind that stores nothing, for tests whose jobs sleep, crash or hang."""
    KINDS[name] = Kind(name, target, timeout_s, 0, None)


def _call(target: str, payload: dict, progress: Progress) -> dict:
    return resolve(target)(payload, progress)


class JobFailed(Exception):
    """A job's own failure (its task raised, its worker died or it ran too long); the text is stored."""


class JobCancelled(Exception):
    """The job was cancelled while it ran; its worker was stopped."""


class Executor(Protocol):
    """Runs task functions somewhere; `run` blocks its calling thread and is called from `slots` threads."""

    slots: int

    def run(self, target: str, payload: dict, timeout_s: float, progress: Progress,
            started: Callable[[str], None], cancelled: threading.Event | None = None) -> dict:
        """The task's return value; raises JobFailed, or JobCancelled soon after `cancelled` is set.
        `started` gets a label of the worker it runs on."""
        ...

    def close(self) -> None:
        """Stop the workers; a `run` in progress raises."""
        ...


# -- local worker processes -----------------------------------------------------------------------


def _die_with_parent(parent: int) -> None:
    """Have Linux kill this worker when the server dies, even by SIGKILL, so no orphan solves on."""
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _warm_up_steps(targets: tuple[str, ...]) -> Iterator[Any]:
    """Every warm-up's pieces in turn (`Family.warm_up`); one that fails is logged and left to the
    first job that needs it."""
    for target in targets:
        try:
            yield from resolve(target)()
        except Exception:
            log.exception("warm-up %s failed", target)


def _worker_main(conn: Connection, parent: int, warm_up: tuple[str, ...] = ()) -> None:
    """A worker process: run (target, payload) messages until the pipe closes, and the `warm_up`
    pieces while none waits."""
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is for the server, which then stops us
    # Below the server in the CPU's queue: solves use what the answers to readers leave.
    os.nice(WORKER_NICE)
    steps: Iterator[Any] | None = _warm_up_steps(warm_up)
    while True:
        while steps is not None and not conn.poll(0):
            if next(steps, _DONE) is _DONE:
                steps = None
        try:
            message = conn.recv()
        except EOFError:
            return
        target, payload = message
        try:
            result = _call(target, payload, lambda done, total: conn.send(("progress", done, total)))
            conn.send(("done", result))
        except Exception:
            conn.send(("error", traceback.format_exc()[-ERROR_CHARS:]))


class _WorkerProcess:
    """One worker process and its pipe; replaced whenever it dies or is killed."""

    def __init__(self, ctx: mp.context.BaseContext, warm_up: tuple[str, ...] = ()) -> None:
        self._ctx, self._warm_up = ctx, warm_up
        self.closed = False
        self._start()

    def _start(self) -> None:
        ours, theirs = self._ctx.Pipe()
        self.process = self._ctx.Process(target=_worker_main, args=(theirs, os.getpid(), self._warm_up), daemon=True,
                                         name="bsb-explorer-worker")
        self.process.start()
        theirs.close()
        self.conn = ours

    def _replace(self) -> int | None:
        """Kill and replace the process (unless the executor is closing); returns its exit code."""
        self.process.kill()
        self.process.join()
        code = self.process.exitcode
        self.conn.close()
        if not self.closed:
            self._start()
        return code

    def run(self, target: str, payload: dict, timeout_s: float, progress: Progress,
            started: Callable[[str], None], cancelled: threading.Event | None = None) -> dict:
        started(f"pid {self.process.pid}")
        deadline = time.monotonic() + timeout_s
        try:
            self.conn.send((target, payload))
            while True:
                left = deadline - time.monotonic()
                if not self.conn.poll(max(0.0, min(left, CANCEL_POLL_S))):
                    if cancelled is not None and cancelled.is_set():
                        self._replace()
                        raise JobCancelled("cancelled; its worker was stopped")
                    if left <= CANCEL_POLL_S:
                        self._replace()
                        raise JobFailed(f"exceeded the wall-time limit of {timeout_s:g} s; its worker was killed")
                    continue
                kind, *body = self.conn.recv()
                if kind == "progress":
                    progress(*body)
                elif kind == "done":
                    return body[0]
                else:
                    raise JobFailed(body[0])  # the task raised; the worker itself is fine
        except (JobFailed, JobCancelled):
            raise
        except (EOFError, OSError):
            self.process.join(5)
            code = self.process.exitcode
            self._replace()
            raise JobFailed(f"worker process died (exit code {code})") from None
        except BaseException:
            self._replace()  # it may still be sending for this job: never reuse its pipe
            raise

    def close(self) -> None:
        """Kill the process: workers hold nothing worth a graceful exit, and a job they were running
        goes back to the queue."""
        self.closed = True
        self.process.kill()
        self.process.join()


class LocalExecutor:
    """`workers` local worker processes (default: one per core), each running the `warm_up` import
    paths (`registry.warm_ups`) while it has no job."""

    def __init__(self, workers: int | None = None, warm_up: tuple[str, ...] = ()) -> None:
        self.slots = workers if workers is not None else os.cpu_count() or 1
        # spawn, not fork: the server has threads (and maybe CasADi state) that a fork would copy mid-use.
        ctx = mp.get_context("spawn")
        self._idle: queue.SimpleQueue[_WorkerProcess] = queue.SimpleQueue()
        self._all = [_WorkerProcess(ctx, warm_up) for _ in range(self.slots)]
        for worker in self._all:
            self._idle.put(worker)

    def run(self, target: str, payload: dict, timeout_s: float, progress: Progress,
            started: Callable[[str], None], cancelled: threading.Event | None = None) -> dict:
        worker = self._idle.get()
        try:
            return worker.run(target, payload, timeout_s, progress, started, cancelled)
        finally:
            self._idle.put(worker)

    def pids(self) -> list[int]:
        """The worker processes' ids."""
        return [w.process.pid for w in self._all]

    def close(self) -> None:
        for worker in self._all:
            worker.close()


# -- Dask ---------------------------------------------------------------------------------------------

_PROGRESS_TOPIC = "bsb-explorer-progress"
# The solvers keep per-process state (one CasADi NLP object per discretisation) that two threads must
# not use at once, which crashes the process; a Dask worker with several threads runs one task at a time.
_SOLVING = threading.Lock()


def _dask_task(target: str, payload: dict, token: str) -> dict:
    """Runs on a Dask worker; progress goes back as events on the scheduler."""
    from distributed import get_worker

    worker = get_worker()
    with _SOLVING:
        return _call(target, payload, lambda done, total: worker.log_event(_PROGRESS_TOPIC, (token, done, total)))


class DaskExecutor:
    """Tasks on a Dask distributed cluster; one slot per worker (each runs one task at a time)."""

    def __init__(self, scheduler: str) -> None:
        from distributed import Client

        self.client = Client(scheduler)
        self.slots = max(1, len(self.client.nthreads()))
        self._progress: dict[str, Progress] = {}
        self.client.subscribe_topic(_PROGRESS_TOPIC, self._on_progress)

    def _on_progress(self, event: tuple) -> None:
        token, done, total = event[1]
        if (report := self._progress.get(token)) is not None:
            report(done, total)

    def run(self, target: str, payload: dict, timeout_s: float, progress: Progress,
            started: Callable[[str], None], cancelled: threading.Event | None = None) -> dict:
        from distributed import KilledWorker

        token = uuid.uuid4().hex
        self._progress[token] = progress
        started(f"dask {self.client.scheduler.address}")
        future = self.client.submit(_dask_task, target, payload, token, key=f"bsb-job-{token}", pure=False)
        deadline = time.monotonic() + timeout_s
        try:
            while True:
                try:
                    return future.result(timeout=max(0.0, min(deadline - time.monotonic(), CANCEL_POLL_S * 5)))
                except TimeoutError:
                    # Dask cannot stop a running task; it is abandoned and its thread freed when it returns.
                    if cancelled is not None and cancelled.is_set():
                        future.cancel()
                        raise JobCancelled("cancelled; its Dask task was abandoned") from None
                    if time.monotonic() >= deadline:
                        future.cancel()
                        raise JobFailed(f"exceeded the wall-time limit of {timeout_s:g} s") from None
        except (JobFailed, JobCancelled):
            raise
        except KilledWorker as e:
            raise JobFailed(f"dask worker died: {e}") from None
        except Exception:
            raise JobFailed(traceback.format_exc()[-ERROR_CHARS:]) from None
        finally:
            self._progress.pop(token, None)

    def close(self) -> None:
        self.client.close()


def make_executor(workers: int | None = None, dask_scheduler: str | None = None,
                  warm_up: bool = False) -> Executor | None:
    """A Dask executor when a scheduler address is given, else `workers` local processes (default one
    per core) that build the families' on-demand NLPs while idle if `warm_up`; None for workers=0,
    where jobs only queue (for a read-only server or tests)."""
    if dask_scheduler:
        return DaskExecutor(dask_scheduler)
    return None if workers == 0 else LocalExecutor(workers, registry.warm_ups() if warm_up else ())


def run_tasks(executor: Executor, tasks: list[tuple[str, dict]], on_done: Callable[[int, Any], None] | None = None,
              timeout_s: float = 3600.0) -> list[Any]:
    """Run (target, payload) tasks on the executor's slots without job rows, for a caller that keeps
    the results itself (Table I, a sweep into a file); `on_done(i, result)` as each ends. Raises the
    first task's JobFailed once all have ended."""
    results: list[Any] = [None] * len(tasks)
    failures: list[JobFailed] = []
    pending = queue.SimpleQueue()
    for item in enumerate(tasks):
        pending.put(item)
    lock = threading.Lock()

    def slot() -> None:
        while True:
            try:
                i, (target, payload) = pending.get_nowait()
            except queue.Empty:
                return
            try:
                results[i] = executor.run(target, payload, timeout_s, lambda done, total: None, lambda worker: None)
            except JobFailed as e:
                failures.append(e)
                continue
            if on_done is not None:
                with lock:
                    on_done(i, results[i])

    threads = [threading.Thread(target=slot, daemon=True) for _ in range(min(executor.slots, len(tasks)))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    if failures:
        raise failures[0]
    return results


# -- the queue ----------------------------------------------------------------------------------------


def _throttled(report: Progress, interval_s: float) -> Progress:
    """`report` at most every `interval_s`, and always for the last step: each call is a write."""
    last = -interval_s

    def call(done: int, total: int) -> None:
        nonlocal last
        now = time.monotonic()
        if now - last >= interval_s or done >= total:
            last = now
            report(done, total)

    return call


class JobQueue:
    """Durable jobs of `store`: submitted at any time, run once `start` is given an executor."""

    def __init__(self, store: Store, poll_s: float = 0.5) -> None:
        self.store = store
        self.executor: Executor | None = None
        self.poll_s = poll_s  # how soon a job queued by another process is noticed
        self._wake = threading.Event()
        self._stopping = threading.Event()
        self._threads: list[threading.Thread] = []
        self._cancels: dict[int, threading.Event] = {}  # running job id -> set to stop it
        self.per_client: int | None = None  # running jobs one client may hold (set by start)

    # -- submitting

    def submit(self, kind: str, key: str, payload: dict, model: str | None = None, client: str | None = None,
               max_queued: int | None = None, timeout_s: float | None = None,
               owner: str | None = None) -> tuple[dict, bool]:
        """Queue a job of `kind` unless one for `key` is live; returns (job, created). The wall-time
        limit is `timeout_s`, else the kind's for `model`."""
        job, created = self.store.submit_job(kind, key, payload, model, KINDS[kind].priority, client,
                                             timeout_s if timeout_s is not None else KINDS[kind].limit(model),
                                             max_queued, owner)
        if created:
            self._wake.set()
        return job, created

    def submit_solve(self, condition: Any, **options: Any) -> tuple[dict, bool]:
        """Queue one solve of a validated condition, with what its family reads from the store for it
        (`Family.inputs`), since a worker has no store."""
        family = registry.get(condition.model)
        payload = {"model": condition.model, "family": family.module, "condition": condition.key()}
        if family.inputs is not None:
            payload["inputs"] = resolve(family.inputs)(self.store, condition)
        return self.submit("solve", self.store.result_key(condition), payload, condition.model, **options)

    def submit_chain(self, conditions: list[Any], **options: Any) -> tuple[dict, bool]:
        """Queue conditions of one family solved in order by continuation (`chain_task`)."""
        model = conditions[0].model
        keys = [c.key() for c in conditions]
        key = stable_hash({"chain": keys, "settings": self.store.settings(model)[0]})
        payload = {"model": model, "family": registry.get(model).module, "conditions": keys}
        return self.submit("chain", key, payload, model, **options)

    def submit_simulation(self, condition: Any, velocity_scale: float | None, variant: str,
                          **options: Any) -> tuple[dict, bool]:
        """Queue one MuJoCo run (`simulation.cases.simulation_task`) with what it reads from the store:
        the lifting trajectory it tracks, or the OP3 BSB it pushes against."""
        stored = None if condition.model == "reduced" else self.store.get_result(condition)
        if stored is not None and condition.model == "op3":  # all the push reads of its BSB
            stored = {"success": stored["success"], "warm_start": {"x": stored["warm_start"]["x"]}} \
                if "warm_start" in stored else None
        payload = {"model": condition.model, "condition": condition.key(), "velocity_scale": velocity_scale,
                   "variant": variant, "stored": stored}
        key = self.store.simulation_run_key(condition, velocity_scale, variant)
        return self.submit("simulation", key, payload, condition.model, **options)

    def submit_sweep(self, model: str, fixed: dict, **options: Any) -> tuple[dict, bool]:
        """Queue a sweep over the object mass of the condition `fixed` (all but the mass)."""
        payload = {"model": model, "family": registry.get(model).module,
                   "condition": self.store.curve_condition(model, fixed)}
        return self.submit("sweep", self.store.curve_key(model, fixed), payload, model, **options)

    # -- running

    def start(self, executor: Executor | None) -> None:
        """Re-queue what a previous process left running, then run jobs on `executor`, one dispatcher
        thread per slot (None: jobs only queue here, for a read-only server or tests). Jobs that
        ended more than JOB_RETENTION_S ago are dropped, so a long-lived file does not grow with them."""
        self.store.requeue_interrupted()
        self.store.prune_jobs(time.time() - JOB_RETENTION_S)
        self.executor = executor
        if executor is None:
            return
        self.per_client = max(1, executor.slots - 1)
        loops = [(self._loop, f"bsb-dispatch-{slot}") for slot in range(executor.slots)]
        for target, name in [*loops, (self._watch_cancels, "bsb-cancels")]:
            thread = threading.Thread(target=target, name=name, daemon=True)
            thread.start()
            self._threads.append(thread)

    def stop(self) -> None:
        """Stop the executor; jobs it was running go back to the queue for the next start."""
        self._stopping.set()
        self._wake.set()
        if self.executor is not None:
            self.executor.close()
        for thread in self._threads:
            thread.join()
        self._threads.clear()

    def cancel(self, job_id: int) -> tuple[dict | None, str | None]:
        """Cancel a queued or running job (`Store.cancel_job`); a running one's worker is stopped."""
        job, was = self.store.cancel_job(job_id)
        if was == "running" and (event := self._cancels.get(job_id)) is not None:
            event.set()
        return job, was

    def _watch_cancels(self) -> None:
        """Stop the workers of running jobs whose rows say cancelled: a cancel from another process (the
        server's DELETE of a job that a `precompute` build runs) reaches only the row."""
        while not self._stopping.wait(self.poll_s):
            try:
                running = list(self._cancels)
                for job in self.store.jobs(ids=running) if running else []:
                    if job["state"] == "cancelled" and (event := self._cancels.get(job["id"])) is not None:
                        event.set()
            except Exception:  # as in `_loop`: a database hiccup must not end the watcher
                log.exception("cancel watcher error")

    def _loop(self) -> None:
        label = f"{os.uname().nodename}:{os.getpid()}"
        while not self._stopping.is_set():
            try:
                job = self.store.claim_job(label, self.per_client)
                if job is not None:
                    self._run(job)
                    continue
            except Exception:  # a database hiccup must not end the dispatcher; the job row says the rest
                log.exception("dispatcher error")
            self._wake.wait(self.poll_s)
            self._wake.clear()

    def _run(self, job: dict) -> None:
        job_id = job["id"]
        kind = KINDS.get(job["kind"])
        if kind is None:
            self.store.finish_job(job_id, "failed", f"unknown job kind {job['kind']!r}")
            return
        progress = _throttled(
            lambda done, total: self.store.update_job(job_id, progress=min(done / max(total, 1), 1.0)), 0.25)
        cancelled = self._cancels[job_id] = threading.Event()
        try:
            # A cancel between the claim and the line above found no event to set: the row tells.
            if (self.store.job(job_id) or {}).get("state") != "running":
                return
            value = self.executor.run(kind.target, job["payload"], job["timeout_s"] or kind.limit(job["model"]),
                                      progress, lambda worker: self.store.update_job(job_id, worker=worker), cancelled)
            if kind.save is not None:
                kind.save(self.store, value)
        except JobCancelled:
            return  # the row says cancelled already
        except Exception as e:
            if self._stopping.is_set():
                self.store.release_job(job_id)  # stopped under it: not the job's fault
            else:
                error = str(e) if isinstance(e, JobFailed) else traceback.format_exc()[-ERROR_CHARS:]
                self.store.finish_job(job_id, "failed", error)
            return
        finally:
            self._cancels.pop(job_id, None)
        self.store.finish_job(job_id, "done")

    def wait(self, job_ids: list[int], timeout_s: float | None = None,
             progress: Callable[[list[dict]], None] | None = None) -> list[dict]:
        """Block until the jobs have ended (done, failed or cancelled) and return their rows in the order
        of `job_ids`; `progress` sees the rows on every poll."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:
            jobs = self.store.jobs(ids=job_ids)
            ended = [j for j in jobs if j["state"] not in ACTIVE_STATES]
            if progress is not None:
                progress(jobs)
            if len(ended) == len(jobs):
                by_id = {j["id"]: j for j in jobs}
                return [by_id[i] for i in job_ids]
            if deadline is not None and time.monotonic() > deadline:
                raise TimeoutError(f"{len(jobs) - len(ended)} jobs still live")
            time.sleep(0.1)

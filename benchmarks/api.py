"""Benchmark of the API and the queue; prints figures (record them in docs/BENCHMARKS.md).

1. Stored-curve queries: a real uvicorn server on 127.0.0.1 over a copy of the database, `--clients`
   concurrent keep-alive connections (a minimal HTTP/1.1 client, so the load generator costs little
   of the CPU it shares with the server), `--requests` GETs of /api/bsb/curve over every stored
   condition; p50 / p99 latency and throughput, first with cold caches, then warm. With
   `--solving N` the server runs 2 workers and N reduced sweeps of unstored conditions are queued
   before the warm pass, so the workers solve while it runs.
2. Queue throughput: `--jobs` distinct reduced-model point solves through JobQueue with 1 and 2 local
   worker processes and a 2-worker Dask LocalCluster; jobs per second from submit to all done.

    python benchmarks/api.py [--db precomputed/bsb.sqlite] [--clients 50] [--requests 20000] [--jobs 200] [--solving 0]

Loopback only: nothing here talks to another host.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import random
import re
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import urlencode

import numpy as np

from bsb_explorer import paths
from bsb_explorer.conditions import ReducedCondition
from bsb_explorer.jobs import DaskExecutor, JobQueue, LocalExecutor
from bsb_explorer.store import Store, copy_database

HOST = "127.0.0.1"
LENGTH = re.compile(rb"content-length:\s*(\d+)", re.IGNORECASE)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HOST, 0))
        return s.getsockname()[1]


def _start_server(db: Path, port: int, workers: int = 0) -> subprocess.Popen:
    code = (f"from bsb_explorer.server import serve; serve(host={HOST!r}, port={port}, viewer_port=None, "
            f"db={str(db)!r}, workers={workers})")
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.DEVNULL)
    for _ in range(300):
        try:
            with socket.create_connection((HOST, port), timeout=0.2):
                return proc
        except OSError:
            time.sleep(0.1)
    proc.kill()
    raise RuntimeError("server did not start")


async def _client(port: int, paths_: list[str], count: int, latencies: list[float], errors: list[int]) -> None:
    reader, writer = await asyncio.open_connection(HOST, port)
    for i in range(count):
        start = time.perf_counter()
        writer.write(f"GET {paths_[i % len(paths_)]} HTTP/1.1\r\nHost: {HOST}\r\n\r\n".encode())
        head = await reader.readuntil(b"\r\n\r\n")
        await reader.readexactly(int(LENGTH.search(head).group(1)))
        latencies.append(time.perf_counter() - start)
        if head[9:12] != b"200":
            errors.append(int(head[9:12]))
    writer.close()


def _load(port: int, paths_: list[str], clients: int, requests: int) -> dict:
    latencies: list[float] = []
    errors: list[int] = []

    async def run() -> float:
        start = time.perf_counter()
        per = requests // clients
        await asyncio.gather(*(_client(port, random.sample(paths_, len(paths_)), per, latencies, errors)
                               for _ in range(clients)))
        return time.perf_counter() - start

    runner = asyncio.run
    try:  # the loop the server runs on too (uvicorn takes it when installed): the client then costs less
        import uvloop

        runner = uvloop.run
    except ImportError:
        pass
    seconds = runner(run())
    ms = np.array(latencies) * 1e3
    return {"requests": len(ms), "errors": len(errors), "p50_ms": float(np.percentile(ms, 50)),
            "p99_ms": float(np.percentile(ms, 99)), "req_per_s": len(ms) / seconds}


def copy_db(db: Path, folder: Path) -> Path:
    """A copy of `db` in `folder` for the server to work on (it writes its jobs there)."""
    copy = folder / "bsb.sqlite"
    copy_database(db, copy)  # consistent even while a build is writing to `db`
    return copy


def _queue_sweeps(db: Path, n: int) -> list[int]:
    """Queue `n` reduced sweeps the database lacks (torque scales past the shipped grid), straight into
    the file as the CLI would (no client: the per-client limit leaves them every worker)."""
    queue = JobQueue(Store(db))
    return [queue.submit_sweep("reduced", {"torque_scale": round(2.02 + 0.04 * i, 2), "bos_scale": 1.0,
                                           "direction": "forward"})[0]["id"] for i in range(n)]


def bench_curves(db: Path, clients: int, requests: int, solving: int = 0) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        copy = copy_db(db, Path(tmp))
        fields = ("torque_scale", "bos_scale", "direction")
        curves = [{k: r[k] for k in fields} for r in Store(copy).summary() if r["model"] == "reduced"]
        if not curves:
            raise SystemExit(f"{db} has no stored reduced curves: build it with `bsb-explorer precompute`")
        urls = ["/api/bsb/curve?" + urlencode(c) for c in curves]
        points = np.mean([len(Store(copy).curve("reduced", c)["points"]) for c in curves[:20]])
        port = _free_port()
        proc = _start_server(copy, port, workers=2 if solving else 0)
        try:
            print(f"curve queries: {len(curves)} stored curves (~{points:.0f} points each), {clients} clients; "
                  f"load {os.getloadavg()[0]:.1f}")
            # The first pass serialises most curves for the first time; the second is served from the cache.
            for phase, count in (("first pass", max(len(urls), clients)), ("warm", requests)):
                if phase == "warm" and solving:
                    ids = _queue_sweeps(copy, solving)
                    store = Store(copy)
                    while not any(j["state"] == "running" for j in store.jobs(ids=ids)):
                        time.sleep(0.1)
                r = _load(port, urls, clients, count)
                if phase == "warm" and solving:
                    states = [j["state"] for j in store.jobs(ids=ids)]
                    print(f"  while solving: {states.count('running')} running, {states.count('done')} done, "
                          f"{states.count('queued')} queued of {solving} sweeps at the end")
                print(f"  {phase}: {r['requests']} requests, {r['errors']} errors, p50 {r['p50_ms']:.1f} ms, "
                      f"p99 {r['p99_ms']:.1f} ms, {r['req_per_s']:.0f} req/s; load {os.getloadavg()[0]:.1f}")
        finally:
            proc.terminate()
            proc.wait(30)


def _throughput(label: str, make_executor, jobs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        store = Store(Path(tmp) / "bsb.sqlite")
        queue = JobQueue(store, poll_s=0.05)
        executor = make_executor()
        queue.start(executor)
        # Warm every worker (process start, NLP build) before timing.
        queue.wait([queue.submit_solve(ReducedCondition(mass=0.01 * i, torque_scale=2.9))[0]["id"]
                    for i in range(2 * executor.slots)], timeout_s=300)
        start = time.perf_counter()
        ids = [queue.submit_solve(ReducedCondition(mass=round(0.01 * i, 2)))[0]["id"] for i in range(jobs)]
        done = queue.wait(ids, timeout_s=600)
        seconds = time.perf_counter() - start
        queue.stop()
        failed = sum(j["state"] != "done" for j in done)
        print(f"  {label}: {jobs} solves in {seconds:.2f} s = {jobs / seconds:.1f} jobs/s ({failed} failed)")
        store.close()


def bench_queue(jobs: int) -> None:
    print(f"queue throughput: {jobs} reduced point solves")
    _throughput("1 local worker", lambda: LocalExecutor(1), jobs)
    _throughput("2 local workers", lambda: LocalExecutor(2), jobs)
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      host=HOST) as cluster:
        _throughput("Dask LocalCluster, 2 workers", lambda: DaskExecutor(cluster.scheduler_address), jobs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", type=Path, default=paths.shipped_db())
    parser.add_argument("--clients", type=int, default=50)
    parser.add_argument("--requests", type=int, default=20000)
    parser.add_argument("--jobs", type=int, default=200)
    parser.add_argument("--skip-queue", action="store_true")
    parser.add_argument("--solving", type=int, default=0, help="reduced sweeps queued to run during the warm pass")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores; python {sys.version.split()[0]}")
    bench_curves(args.db, args.clients, args.requests, args.solving)
    if not args.skip_queue:
        bench_queue(args.jobs)


if __name__ == "__main__":
    main()

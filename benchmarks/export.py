"""Benchmark of concurrent exports (issue 16, probe 3): `--clients` concurrent GETs of /api/export
against a real uvicorn server on 127.0.0.1 over a copy of the database, while one client asks
/api/health every 20 ms; prints the bytes sent, the answers' status codes, /api/health's p50 / p99 /
max latency and the server's RSS before, at its peak and after.

    python benchmarks/export.py [--db precomputed/bsb.sqlite] [--clients 80] [--format json] [--model reduced]

Loopback only: nothing here talks to another host. Bounded: one export per client, health polls
only while they run.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import httpx
import numpy as np
from api import HOST, _free_port, _start_server, copy_db  # benchmarks/api.py, beside this script

from bsb_explorer import paths


def rss_mb(pid: int) -> float:
    """Resident memory of process `pid`, MB (Linux)."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


async def run(port: int, pid: int, clients: int, params: dict) -> dict:
    base = f"http://{HOST}:{port}"
    limits = httpx.Limits(max_connections=clients + 1, max_keepalive_connections=clients + 1)
    health: list[float] = []
    peak = [rss_mb(pid)]
    done = asyncio.Event()

    async def export(client: httpx.AsyncClient) -> tuple[int, int]:
        size = 0
        async with client.stream("GET", "/api/export", params=params) as r:
            async for chunk in r.aiter_raw():
                size += len(chunk)
        return r.status_code, size

    async def poll(client: httpx.AsyncClient) -> None:
        while not done.is_set():
            start = time.perf_counter()
            r = await client.get("/api/health")
            health.append(time.perf_counter() - start)
            assert r.status_code == 200
            peak.append(rss_mb(pid))
            await asyncio.sleep(0.02)

    async with httpx.AsyncClient(base_url=base, limits=limits, timeout=300) as client:
        await client.get("/api/health")
        poller = asyncio.create_task(poll(client))
        start = time.perf_counter()
        answers = await asyncio.gather(*(export(client) for _ in range(clients)))
        seconds = time.perf_counter() - start
        done.set()
        await poller
    ms = np.array(health) * 1e3
    return {"seconds": seconds, "bytes": sum(size for _, size in answers),
            "statuses": Counter(status for status, _ in answers), "health_n": len(ms),
            "health_p50_ms": float(np.percentile(ms, 50)), "health_p99_ms": float(np.percentile(ms, 99)),
            "health_max_ms": float(ms.max()), "rss_peak_mb": max(peak)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", type=Path, default=paths.shipped_db())
    parser.add_argument("--clients", type=int, default=80)
    parser.add_argument("--format", choices=["csv", "json", "ndjson"], default="json")
    parser.add_argument("--model", default="reduced")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores; python {sys.version.split()[0]}; load {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        copy = copy_db(args.db, Path(tmp))
        port = _free_port()
        proc = _start_server(copy, port)
        try:
            httpx.get(f"http://{HOST}:{port}/api/export", params={"format": "csv", "model": "lifting"})  # warm
            before = rss_mb(proc.pid)
            r = asyncio.run(run(port, proc.pid, args.clients, {"format": args.format, "model": args.model}))
            time.sleep(1.0)
            after = rss_mb(proc.pid)
        finally:
            proc.terminate()
            proc.wait(30)
    print(f"{args.clients} concurrent exports ({args.format}, {args.model}): {r['bytes'] / 1e6:.0f} MB in "
          f"{r['seconds']:.1f} s, statuses {dict(r['statuses'])}")
    print(f"  /api/health meanwhile ({r['health_n']} requests): p50 {r['health_p50_ms']:.1f} ms, "
          f"p99 {r['health_p99_ms']:.1f} ms, max {r['health_max_ms']:.1f} ms")
    print(f"  server RSS: {before:.0f} MB before, {r['rss_peak_mb']:.0f} MB peak "
          f"(+{r['rss_peak_mb'] - before:.0f} MB), {after:.0f} MB after; load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()

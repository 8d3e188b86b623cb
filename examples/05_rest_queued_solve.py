"""Queue a solve over REST, keep the owner secret the server returns, and poll the job until done.

Run: bsb-explorer serve, then python examples/05_rest_queued_solve.py [--url http://127.0.0.1:8000]
"""

import argparse
import sys
import time

import httpx

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--url", default="http://127.0.0.1:8000", help="the server's base URL")
parser.add_argument("--mass", type=float, default=0.333, help="object mass, kg")
parser.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for the job")
args = parser.parse_args()

body = {"model": "reduced",
        "condition": {"torque_scale": 1.0, "bos_scale": 1.0, "mass": args.mass, "direction": "forward"}}
with httpx.Client(base_url=args.url, timeout=30) as client:
    reply = client.post("/api/solves", json=body)
    reply.raise_for_status()
    job = reply.json()
    if job["id"] is None:
        print("already stored")
    else:
        # The secret is shown once: it lists this client's jobs and cancels them (X-Owner-Secret).
        owner = {"X-Owner-Secret": job["owner_secret"]} if job["owner_secret"] else {}
        print(f"job {job['id']} {job['state']}")
        deadline = time.monotonic() + args.timeout
        while job["state"] in ("queued", "running"):
            if time.monotonic() > deadline:
                client.delete(f"/api/solves/{job['id']}", headers=owner)
                sys.exit(f"job {job['id']} not done in {args.timeout:.0f} s: cancelled")
            time.sleep(0.2)
            job = client.get(f"/api/solves/{job['id']}").json()
        mine = client.get("/api/solves", headers=owner).json()["jobs"]
        print(f"job {job['id']} {job['state']}; this client's jobs: {len(mine)}")
        if job["state"] != "done":
            sys.exit(f"the solve {job['state']}: {job['error']}")
    result = job["result"]
    print(f"mass {result['condition']['mass']:.4f} kg: BSB velocity {result['velocity']:.4f} m/s ({result['status']})")

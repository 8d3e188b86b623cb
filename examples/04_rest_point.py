"""One stored BSB point over REST: an exact lookup off the grid (a 404 naming the stored masses),
then the nearest stored point.

Run: bsb-explorer serve, then python examples/04_rest_point.py [--url http://127.0.0.1:8000]
"""

import argparse

import httpx

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--url", default="http://127.0.0.1:8000", help="the server's base URL")
args = parser.parse_args()

asked = {"torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward", "mass": 0.62}
with httpx.Client(base_url=args.url, timeout=30) as client:
    missed = client.get("/api/bsb/point", params=asked)
    if missed.status_code == 404:
        masses = missed.json()["stored_grid"].get("mass", [])
        print(f"{asked['mass']} kg is not stored; {len(masses)} masses are, e.g. "
              f"{', '.join(f'{m:.2f}' for m in masses[:5])} ...")
    reply = client.get("/api/bsb/point", params={**asked, "nearest": "true"})
    reply.raise_for_status()
    point = reply.json()
    print(f"nearest stored mass: {point['condition']['mass']:.4f} kg (distance {point['nearest']['distance']:.4f})")
    print(f"BSB velocity there: {point['velocity']:.4f} m/s ({point['status']})")
    print(f"trajectory: {len(point['trajectory']['t'])} samples over {point['trajectory']['t'][-1]:.3f} s")

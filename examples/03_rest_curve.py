"""A stored BSB curve over the object mass, read from a running server's REST API.

Run: bsb-explorer serve, then python examples/03_rest_curve.py [--url http://127.0.0.1:8000]
"""

import argparse

import httpx

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--url", default="http://127.0.0.1:8000", help="the server's base URL")
args = parser.parse_args()

condition = {"torque_scale": 1.0, "bos_scale": 1.0, "direction": "forward"}
reply = httpx.get(f"{args.url}/api/bsb/curve", params=condition, timeout=30)
reply.raise_for_status()  # 404 with a hint when this curve is not stored
curve = reply.json()
feasible = [p for p in curve["points"] if p["success"] and p["velocity"] is not None]
summary = curve["summary"]
print(f"{len(curve['points'])} stored points, {len(feasible)} feasible")
print(f"largest velocity: {max(p['velocity'] for p in feasible):.4f} m/s "
      f"at {max(feasible, key=lambda p: p['velocity'])['mass']:.2f} kg")
print(f"critical mass: {summary['critical_mass']:.4f} kg, transition mass: {summary['transition_mass']:.4f} kg")
print(f"largest feasible object mass: {summary['max_feasible_mass']:.4f} kg")

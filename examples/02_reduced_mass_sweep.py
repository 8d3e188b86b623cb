"""How the object mass changes the reduced mechanism's balance: critical and transition masses.

Run: python examples/02_reduced_mass_sweep.py [--html sweep.html]
"""

import argparse

import plotly.graph_objects as go

from bsb_explorer import sweep_reduced

parser = argparse.ArgumentParser()
parser.add_argument("--html", help="also write the curve as an interactive plotly page")
args = parser.parse_args()

sweep = sweep_reduced(torque_scale=1.0, bos_scale=1.0, mass_step=0.1)
summary = sweep["summary"]
print(f"critical mass   {summary['critical_mass']:.3f} kg (peak {summary['peak_velocity']:.3f} m/s)")
print(f"transition mass {summary['transition_mass']:.3f} kg")
print(f"largest feasible object mass {summary['max_feasible_mass']:.3f} kg")

if args.html:
    feasible = [p for p in sweep["points"] if p["success"]]
    fig = go.Figure(go.Scatter(x=[p["mass"] for p in feasible], y=[p["velocity"] for p in feasible],
                               mode="lines+markers", name="BSB"))
    fig.update_layout(xaxis_title="object mass (kg)", yaxis_title="CoM X velocity (m/s)")
    fig.write_html(args.html, include_plotlyjs=True)

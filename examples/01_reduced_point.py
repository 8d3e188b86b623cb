"""One balanced-state-boundary point of the reduced-order mechanism holding 0.6 kg.

Run: python examples/01_reduced_point.py
"""

from bsb_explorer import ReducedCondition, solve

result = solve(ReducedCondition(torque_scale=1.0, bos_scale=1.0, mass=0.6, direction="forward"))
limits = [name for name, active in result["active"].items() if active]
print(f"largest forward CoM velocity it can absorb: {result['velocity']:.3f} m/s ({result['status']})")
print(f"limits touched: {', '.join(limits)}")
print(f"momentum rates at onset: Hdot_c = {result['momentum_rates']['Hdot']:+.3f} N m, "
      f"Ldot_x = {result['momentum_rates']['Ldot_x']:+.3f} N")

"""A solver's time cap stops a solve that would not end, and never one that a stalled machine delays.

The reduced engine's IPOPT once had a wall-time cap: on a CI machine that stalled, an infeasible mass
(2.8125 kg) came back `Maximum_WallTime_Exceeded` where a quiet machine detects its infeasibility, so
a stored curve depended on the machine's load. The caps count CPU time.
"""

import os
import signal
import subprocess
import sys
import time

from bsb_explorer.problems.reduced_bsb import ReducedBSB

INFEASIBLE_KG = 2.8125  # past the largest feasible mass at the reference torque and BoS
CHILD = f"""
from bsb_explorer.problems.reduced_bsb import ReducedBSB
r = ReducedBSB(max_cpu_s=1.0)
m = r.mech
print("ready", flush=True)
for _ in range(40):
    print(r.solve(m.tau_ref, m.bos_ref, {INFEASIBLE_KG}, sqp=False).status, flush=True)
"""


def test_a_solve_past_its_cpu_cap_is_stopped_and_recorded_failed():
    r = ReducedBSB(max_cpu_s=1e-4)
    solution = r.solve(r.mech.tau_ref, r.mech.bos_ref, INFEASIBLE_KG, sqp=False)
    assert not solution.success
    assert solution.status == "Maximum_CpuTime_Exceeded"


def test_a_stalled_process_finishes_its_solves_with_the_quiet_verdict():
    # Each solve takes about 0.08 s of CPU against a 1 s cap; the process is stopped for 1.5 s at a time
    # while it solves, which a wall-time cap would count.
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True,
                             env=os.environ | {"OPENBLAS_NUM_THREADS": "1"})
    try:
        assert child.stdout.readline().strip() == "ready"
        for _ in range(2):
            time.sleep(0.3)
            child.send_signal(signal.SIGSTOP)
            time.sleep(1.5)
            child.send_signal(signal.SIGCONT)
        statuses = [line.strip() for line in child.stdout]
        assert child.wait(timeout=120) == 0
    finally:
        child.kill()
    assert statuses == ["Infeasible_Problem_Detected"] * 40

"""Run one push in MuJoCo: settle in the pose, push, track the plan, record, classify.

The robot first stands SETTLE_TIME in the condition's pose holding its static torques, so that the
soft contact carries the weight before anything happens (it sinks a fraction of a millimetre); then
the joint velocities jump to the push (`reference.Push.qvel`) and the plan's clock starts.
"""

from __future__ import annotations

import copy
import math
from functools import lru_cache

import mujoco
import numpy as np

from bsb_explorer.simulation import controller, mjcf, outcome
from bsb_explorer.simulation.reference import Push, Reference
from bsb_explorer.simulation.settings import FALL_TAIL, HOLD_TIME, OUTPUT_RATE, RECORD_EVERY, SETTLE_TIME


@lru_cache(maxsize=32)
def compiled(xml: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(xml)


def full_mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The dense joint-space mass matrix of the current state (mj_fullM; its signature changed in
    MuJoCo 4, which reads the sparse matrix from `data` itself)."""
    full = np.zeros((model.nv, model.nv))
    if hasattr(data, "qM"):
        mujoco.mj_fullM(model, full, data.qM)
    else:
        mujoco.mj_fullM(model, data, full)
    return full


class Simulation:
    """A MuJoCo model of a `PlanarSpec` with the indices a run needs."""

    def __init__(self, spec: mjcf.PlanarSpec, variant: mjcf.Variant = "ideal"):
        self.spec, self.variant = spec, variant
        self.model = compiled(mjcf.mjcf(spec, variant))
        self.data = mujoco.MjData(self.model)
        m = self.model
        site = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)  # noqa: E731
        self.edge_sites = np.array([site(f"{s.name}_{e}") for s in spec.soles for e in ("heel", "toe")])
        self.centre_sites = np.array([site(f"{s.name}_centre") for s in spec.soles])
        self.sole_geoms = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, s.name) for s in spec.soles])
        self.ground = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ground")
        self.joint_dofs = m.jnt_dofadr[m.actuator_trnid[:, 0]]
        self.substeps = max(1, round(1.0 / (controller.SERVO_RATE * m.opt.timestep)))

    def reset(self, qpos: np.ndarray, qvel: np.ndarray | None = None) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.data.qvel[:] = 0.0 if qvel is None else qvel
        mujoco.mj_forward(self.model, self.data)

    def set_gains(self, push: Push) -> None:
        """PD gains from the joint inertias of the current pose (`controller.gains`)."""
        full = full_mass_matrix(self.model, self.data)
        self.kp, self.kd = controller.gains(np.diag(full)[self.joint_dofs])

    def track(self, ref: Reference, ticks: int, push: Push, on_tick=None) -> int:
        """Run `ticks` servo periods tracking `ref`; `on_tick(i)` is called before each step and may
        return True to stop (the number of ticks run is returned)."""
        d, sensor, limits = self.data, push.sensor, push.limits
        q_ref, qd_ref, tau_ff = ref.padded(ticks)
        kp, kd = self.kp, self.kd
        for i in range(ticks):
            if on_tick is not None and on_tick(i):
                return i
            q, qd = sensor @ d.qpos, sensor @ d.qvel
            d.ctrl[:] = controller.command(tau_ff[i], q_ref[i], qd_ref[i], q, qd, limits, kp, kd)
            mujoco.mj_step(self.model, d, self.substeps)  # self.model: a release swaps it mid-run
        return ticks

    def release_object(self) -> None:
        """The object leaves the hands: its welded bodies lose their mass (in a copy of the model, which
        is shared between runs), and the derived constants (subtree masses) are recomputed."""
        m = copy.deepcopy(self.model)
        for b in range(m.nbody):
            if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b).startswith("object"):
                m.body_mass[b], m.body_inertia[b] = 0.0, mjcf.POINT_INERTIA
        d = self.data
        state = d.qpos.copy(), d.qvel.copy(), d.ctrl.copy(), d.time
        mujoco.mj_setConst(m, d)  # uses `d` as scratch at qpos0: the state is put back below
        d.qpos[:], d.qvel[:], d.ctrl[:], d.time = state
        mujoco.mj_forward(m, d)
        self.model = m

    def normal_forces(self) -> float:
        """Sum of the normal contact forces (N) on the robot."""
        f = np.zeros(6)
        total = 0.0
        for i in range(self.data.ncon):
            mujoco.mj_contactForce(self.model, self.data, i, f)
            total += f[0]
        return total

    def other_contact(self) -> bool:
        """Whether a geom other than the soles touches the ground."""
        c = self.data.contact
        if self.data.ncon == 0:
            return False
        g1, g2 = np.asarray(c.geom1), np.asarray(c.geom2)
        other = np.where(g1 == self.ground, g2, g1)
        return bool(np.any(~np.isin(other, self.sole_geoms)))

    def record(self, ref: Reference, ticks: int, push: Push) -> outcome.Record:
        """Track `ref` for `ticks` servo periods from the current state, recording every
        RECORD_EVERY ticks; stops FALL_TAIL after a fall, or when the integration fails."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        rows = -(-ticks // RECORD_EVERY)
        raw = {"qpos": np.zeros((rows, m.nq)), "com": np.zeros((rows, 3)), "com_vel": np.zeros((rows, 3)),
               "sites": np.zeros((rows, len(self.edge_sites) + len(self.centre_sites), 3)),
               "other": np.zeros(rows, bool), "speed": np.zeros(rows)}
        sites = np.r_[self.edge_sites, self.centre_sites]
        # a fall is a CoM well below where the plan has it (a plan may lower a heavy object a lot)
        planned = ref.com_heights(ticks)
        if planned is None:
            planned = np.full(ticks, d.subtree_com[0, 2])
        fall_height = outcome.FALL_HEIGHT * planned
        tail = round(FALL_TAIL * controller.SERVO_RATE / RECORD_EVERY)
        state = {"n": 0, "fell": None, "diverged": False}

        def on_tick(i: int) -> bool:
            if i == push.release_tick:
                self.release_object()
            if i % RECORD_EVERY:
                return False
            if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0 or not np.isfinite(d.qpos).all():
                state["diverged"] = True
                return True
            r = i // RECORD_EVERY
            mujoco.mj_subtreeVel(self.model, d)
            raw["qpos"][r], raw["com"][r], raw["com_vel"][r] = d.qpos, d.subtree_com[0], d.subtree_linvel[0]
            raw["sites"][r] = d.site_xpos[sites]
            raw["other"][r] = self.other_contact()
            raw["speed"][r] = np.max(np.abs(d.qvel[self.joint_dofs]))
            state["n"] = r + 1
            if state["fell"] is None and (raw["other"][r] or raw["com"][r, 2] < fall_height[i]):
                state["fell"] = r
            return state["fell"] is not None and r - state["fell"] >= tail

        self.track(ref, ticks, push, on_tick)
        n, ne = state["n"], len(self.edge_sites)
        edge, centre = raw["sites"][:n, :ne], raw["sites"][:n, ne:]
        heel, toe = edge[:, 0::2], edge[:, 1::2]
        return outcome.Record(
            t=np.arange(n) * RECORD_EVERY / controller.SERVO_RATE, q=raw["qpos"][:n],
            com=raw["com"][:n][:, [0, 2]], com_vel=raw["com_vel"][:n][:, [0, 2]],
            edges=edge[:, :, 2] - edge[0, :, 2], sole_x=centre[:, :, 0] - centre[0, :, 0],
            tilt=np.arctan2(toe[:, :, 2] - heel[:, :, 2], toe[:, :, 0] - heel[:, :, 0]),
            other_contact=raw["other"][:n], joint_speed=raw["speed"][:n], diverged=state["diverged"],
            com_planned=planned[::RECORD_EVERY][:n],
        )


def simulate_push(spec: mjcf.PlanarSpec, push: Push, variant: mjcf.Variant = "ideal") -> dict:
    """Settle, push, track, classify: the result of one simulated push."""
    sim = Simulation(spec, variant)
    sim.reset(push.qpos)
    sim.set_gains(push)
    sim.track(push.hold, round(SETTLE_TIME * controller.SERVO_RATE), push)
    sim.data.qvel[:] = push.qvel
    duration = push.reference.t[-1] + HOLD_TIME
    rec = sim.record(push.reference, int(math.ceil(duration * controller.SERVO_RATE)), push)
    summary = outcome.classify(rec)
    every = max(1, round(controller.SERVO_RATE / RECORD_EVERY / OUTPUT_RATE))
    return {
        **summary,
        "bsb_velocity": push.bsb_velocity,
        "initial_velocity": push.initial_velocity,
        "variant": variant,
        "reference": push.reference.kind,
        "diverged": rec.diverged,
        "joint_names": [j.name for j in spec.joints],
        "t": rec.t[::every].tolist(),
        "q": rec.q[::every].tolist(),
        "com": rec.com[::every].tolist(),
        "com_velocity": rec.com_vel[::every].tolist(),
    }

"""The plant: MuJoCo simulates every arm and the object, and alone knows the truth.

It applies joint torques (clipped to each actuator's range), steps the physics, and gives out
joint positions, which is all an agent may ever receive. It also records what no agent may get:
joint velocities, wrist force/torque readings, contact forces and the object's pose.

A MuJoCo warning (an unstable simulation) raises :class:`coop.errors.SimulationError` at the
step where it happened, instead of letting NaNs or a silent reset through.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from coop import models
from coop.errors import SimulationError
from plant import scene

_WARNINGS = [w for w in mujoco.mjtWarning.__members__.values() if w != mujoco.mjtWarning.mjNWARNING]


def _as_slice(addresses: np.ndarray) -> slice | np.ndarray:
    """``addresses`` as the equal slice if they are consecutive, else unchanged."""
    a = np.asarray(addresses)
    if a.ndim == 1 and len(a) and np.array_equal(a, np.arange(a[0], a[0] + len(a))):
        return slice(int(a[0]), int(a[0]) + len(a))
    return a


@dataclass
class TorqueCounters:
    """Per-robot counts of torques the plant had to change before applying them.

    Attributes:
        clipped: control steps where at least one joint torque was outside its range [count].
        rejected: control steps where the torque was not finite; the previous one was held.
    """

    clipped: int = 0
    rejected: int = 0


@dataclass
class RobotTruth:
    """What the plant knows of one robot after a step; frames are the world frame.

    Attributes:
        q: joint positions [rad].
        qdot: joint velocities [rad/s].
        tau: the torques actually applied during the last step [N m].
        force_world: total contact force the fingertip applies on the object [N].
        ft_force_sensor: wrist force sensor reading, in the sensor site frame [N].
        tip_pos: fingertip sphere centre [m].
    """

    q: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    force_world: np.ndarray
    ft_force_sensor: np.ndarray
    tip_pos: np.ndarray


@dataclass
class Plant:
    """MuJoCo world of a scenario; one :meth:`step` advances one control period."""

    scenario: object
    model: mujoco.MjModel = field(init=False)
    data: mujoco.MjData = field(init=False)

    def __post_init__(self):
        self.model = scene.build_spec(self.scenario).compile()
        self.data = mujoco.MjData(self.model)
        self.robot_names = [r.name for r in self.scenario.robots]
        self.idx = scene.index(self.model, self.robot_names)
        self.substeps = int(self.scenario.physics_substeps)
        self.counters = {name: TorqueCounters() for name in self.robot_names}
        self._tau = {name: np.zeros(len(self.idx.robot_dof[name])) for name in self.robot_names}
        self._ctrl_lo = self.model.actuator_ctrlrange[:, 0].copy()
        self._ctrl_hi = self.model.actuator_ctrlrange[:, 1].copy()
        self.steps = 0
        # Per robot: its qpos, dof and actuator addresses as slices where they are contiguous
        # (they are, one robot's joints in a row): a slice reads a view, an index array a copy.
        self._qpos = {n: _as_slice(self.idx.robot_qpos[n]) for n in self.robot_names}
        self._dof = {n: _as_slice(self.idx.robot_dof[n]) for n in self.robot_names}
        self._ctrl = {n: _as_slice(self.idx.robot_ctrl[n]) for n in self.robot_names}
        # MjData's arrays are fixed buffers: each attribute read builds a new numpy wrapper
        # (about 0.3 µs), so the views the loop reads every step are taken once, here.
        d = self.data
        self._warning_number = d.warning.number
        self._views = {}
        for n in self.robot_names:
            if not isinstance(self._qpos[n], slice) or not isinstance(self._dof[n], slice):
                raise ValueError(f"robot {n!r}: its joints are not consecutive in the scene")
            ft, tip_force = self.idx.ft_force_adr[n], self.idx.tip_force_adr[n]
            self._views[n] = (
                d.qpos[self._qpos[n]],
                d.qvel[self._dof[n]],
                d.sensordata[ft : ft + 3],
                d.site_xpos[self.idx.tip_site[n]],
                d.sensordata[tip_force : tip_force + 3],
            )
        # The wrist sensor sites' orientations (3 x 3 views), and the weight of what hangs
        # below each sensor (its tool), m_tool g [N], world: for wrist_force_world.
        self._site_mats, self._tool_weight = {}, {}
        for n in self.robot_names:
            site = self.model.site(f"{n}/{models.FT_SENSOR_SITE}")
            self._site_mats[n] = d.site_xmat[site.id].reshape(3, 3)
            self._tool_weight[n] = float(self.model.body_subtreemass[site.bodyid[0]]) * self.model.opt.gravity
        a = self.idx.object_qpos
        self._object_views = (d.qpos[a : a + 3], d.qpos[a + 3 : a + 7])

    # -- configuration -------------------------------------------------------------------

    def set_joint_positions(self, name: str, q: np.ndarray) -> None:
        """Place robot ``name`` at joint positions ``q`` [rad], at rest (before the run)."""
        self.data.qpos[self.idx.robot_qpos[name]] = q
        self.data.qvel[self.idx.robot_dof[name]] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def torque_limits(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper joint torque limits [N m] of robot ``name``."""
        ctrl = self.idx.robot_ctrl[name]
        return self._ctrl_lo[ctrl].copy(), self._ctrl_hi[ctrl].copy()

    # -- the loop ------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    def joint_positions(self, name: str) -> np.ndarray:
        """True joint positions of robot ``name`` [rad] (encoders are applied elsewhere)."""
        return self.data.qpos[self.idx.robot_qpos[name]].copy()

    def apply_torques(self, name: str, tau: np.ndarray) -> np.ndarray:
        """Set robot ``name``'s joint torques [N m] for the next step; returns what is applied.

        A non-finite torque is rejected and the previous one held (zero-order hold); a torque
        outside an actuator's range is clipped to it. Both are counted, never raised.
        """
        ctrl = self._ctrl[name]
        tau = np.asarray(tau, dtype=float)
        # A few joints: Python's math on the list is cheaper than numpy's reductions here.
        if tau.shape != self._tau[name].shape or not all(map(math.isfinite, tau.tolist())):
            self.counters[name].rejected += 1
            tau = self._tau[name]
        lo, hi = self._ctrl_lo[ctrl], self._ctrl_hi[ctrl]
        clipped = np.minimum(np.maximum(tau, lo), hi)  # np.clip, without its wrappers (finite tau)
        if clipped.tolist() != tau.tolist():
            self.counters[name].clipped += 1
        self._tau[name] = clipped
        self.data.ctrl[ctrl] = clipped
        return clipped

    def step(self) -> None:
        """Advance one control period: ``physics_substeps`` MuJoCo steps, warnings as errors."""
        m, d = self.model, self.data
        counts = self._warning_number
        for _ in range(self.substeps):
            t_before = float(d.time)
            mujoco.mj_step(m, d)
            # Checked after every substep: on a bad state MuJoCo resets the data (time back to
            # 0), so a later check would report the wrong time and simulate from the reset.
            # One read of every warning's count (a list: cheaper than ndarray.any for a few
            # ints); the names only on the rare bad path.
            if any(counts.tolist()):
                for w in _WARNINGS:
                    if d.warning[w].number > 0:
                        raise SimulationError(
                            t_before, f"MuJoCo warning {w.name} (info {d.warning[w].lastinfo})"
                        )
        self.steps += 1

    # -- truth ---------------------------------------------------------------------------

    def fingertip_force_world(self, name: str) -> np.ndarray:
        """Net contact force robot ``name``'s fingertip applies on the object [N], world frame:
        its :data:`plant.scene.TIP_FORCE_SENSOR`, which MuJoCo computed at the last step's (or
        ``mj_forward``'s) contacts, the fingertip-object pairs only."""
        return self._views[name][4].copy()

    def wrist_force_world(self, name: str) -> np.ndarray:
        """Robot ``name``'s wrist force sensor reading, world frame, its tool's weight removed
        [N] (:class:`bus_schema.StateMsg`'s ``wrist_force_N``): the force the fingertip applies
        on the object (truth's ``force_world``, the sign of lambda_d n), as the wrist sees it,
        i.e. plus the tool's inertia m_tool a_tool.

        MuJoCo's ``ft_force`` is the force the parent body (the forearm) applies on the tool,
        in the sensor site's frame, at the last step's (or ``mj_forward``'s) state:
        f_site = R^T (f_tip + m_tool (a_tool - g)), g = (0, 0, -9.81) m/s^2. So
        R f_site + m_tool g = f_tip + m_tool a_tool: a sensor compensated for its tool's
        gravity, as one is in practice."""
        return self._site_mats[name] @ self._views[name][2] + self._tool_weight[name]

    def fingertip_forces_world(self) -> dict[str, np.ndarray]:
        """:meth:`fingertip_force_world` of every robot [N], world."""
        return {name: self._views[name][4].copy() for name in self.robot_names}

    def robot_truth(self, name: str) -> RobotTruth:
        """Everything the plant knows of robot ``name`` now (see :class:`RobotTruth`)."""
        q, qdot, ft, tip, force = self._views[name]
        return RobotTruth(q.copy(), qdot.copy(), self._tau[name].copy(), force.copy(), ft.copy(), tip.copy())

    def robot_truths(self) -> dict[str, RobotTruth]:
        """:meth:`robot_truth` of every robot."""
        return {name: self.robot_truth(name) for name in self.robot_names}

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Object position [m] and orientation quaternion (w, x, y, z), world frame."""
        pos, quat = self._object_views
        return pos.copy(), quat.copy()

"""One finger's controller-observer: the law (11) with the observer (13)-(14).

It works from two things only: its own measured joint positions and the time. Everything it
knows of the world comes from the scenario, once, at start-up: its own model file, its base pose,
its contact face, its desired path and force, and its gains. It has no knowledge of any other
robot, which is the decentralization of the paper.

Each :meth:`ControllerObserver.step` is one control period:
  1. velocity estimate (observer, difference or oracle) -> q_hat, qdot_hat, qdot_o (8), z;
  2. desired trajectory q_d, qdot_d, qddot_d and constrained position p_d (2);
  3. in contact: J_phi, J_phi^+, Q and their rates along qdot_o (Property 5); in free motion
     Q = I and J_phi = 0, as the paper does before t = 15 s;
  4. qdot_r (5) and qddot_r_hat (7) (in contact, 3 and 4 with (11)'s contact terms in one
     block on Python floats, :mod:`agents.contact_block`);
  5. the torque (11), with the desired tangential force's feedforward J^T f_td if the scenario
     asks for one (force.tangential, agents.law), then the observer's update.

The constrained velocity pdot is estimated as J_phi qdot_o (it is not measured).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from agents import reference
from agents.constraint import FaceConstraint, OneContact, Projection, free_motion
from agents.contact_block import ContactBlock
from agents.desired import JointDesired
from agents.law import contact_point_jacobian, control_torque, tangential_feedforward
from agents.robot_model import RobotModel
from agents.time_part import TimePart, TimeParts
from agents.timeline import Timeline
from agents.velocity import VelocitySource, make_velocity_source
from coop import models
from coop.scenario.desired_force import DesiredForce
from coop.scenario.tangential_force import TangentialForce
from coop.scenario.task_path import TaskPath


class StepOutput(NamedTuple):
    """What one control step produces (rad, rad/s, N m, N).

    s_hat and r_hat are the agent's estimates of s (6) and r (9): it has no true velocity, so
    s_hat = qdot_hat - qdot_r and r_hat = zdot + Lambda z with zdot a backward difference over
    dt [s]. They feed only the diagnostics, so they are formed when read.
    """

    tau: np.ndarray
    q_hat: np.ndarray
    qdot_hat: np.ndarray
    qdot_o: np.ndarray
    z: np.ndarray
    qdot_r: np.ndarray
    q_d: np.ndarray
    lambda_d: np.ndarray
    x_d_world: np.ndarray
    constrained: bool
    z_prev: np.ndarray
    dt: float
    Lambda: float

    @property
    def s_hat(self) -> np.ndarray:
        return self.qdot_hat - self.qdot_r

    @property
    def r_hat(self) -> np.ndarray:
        return (self.z - self.z_prev) / self.dt + self.Lambda * self.z


def contact_face(scenario, robot_spec) -> FaceConstraint:
    """The robot's contact face in its base frame, from the scenario's world-frame data."""
    R_bw = robot_spec.R_world_base.T
    n_world = np.asarray(robot_spec.push_direction_in_world, dtype=float)
    face_point_world = np.asarray(scenario.object.center_on_stand_m, dtype=float) + np.asarray(
        robot_spec.contact_offset_m, dtype=float
    )
    radius = models.fingertip_radius_m(robot_spec.model)
    offset = float(n_world @ (face_point_world - np.asarray(robot_spec.base_pos_in_world_m)))
    return FaceConstraint(normal=R_bw @ n_world, offset_m=offset - radius)


class ControllerObserver:
    """Law (11) + observer (13)-(14) of robot ``robot_name`` of ``scenario``.

    In contact, the step's block of Property 5, (5), (7) and (11)'s contact terms runs on
    Python floats (:mod:`agents.contact_block`) unless ``float_contact_block`` is False: then
    on the numpy reference (agents.constraint, agents.reference, agents.law), equal to 1e-12.
    """

    float_contact_block = True

    def __init__(self, scenario, robot_name: str, velocity: str | None = None):
        spec = scenario.robot(robot_name)
        self.scenario = scenario
        self.name = robot_name
        err = spec.model_error  # the agent's belief only: the plant keeps the true model
        self.model = RobotModel(spec.model, err.mass_scale, err.damping_scale)
        g = spec.gains
        self.Lambda, self.k_d, self.beta = float(g.Lambda), float(g.k_d), float(g.beta)
        self.K_R = np.asarray(g.K_R, dtype=float)
        self.period_s = scenario.control_period_s
        self.face = contact_face(scenario, spec)
        radius = models.fingertip_radius_m(spec.model)
        self.task_path = TaskPath(scenario, robot_name, radius)
        self.desired = JointDesired(
            self.model, self.task_path, spec.R_world_base, spec.base_pos_in_world_m, spec.ik_seed_rad
        )
        self.force = DesiredForce(scenario.force_segments)
        self.timeline = Timeline(
            scenario, self.task_path, self.force, self.desired.R_base_world, self.desired.base_pos
        )
        # The desired tangential force f_td (force.tangential), base frame, at every step of the
        # timeline's grid; None for "zero", where the law is the paper's (11) bit for bit.
        self.tangential = TangentialForce(scenario, robot_name, self.task_path)
        # dynamics_share feeds f_td forward where it acts, at the contact point c = p + r n on the
        # fingertip sphere's surface, not at its centre p: the lever r n [m] (agents.law).
        self.f_td_lever = (
            models.fingertip_radius_m(spec.model) * self.face.normal
            if self.tangential.kind == "dynamics_share"
            else None
        )
        self._f_t = (
            (
                self.tangential.values(np.arange(self.timeline.n_steps + 1) * self.timeline.T)
                @ self.desired.R_base_world.T
            )
            if self.tangential.active
            else None
        )
        self.time_parts = TimeParts(
            self.timeline,
            self.desired,
            self.face,
            self._f_t,
            self.tangential_force,
        )
        self._prepared: tuple[float, TimePart] | None = None
        self._pending: tuple[np.ndarray, int] | None = None  # a deferred observer update
        self.velocity_variant = velocity or scenario.velocity
        self.velocity: VelocitySource | None = None  # made at the first measurement: q_hat(0) = q(0), at rest
        self._free = free_motion(self.model.n)
        self._contact_block = ContactBlock(self.face, self.Lambda, self.beta, self.K_R)
        self._z_prev = np.zeros(self.model.n)
        self.last: StepOutput | None = None  # the output of the last step

    def prepare(self, t: float) -> None:
        """Compute what the step of time t [s] needs of time alone, ahead of that step.

        An agent on the bus calls this for the next step right after it sent its torque, so
        that even the table lookup (:class:`agents.time_part.TimeParts`), or the inverse
        kinematics of an off-grid time, runs while the torque travels.
        """
        self._prepared = (t, self._time_part(t))

    def _time_part(self, t: float) -> TimePart:
        ready = self._prepared
        if ready is not None and ready[0] == t:
            return ready[1]
        return self.time_parts(t)

    def complete(self) -> None:
        """The observer's update (13)-(14) of the last step, if :meth:`step` deferred it."""
        if self._pending is not None:
            qddot_r, periods = self._pending
            self._pending = None
            self.velocity.update(qddot_r, periods)  # type: ignore[union-attr]  # set by the step that deferred

    @property
    def f_td_table(self) -> np.ndarray | None:
        """f_td on the timeline's grid, (n_steps + 1, 3) [N], base frame; None for "zero"."""
        return self._f_t

    def tangential_force(self, t: float) -> np.ndarray | None:
        """f_td(t) [N], base frame (coop.scenario.tangential_force), or None if force.tangential
        is "zero"."""
        if self._f_t is None:
            return None
        k = self.timeline.index(t)
        return self._f_t[k] if k is not None else self.desired.R_base_world @ self.tangential(t)

    def step(
        self,
        t: float,
        q: np.ndarray,
        qdot_true: np.ndarray | None = None,
        periods: int = 1,
        defer_update: bool = False,
    ) -> StepOutput:
        """One control period at time t [s] from the measured joint positions q [rad].

        ``periods``: control periods since the previous measurement processed (1 unless
        measurements were skipped: the observer is then carried over the gap along the
        desired path, :mod:`agents.observer`).
        ``defer_update``: leave the observer's update, which the torque does not need, to
        :meth:`complete` (an agent on the bus calls it once the torque is sent).
        """
        self.torque(t, q, periods, qdot_true)
        if not defer_update:
            self.complete()
        return self.last  # type: ignore[return-value]  # set by torque()

    def torque(
        self, t_s: float, q_rad: np.ndarray, periods: int = 1, qdot_true_rad_s: np.ndarray | None = None
    ) -> np.ndarray:
        """:meth:`step`'s torque (11) [N m]; its whole output is :attr:`last`, and the observer's
        update waits for :meth:`complete` (or the next step)."""
        t, q, qdot_true = t_s, np.asarray(q_rad, dtype=float), qdot_true_rad_s
        self.complete()  # a deferred update belongs to the previous step: it comes first
        if self.velocity is None:
            self.velocity = make_velocity_source(
                self.velocity_variant,
                q,
                self.Lambda,
                self.k_d,
                self.period_s,
                self.scenario.difference.filter_cutoff_hz,
            )
        w = self._time_part(t)
        d = w.desired
        if periods > 1:  # measurements were skipped: carry the estimate over the gap
            k_from = round(t / self.period_s) - (periods - 1)  # the grid time the state is at
            before = self._time_part(k_from * self.period_s).desired
            self.velocity.skip(d.q_d - before.q_d, d.qdot_d - before.qdot_d)
        e = self.velocity.estimate(q, qdot_true, periods)
        o: Projection
        J_ft = None  # the Jacobian of the point where f_td acts
        if w.constrained:
            if self.f_td_lever is None:
                p_tip, J, Jdot = self.model.tip_jacobian_and_rate(q, e.qdot_o)
                J_ft = J
            else:
                p_tip, J, Jdot, J_w = self.model.tip_jacobian_and_rate(q, e.qdot_o, angular=True)
                J_ft = contact_point_jacobian(J, J_w, self.f_td_lever)
        if w.constrained and self.float_contact_block:
            qdot_r, qddot_r, tau_c = self._contact_block(
                J, Jdot, p_tip, d.q_d, d.qdot_d, d.qddot_d, e.q_hat, e.qdot_hat, e.qdot_o,
                w.pdot_d, w.pddot_d, w.phi_d, float(w.lambda_d[0]),
            )  # fmt: skip
            tau = self.model.inverse_dynamics(q, qdot_r, qddot_r) + tau_c
            if w.f_t is not None:
                tau = tau + tangential_feedforward(J_ft, w.f_t)  # type: ignore[arg-type]
        else:  # the numpy reference; free motion has no contact block
            if w.constrained:
                face = self.face
                o = OneContact(face.row(J), face.row(Jdot))  # one face: J_phi is one row
                delta_p = face.phi(p_tip) - w.phi_d
                pdot = float(o.j @ e.qdot_o)
            else:
                o, delta_p, pdot = self._free, 0.0, 0.0
            qdot_r, qddot_r = reference.qdot_r_and_qddot_r_hat(
                o, d.q_d, d.qdot_d, d.qddot_d, e.q_hat, e.qdot_hat, self.Lambda,
                w.pdot_d, w.pddot_d, pdot, self.beta, delta_p,
            )  # fmt: skip
            tau = control_torque(
                self.model, q, qdot_r, qddot_r, e.qdot_o, self.K_R, o.J_phi, w.lambda_d, J_ft, w.f_t
            )
        self._pending = (qddot_r, 1)  # to the next period; a gap is carried by skip()
        z_prev, self._z_prev = self._z_prev, e.z
        self.last = StepOutput(
            tau,
            e.q_hat,
            e.qdot_hat,
            e.qdot_o,
            e.z,
            qdot_r,
            d.q_d,
            w.lambda_d,
            w.x_d_world,
            w.constrained,
            z_prev,
            self.period_s * periods,
            self.Lambda,
        )
        return tau

    def advance(self, t_next_s: float) -> None:
        """:meth:`complete`, then :meth:`prepare` for t_next_s [s], in one call: what an agent
        does once its torque is sent (written out: this runs every period)."""
        if self._pending is not None:
            qddot_r, periods = self._pending
            self._pending = None
            self.velocity.update(qddot_r, periods)  # type: ignore[union-attr]  # set by the step that deferred
        self._prepared = (t_next_s, self._time_part(t_next_s))


def initial_joint_positions(scenario, robot_name: str) -> np.ndarray:
    """q_d(0) of a robot: where the plant places the arm, at rest, before the run [rad]."""
    spec = scenario.robot(robot_name)
    robot = RobotModel(spec.model)
    path = TaskPath(scenario, robot_name, models.fingertip_radius_m(spec.model))
    desired = JointDesired(robot, path, spec.R_world_base, spec.base_pos_in_world_m, spec.ik_seed_rad)
    return desired(0.0).q_d

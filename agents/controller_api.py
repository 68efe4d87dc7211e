"""The controller interface: what a class must offer to run as one robot's agent.

Every robot of a scenario runs one controller in its own agent process (or, with
``--transport inproc``, in the one process): the paper's controller-observer (``"paper"``, the
default), another built-in, or a class of your own, chosen per robot by the scenario::

    [[robots]]
    name = "a255"
    controller = "examples/joint_pd.py:JointPD"   # or "package.module:Class", or "paper"
    [robots.controller_options]                   # optional; handed to the constructor
    kp = [60.0, 60.0, 40.0]

A file path is relative to the scenario file's folder (``--set`` values: to the current
directory). Loading a file or a module runs its code, as an import does (SAFETY.md).

The minimal contract: nothing else is needed
--------------------------------------------

``Cls(scenario, robot, options)``
    constructed once per robot, before the run. ``scenario`` is the resolved
    :class:`coop.scenario.Scenario`, the agent's own part of it: it holds only this robot
    (``scenario.robots == (scenario.robot(robot),)``; ``scenario.finger_count`` is still the
    number l of fingers on the object). ``robot`` is the robot's name. ``options`` is the
    robot's ``controller_options`` table as a dict (empty if absent).

``step(t_s, q_rad) -> tau_Nm``
    once a control period: the sim time t [s] of the measurement and the measured joint
    positions q [rad], a read-only float64 array of n_i (the robot's joint count, joint order
    of its model); returns n_i joint torques [N m] (an array or a sequence of floats). No joint
    velocity and no force is measured: estimate what you need from q and t.

At start-up (before the run, in ``coop run`` before any process starts), the class is loaded,
constructed, and a throwaway instance takes one ``step(0.0, q0)`` on the initial pose q0 (the
arm at rest on its desired path at t = 0, :func:`initial_pose`); a wrong shape, a non-finite
value or an exception there stops the run with one sentence naming ``robots[i].controller``.
The instance that runs is a fresh one. During the run a non-finite torque is never applied
(the plant rejects and counts it; in process the run stops as an unstable simulation).

Optional, each used only if present
-----------------------------------

``step(t_s, q_rad, periods=k)``
    if ``step`` has a parameter named ``periods``, it gets the number of control periods k >= 1
    since the previous state it was given: 1 in lockstep, more when a real-time agent skipped
    stale states. Without it a controller never learns of a gap.

``step(..., wrist_force_N=f)``
    a class attribute ``sensors = ("wrist_force",)`` asks for the robot's wrist force sensor
    reading (:data:`SENSORS` lists the sensors and the keyword each arrives as): f, array of 3
    [N], world frame, the force the fingertip applies on what it touches (the object), as
    truth.npz's ``R.force_world`` (so ``push_direction_in_world @ f`` is the normal force,
    >= 0 while pushing). Only this robot's reading reaches its agent. The start-up check's
    first step gets zeros.

``diagnostics() -> dict[str, float | array]``
    called after a step, when the dashboard wants a sample (every few steps, not every step):
    named values [units in your names] that travel in the robot's DiagMsg and appear on the
    dashboard under ``diagnostics/<robot>/<name>``. At most :data:`MAX_DIAGNOSTICS` names of
    [a-zA-Z0-9_] (up to 32 characters), each a finite float or a 1-D array of up to 64 of them
    (a non-finite value makes the dashboard reject that sample, and count it). The names
    q_hat, qdot_hat, z, s, r, q_d (n_i values each) and lambda_d are the paper's: they take
    its DiagMsg entries, and a ``qdot_hat`` is drawn as the paper's is, against the true
    velocity (``errors/<robot>/velocity``).

``recorded() -> (qdot_hat_rad_s | None, q_d_rad | None)``
    called after every step: the controller's joint velocity estimate and desired joint
    positions for this step, which the plant records in truth.npz as ``R.qdot_est`` and
    ``R.q_d`` (NaN without; metrics.json's "velocity_rms_err_rad_s" is then NaN too).

``prepare(t_next_s)``
    called after the torque was sent, off the path from state to torque: do here what the
    next step (at sim time t_next_s [s]) needs of time alone, or an update the torque did not
    need.

``feedforward() -> array (scenario.n_steps + 1, n_i) [N m]``
    the torque your law would apply at t_k = k T, k = 0 .. n_steps, were the arm exactly on
    its desired path: in real time (``--mode realtime``) the agent sends its change over the
    next 260 ms with every tenth torque, and a plant that misses this agent's torques follows
    it (:mod:`agents.feedforward`, :mod:`plant.zero_order_hold`). A controller without one
    gets the plant's zero-order hold of its last torque, and the brake after the plant's
    silence bound (250 ms), as any silent agent.

Helpers: :class:`RobotContext`
------------------------------

``RobotContext(scenario, robot)`` gives what almost every controller needs of the scenario
(:mod:`agents.robot_context` lists each with its frame and unit): ``model`` (Pinocchio,
:class:`agents.robot_model.RobotModel`, with the scenario's model error: what the agent
believes), ``n``, ``period_s``, ``n_steps``, ``q0_rad``, ``desired_tip_world(t)`` and
``desired_tip_base(t)`` (x_d, xdot_d, xddot_d), ``desired_joints(t)`` (q_d, qdot_d, qddot_d by
inverse kinematics), ``desired_force_N(t)`` (lambda_d), ``in_contact(t)``,
``push_direction_world``, ``push_direction_base``, ``face`` (the contact face, base frame),
``desired_tangential_force_world_N(t)``, ``gravity_torque_Nm(q)``, ``tip_position_base(q)``,
``tip_position_world(q)``, ``tip_jacobian_base(q)``, ``tip_jacobian_world(q)``,
``R_world_base``, ``base_pos_in_world_m`` and ``fingertip_radius_m``.

A complete example: ``examples/joint_pd.py`` (README, "Adding a controller").
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

import numpy as np

from agents.robot_context import RobotContext, initial_pose
from bus_schema.monitoring import MAX_NAMED

__all__ = [
    "MAX_DIAGNOSTICS",
    "SENSORS",
    "Controller",
    "RobotContext",
    "initial_pose",
    "step_keywords",
]

#: Sensor name (in a class's ``sensors``) -> the keyword its reading arrives as in ``step``.
SENSORS: dict[str, str] = {"wrist_force": "wrist_force_N"}

#: Most named diagnostics a controller may return beyond the paper's (what one DiagMsg carries).
MAX_DIAGNOSTICS = MAX_NAMED


@runtime_checkable
class Controller(Protocol):
    """The minimal contract (module docstring); the optional methods are looked up by name."""

    def __init__(self, scenario: Any, robot: str, options: Mapping[str, Any]) -> None: ...

    def step(self, t_s: float, q_rad: np.ndarray) -> Any: ...


def step_keywords(cls: type) -> tuple[bool, tuple[str, ...]]:
    """(whether ``cls.step`` takes ``periods``, the sensor keywords it gets), from the class."""
    import inspect

    try:
        params = inspect.signature(cls.step).parameters  # type: ignore[attr-defined]  # checked by the loader
    except (TypeError, ValueError):  # a builtin or a C callable: no signature to read
        params = {}  # type: ignore[assignment]
    takes_periods = "periods" in params or any(p.kind is p.VAR_KEYWORD for p in params.values())
    sensors = tuple(getattr(cls, "sensors", ()) or ())
    return takes_periods, tuple(SENSORS[s] for s in sensors if s in SENSORS)

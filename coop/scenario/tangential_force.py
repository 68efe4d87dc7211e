"""Desired tangential force f_t(t) of one finger [N], WORLD frame: the f_dy, f_dz of the paper.

The paper's desired force has a normal part, lambda_d along the push direction n
(:mod:`coop.scenario.desired_force`), and tangential parts f_dy, f_dz, which its experiment sets to zero.
The scenario field ``force.tangential`` chooses them (:data:`coop.scenario.TANGENTIAL_FORCES`):

- ``"zero"``: f_t = 0, the paper and the default: nothing is added to the law;
- ``"weight_share"``: each of the l fingers carries its share of the object's weight,

      f_t(t) = sigma(t) (m g / l) e_z                                     [N]

  the force the finger applies ON the object, upward (+z of the world), with m the object's mass
  (``object.mass_kg``), g = :data:`GRAVITY_M_S2` (the plant's, MuJoCo's default) and l the number
  of robots of the scenario. It needs no sensing and no talk between fingers: like the path, it
  is a number each finger knows from the scenario. sigma(t) in [0, 1] is the weight's blend,

      sigma = 0                                   t <= lift_start_s
            = s((t - lift_start_s) / (lift_end_s - lift_start_s))           during the lift
            = 1                                   lift_end_s <= t <= put_down_start_s
            = 1 - s((t - put_down_start_s) / (put_down_end_s - put_down_start_s))   put-down
            = 0                                   t >= put_down_end_s

  with s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, the rest-to-rest quintic of the path's lift and
  put-down (:mod:`coop.scenario.quintic`): sigma is C2, like every other desired signal, and follows the
  object's height off its stand. A zero-length window is a step.
- ``"dynamics_share"``: each finger carries its share of the whole force that moves the object
  along its desired path, its weight and its inertia:

      f_t(t) = sigma(t) (m / l) (g e_z + xddot_c(t))                      [N]

  with xddot_c(t) the desired acceleration of the grasp centre (:meth:`coop.scenario.task_path.
  TaskPath.sample_grasp_centre`, world frame), a pure function of time that every agent knows.
  Newton on the held object, m xddot_c = sum_i f_i - m g e_z, is met by the l shares when the
  normal forces cancel; on the paper's circles (in the y-z plane, radius R, rate omega) the
  inertial part is m R omega^2 / l, about 0.019 N a finger for the 0.1 kg box and 0.37 N for 2 kg.
  It needs no sensing and no talk between fingers, as weight_share does, and is weight_share
  when the path is at rest.

The control law adds it as a feedforward through the fingertip's Jacobian (:mod:`agents.law`).
Time t [s] is the scenario time.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from coop import models
from coop.errors import ConfigError
from coop.scenario.spec import TANGENTIAL_FORCES, Scenario
from coop.scenario.task_path import TaskPath

#: Gravity of the plant [m/s^2]: MuJoCo's default (0, 0, -9.81), which plant.scene keeps.
GRAVITY_M_S2 = 9.81


def smoothstep5(tau: np.ndarray) -> np.ndarray:
    """s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1], clamped outside (0 before, 1 after)."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau * tau * tau * (10.0 + tau * (-15.0 + tau * 6.0))


def _ramp(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """s((t - t0) / (t1 - t0)); a step at t0 if t1 <= t0."""
    if t1 > t0:
        return smoothstep5((t - t0) / (t1 - t0))
    return (t >= t0).astype(float)


def weight_blend(scenario: Scenario, t: ArrayLike) -> np.ndarray:
    """sigma(t) in [0, 1]: the weight blended in over the lift and out over the put-down."""
    t = np.asarray(t, dtype=float)
    P = scenario.path
    return _ramp(t, P.lift_start_s, P.lift_end_s) - _ramp(t, P.put_down_start_s, P.put_down_end_s)


def weight_share_N(scenario: Scenario) -> float:
    """m g / l [N]: one finger's share of the object's weight, l = the number of fingers
    (:attr:`Scenario.finger_count`: an agent's own part of the scenario keeps the run's l)."""
    return scenario.object.mass_kg * GRAVITY_M_S2 / scenario.finger_count


def _zero(scenario: Scenario, t: np.ndarray, path: TaskPath) -> np.ndarray:
    return np.zeros(t.shape + (3,))


def _weight_share(scenario: Scenario, t: np.ndarray, path: TaskPath) -> np.ndarray:
    out = np.zeros(t.shape + (3,))
    out[..., 2] = weight_share_N(scenario) * weight_blend(scenario, t)
    return out


def _dynamics_share(scenario: Scenario, t: np.ndarray, path: TaskPath) -> np.ndarray:
    flat = t.reshape(-1)
    _, _, xddot_c = path.sample_grasp_centre(flat)
    accel = xddot_c + np.array([0.0, 0.0, GRAVITY_M_S2])
    share = (scenario.object.mass_kg / scenario.finger_count) * weight_blend(scenario, flat)[:, None] * accel
    return share.reshape(t.shape + (3,))


#: force.tangential -> f_t(scenario, t, the finger's path) [N], world frame, shape t.shape + (3,).
#: A new value of the field is a new entry here and in TANGENTIAL_FORCES (the scenario's check).
_PROFILES = {"zero": _zero, "weight_share": _weight_share, "dynamics_share": _dynamics_share}
assert tuple(_PROFILES) == TANGENTIAL_FORCES


class TangentialForce:
    """f_t(t) [N], world frame, of robot ``robot_name`` of ``scenario`` (module docstring).
    ``path``: that robot's :class:`TaskPath` if the caller has built it (dynamics_share reads
    its grasp centre; without it one is built here).

    Attributes:
        kind: the scenario's force.tangential.
        active: False for "zero": the law then adds nothing, so its torques stay bit for bit
            those of the paper's law (11).
    """

    def __init__(self, scenario: Scenario, robot_name: str, path: TaskPath | None = None):
        scenario.robot(robot_name)  # every finger gets the same share today; checks the name
        if scenario.force_tangential not in _PROFILES:
            raise ConfigError(
                "force.tangential", scenario.force_tangential, f"use one of {', '.join(TANGENTIAL_FORCES)}"
            )
        self.scenario, self.robot_name = scenario, robot_name
        self.kind = scenario.force_tangential
        self.active = self.kind != "zero"
        self._profile = _PROFILES[self.kind]
        spec = scenario.robot(robot_name)
        # the grasp centre's path, for dynamics_share: the finger's own (``path``) if it has one
        self._path = (
            path or TaskPath(scenario, robot_name, models.fingertip_radius_m(spec.model))
            if self.kind == "dynamics_share"
            else None
        )

    def values(self, t: ArrayLike) -> np.ndarray:
        """f_t at every time of t [s]: shape t.shape + (3,) [N], world frame."""
        return self._profile(self.scenario, np.asarray(t, dtype=float), self._path)  # type: ignore[arg-type]

    def __call__(self, t: float) -> np.ndarray:
        """f_t(t) [N], shape (3,), world frame."""
        return self.values(np.array([float(t)]))[0]


def desired_force_world(
    scenario: Scenario, robot_name: str, t: ArrayLike, lambda_d_N: ArrayLike
) -> np.ndarray:
    """The desired force of robot ``robot_name`` on the object, f_d = lambda_d n + f_td [N], world
    frame, shape (len(t), 3): the desired pushing force lambda_d(t) (truth.npz's
    "R.force_desired") along the robot's push direction n, plus the desired tangential force
    f_td(t) of force.tangential (zero in the paper's law)."""
    n = np.asarray(scenario.robot(robot_name).push_direction_in_world, dtype=float)
    return np.asarray(lambda_d_N, dtype=float)[:, None] * n + TangentialForce(scenario, robot_name).values(t)

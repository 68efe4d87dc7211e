"""The scenario: every number of one experiment, read from a TOML file and checked.

Units are SI and carried in the field names (``_s``, ``_m``, ``_N``, ``_rad``...).
Positions and directions are in the WORLD frame (the paper's "palm frame": origin at the
base of the A465, x towards the other arm, z up) unless a name says ``in_base``.

Reading and checking a file is :mod:`coop.scenario.io` (re-exported here): every wrong value
raises :class:`coop.errors.ConfigError` naming the dotted field (e.g. ``robots[1].gains.K_R``)
and the fix, so the CLI prints one sentence.

Changing a value after loading (CLI flags ``--velocity``, ``--control-period``) goes
through :func:`with_overrides`, which re-validates; ``dataclasses.replace`` would work
on these frozen dataclasses too but skips every check, so do not use it for user input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coop import models
from coop.errors import ConfigError

VELOCITY_VARIANTS = ("observer", "difference", "oracle")
KNOWN_MODELS = tuple(models.available())  # one kinematic/dynamic model per file in coop/models
#: Object shape -> the keys of [object] it needs besides mass_kg, center_on_stand_m and friction.
OBJECT_SHAPES = {"box": ("half_size_m",), "prism": ("prism_vertices_xy_m", "half_height_m")}
FORCE_KINDS = {"ramp": ("slope_N_per_s",), "sine": ("amplitude_N", "rate_rad_s")}
#: ``force.tangential``: the desired tangential force of each finger (coop.scenario.tangential_force).
#: "zero": f_dy = f_dz = 0, the paper and the default; "weight_share": m g / l upward (world z)
#: while the object is lifted; "dynamics_share": m (g e_z + xddot_c) / l, its weight and the
#: inertia of its desired path, over the same window. The one list of allowed values; more may
#: come (a measured mass, a non-uniform share over the l fingers).
TANGENTIAL_FORCES = ("zero", "weight_share", "dynamics_share")
Vec3 = tuple[float, float, float]
#: One number per joint of the robot's model (n_i of them, coop.models.joint_count).
JointVec = tuple[float, ...]
#: A closed interval [low, high], low <= high, in the field's unit.
Range = tuple[float, float]
#: ``robots[i].controller_options``: a TOML table, handed as a dict to the controller's constructor.
ControllerOptions = dict[str, Any]
#: ``robots[i].controller`` of a robot whose file names none: the paper's controller-observer.
DEFAULT_CONTROLLER = "paper"


@dataclass(frozen=True)
class Sensing:
    encoder_counts_per_deg: float  # encoder quantisation [counts/deg]; 0 = ideal
    noise_std_rad: float  # white noise added to each joint reading [rad]
    seed: int  # seed of that noise


@dataclass(frozen=True)
class Difference:
    filter_cutoff_hz: float  # 0 = pure backward difference, else first-order low-pass [Hz]


@dataclass(frozen=True)
class Phase:
    name: str
    start_s: float  # lasts until the next phase starts (the last one until duration_s)
    constrained: bool  # True: the arm pushes on the object, control law (11) with force part


@dataclass(frozen=True)
class ForceSegment:
    """ramp: lambda = value_N + slope_N_per_s (t - start_s); sine: value_N +
    amplitude_N sin(rate_rad_s (t - start_s)) [N]; see coop.scenario.desired_force."""

    kind: str
    start_s: float
    end_s: float
    value_N: float
    slope_N_per_s: float = 0.0
    amplitude_N: float = 0.0
    rate_rad_s: float = 0.0


@dataclass(frozen=True)
class ObjectSpec:
    """The held object (see coop.scenario.object_geometry): ``shape = "box"`` with ``half_size_m``, or
    ``shape = "prism"`` (vertical axis) with ``prism_vertices_xy_m`` and ``half_height_m``."""

    mass_kg: float
    center_on_stand_m: Vec3  # object centre resting on the stand = grasp centre (world) [m]
    friction: Vec3  # sliding [-], torsional [m], rolling [m] (MuJoCo convention)
    half_size_m: Vec3 | None = None  # box: half extents along world x, y, z [m]
    shape: str = "box"  # one of OBJECT_SHAPES
    prism_vertices_xy_m: tuple[tuple[float, float], ...] = ()  # prism: convex polygon, counter-clockwise [m]
    half_height_m: float = 0.0  # prism: half its height along z [m]


@dataclass(frozen=True)
class PathSpec:
    """Times [s] and circle of the grasp-centre path; see coop.scenario.task_path."""

    approach_start_s: float
    lift_start_s: float
    lift_end_s: float
    circle_start_s: float
    circle_end_s: float
    put_down_start_s: float
    put_down_end_s: float
    return_end_s: float
    circle_radius_m: float
    circle_omega_rad_s: float
    circle_top_z_m: float
    #: Height [m] above its rest on the stand (object.center_on_stand_m) at which the put-down
    #: ends and the object is released: >= 0; optional, default 0 (the put-down ends at the
    #: rest position). See coop.task_path and paper.toml.
    put_down_clearance_m: float = 0.0


@dataclass(frozen=True)
class Gains:
    """Paper eqs. (5), (11), (13)-(14): Lambda_i = Lambda I [1/s], K_R = diag(K_R)
    [N m s/rad], k_d [1/s] observer gain, beta [1/s] constrained-position gain."""

    Lambda: float
    K_R: JointVec
    k_d: float
    beta: float


@dataclass(frozen=True)
class ModelError:
    """What the AGENT believes of its arm, relative to the plant's true model (the plant never
    reads this): every link's mass and rotational inertia about its centre of mass are
    mass_scale times the true ones (centres of mass unchanged, rotor armature unchanged), and
    the viscous friction D_i is damping_scale times the true one. Optional TOML table
    ``[robots.model_error]``; both default to 1.0 (an exact model). mass_scale > 0,
    damping_scale >= 0 [-]."""

    mass_scale: float = 1.0
    damping_scale: float = 1.0


@dataclass(frozen=True)
class Robustness:
    """The optional TOML table ``[robustness]``: the intervals ``coop study robustness`` draws
    each run's values from, uniformly and independently (coop.analysis.robustness). Every key
    is optional; the defaults are the ranges of the study's question: what the agents do not
    know exactly. Integers (encoder counts excepted, torque_delay_periods) are drawn among the
    whole numbers of the interval."""

    object_mass_kg: Range = (0.05, 0.5)  # the object's mass [kg]
    object_friction: Range = (0.7, 1.3)  # its sliding friction with the fingertips [-]
    model_mass_scale: Range = (0.9, 1.1)  # each agent's link masses, relative to the plant's [-]
    model_damping_scale: Range = (0.7, 1.3)  # each agent's viscous friction D, relative [-]
    encoder_counts_per_deg: Range = (100.0, 400.0)  # encoder quantization [counts/deg]
    noise_std_rad: Range = (0.0, 1e-4)  # white noise on every joint reading [rad]
    torque_delay_periods: Range = (0.0, 2.0)  # the torque path's delay [periods], whole numbers
    torque_loss_ratio: Range = (0.0, 0.05)  # the share of torques lost on the way [-]


@dataclass(frozen=True)
class RobotSpec:
    name: str
    model: str
    base_pos_in_world_m: Vec3
    base_yaw_deg: float  # rotation of the base about world z [deg]
    push_direction_in_world: Vec3  # unit normal of its contact face, into the object
    contact_offset_m: Vec3  # contact point minus grasp centre (world) [m]
    initial_tip_pos_in_world_m: Vec3
    ik_seed_rad: (
        JointVec  # starting joint guess for the inverse kinematics, and the posture of a redundant arm [rad]
    )
    gains: Gains
    model_error: ModelError = ModelError()  # the agent's model error; optional, default exact
    # Optional: the robot's controller (agents.controller_api), a built-in name ("paper", the
    # default), "package.module:Class" or "path/to/file.py:Class" (relative to the scenario
    # file's folder when read, absolute once loaded: coop.scenario.controller_choice).
    controller: str = DEFAULT_CONTROLLER
    # Optional: the table handed to that controller's constructor (empty if absent).
    controller_options: ControllerOptions = field(default_factory=dict)
    # Optional, default false: the robot has a wrist force sensor, whose reading the plant sends
    # to this robot's agent alone, in its StateMsg (bus_schema.StateMsg.wrist_force_N); false:
    # its agent gets joint positions only, as in the paper.
    force_sensor: bool = False

    @property
    def R_world_base(self) -> np.ndarray:
        """3x3 rotation base -> world about z: v_world = R_world_base @ v_base."""
        c, s = math.cos(math.radians(self.base_yaw_deg)), math.sin(math.radians(self.base_yaw_deg))
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Scenario:
    name: str
    duration_s: float
    control_period_s: float
    physics_substeps: int  # physics timestep = control_period_s / physics_substeps
    velocity: str  # one of VELOCITY_VARIANTS
    sensing: Sensing
    difference: Difference
    phases: tuple[Phase, ...]
    force_segments: tuple[ForceSegment, ...]  # the TOML [[force.segments]]
    object: ObjectSpec
    path: PathSpec
    robots: tuple[RobotSpec, ...]
    # Optional, default 0: the torque computed from the state of step n reaches the plant at
    # step n + torque_delay_periods (a deterministic bus delay, applied by the plant loop,
    # plant.torque_delay); before the first one arrives the plant holds the torque of step 0.
    # A whole number >= 0.
    torque_delay_periods: int = 0
    # Optional, default 0: each torque that reaches the plant is lost with this probability,
    # and the plant applies the robot's previous torque instead (plant.torque_delay; seeded by
    # sensing.seed, so lockstep runs stay bit-identical in process and over Zenoh). 0 <= x < 1.
    torque_loss_ratio: float = 0.0
    # Optional: the ranges of coop study robustness (Robustness's defaults if absent).
    robustness: Robustness = Robustness()
    # Optional, default "zero": the TOML ``force.tangential``, one of TANGENTIAL_FORCES.
    force_tangential: str = "zero"
    # The number l of fingers that hold the object; 0: len(robots). Never in a TOML file: an
    # agent's scenario holds its own robot only (agents.process.own_part), and keeps here
    # how many fingers share the object, as it keeps its own path.
    fingers: int = 0

    @property
    def finger_count(self) -> int:
        """l, the number of fingers holding the object."""
        return self.fingers or len(self.robots)

    @property
    def physics_timestep_s(self) -> float:
        return self.control_period_s / self.physics_substeps

    @property
    def n_steps(self) -> int:
        return round(self.duration_s / self.control_period_s)

    @property
    def robot_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.robots)

    def robot(self, name: str) -> RobotSpec:
        for r in self.robots:
            if r.name == name:
                return r
        raise ConfigError("robot", name, f"use one of {', '.join(self.robot_names)}")

    def phase_at(self, t: float) -> Phase:
        """The phase containing t [s]; t < 0 gives the first, t > duration the last."""
        return next((p for p in reversed(self.phases) if p.start_s <= t), self.phases[0])

    def constrained_at(self, t: float) -> bool:
        return self.phase_at(t).constrained

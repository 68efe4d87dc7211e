"""The MuJoCo world: every robot of the scenario, the held object and its stand.

The world frame is the paper's palm frame: at the base of the first robot (the a465), z up,
x pointing toward the other arm. Each robot's MJCF file is attached unchanged at its base pose,
under the prefix ``"<robot>/"``, so that the plant simulates exactly the file the agents load.

Contact design (why): the object must be held by two fingertips pushing with the desired force
alone, without slip. Fingertips collide with nothing but the object, through explicit contact
pairs with elliptic cones, torsional friction (condim 6) and a stiff, rubber-like normal
(solref). The arm links do not collide at all: the paper's task keeps them apart. The object
rests on a stand with a smooth top (:data:`STAND_FRICTION`), through one more explicit pair.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from coop import models
from coop.errors import ConfigError
from coop.scenario import object_geometry

#: Contact pair fingertip-object: solref = (time constant [s], damping ratio), and solimp.
#: The time constant is a few physics steps: stiffer than MuJoCo's 0.02 s default, which let a
#: held box creep down. See PARAMETERS.md for the measured penetration at 40 N.
FINGERTIP_SOLREF = (0.002, 1.0)
FINGERTIP_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
#: Elliptic cones with impratio 100 make friction 100 times stiffer than the normal, so a held
#: object does not creep (2 mm in 50 s at most is the requirement) without MuJoCo's noslip
#: pass. The noslip pass (20 iterations with impratio 10 before) cost 30 % of an in-process
#: step and slipped more with heavy boxes: 1.0 kg on `short`, 0.35 mm against 0.006 mm now
#: (BENCHMARKS.md, "The physics").
NOSLIP_ITERATIONS = 0
IMPRATIO = 100.0

STAND_HALF_SIZE_XY_M = (0.05, 0.03)
#: Friction of the stand-object contact (explicit pair, condim 3): sliding [-], torsional [m],
#: rolling [m]. A smooth top (polished metal or PTFE, mu ~ 0.1), not rubber: the two 3-joint
#: arms turn the box about the grasp axis during the circles (-4.47 deg after the paper's fifty,
#: the mean of the fingertips' spin holonomies, -0.059 and -0.118 deg per circle), so it lands
#: on one edge of the stand top and must turn back flat there. On a rubber top (mu = 1, the
#: object's) that edge is pinned: the box pivots about it, its centre must slide ~4 mm along the
#: fingertips against the grip's friction, and the grip snaps (paper, weight_share: largest
#: tangential force error over 65-90 s 5.2 N (a465) / 12.9 N (a255) at 74.2-74.5 s). With
#: mu = 0.1 the edge slides across the top while the grip turns the box flat: 1.2 / 1.0 N
#: (0.45 / 0.45 N with paper.toml's put_down_clearance_m); mu = 0.3: 1.6 / 0.8 N (without it;
#: mu = 0.2 with a 0.3 mm clearance: 0.52 / 0.54 N). The stand takes sideways force only at
#: the fingertips' first touch (the normal force differs from the rubber top's by up to 0.15 N
#: at 15.3 s, by 3e-5 N after 16 s) and at the landing, so the paper's figures move in their
#: sixth digit (force RMS 0.241614 -> 0.241615 N), not bit for bit.
STAND_FRICTION = (0.1, 0.005, 0.0001)
OBJECT_GEOM = "object"
#: Per robot, a contact sensor "<robot>/tip_force" of the net force its fingertip applies on the
#: object [N], world frame: MuJoCo sums the fingertip-object contacts in C inside the step, bit
#: for bit the sum of mj_contactForce over those contacts rotated to the world (the Python loop
#: over the contacts it replaces cost 10-26 µs a step, BENCHMARKS.md).
TIP_FORCE_SENSOR = "tip_force"
#: The contact sensor's intprm: data = force only (bit mjCONDATA_FORCE), reduce = "netforce" (3,
#: MuJoCo's XML name; the enum is not exposed), one slot.
_TIP_FORCE_INTPRM = [1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE), 3, 1]
OBJECT_MESH = "object_mesh"
STAND_GEOM = "stand"


@dataclass(frozen=True)
class SceneIndex:
    """Indices into the compiled model, resolved once so the hot loop does no name lookups.

    Attributes:
        robot_qpos: robot name -> qpos addresses of its joints.
        robot_dof: robot name -> dof addresses of its joints.
        robot_ctrl: robot name -> actuator indices.
        fingertip_geom: robot name -> geom id of its fingertip.
        tip_site: robot name -> site id of its fingertip centre.
        ft_force_adr: robot name -> sensordata address of its wrist force sensor (3 values).
        tip_force_adr: robot name -> sensordata address of its :data:`TIP_FORCE_SENSOR` (3 values).
        object_body: body id of the held object.
        object_geom: geom id of the held object.
        object_qpos: qpos address of the object's free joint (position xyz, then quat wxyz).
    """

    robot_qpos: dict[str, np.ndarray]
    robot_dof: dict[str, np.ndarray]
    robot_ctrl: dict[str, np.ndarray]
    fingertip_geom: dict[str, int]
    tip_site: dict[str, int]
    ft_force_adr: dict[str, int]
    tip_force_adr: dict[str, int]
    object_body: int
    object_geom: int
    object_qpos: int


def _yaw_quat(yaw_rad: float) -> list[float]:
    return [float(np.cos(yaw_rad / 2)), 0.0, 0.0, float(np.sin(yaw_rad / 2))]


def build_spec(scenario) -> mujoco.MjSpec:
    """Assemble the world as an MjSpec (not compiled), from the scenario's robots and object."""
    spec = mujoco.MjSpec()
    spec.modelname = f"coop_{scenario.name}"
    spec.option.timestep = scenario.physics_timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = IMPRATIO
    spec.option.noslip_iterations = NOSLIP_ITERATIONS

    world = spec.worldbody
    world.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2, 2, 0.01], rgba=[0.55, 0.6, 0.65, 1]
    )
    world.add_light(pos=[0.6, -1.0, 2.5], dir=[0, 0.4, -1])

    obj = scenario.object
    center = np.asarray(obj.center_on_stand_m, dtype=float)
    stand_top_z = center[2] - object_geometry.half_height_m(obj)
    world.add_geom(
        name=STAND_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[*STAND_HALF_SIZE_XY_M, stand_top_z / 2],
        pos=[center[0], center[1], stand_top_z / 2],
        rgba=[0.45, 0.35, 0.25, 1],
        friction=list(STAND_FRICTION),
    )

    body = world.add_body(name="object", pos=center.tolist())
    body.add_freejoint(name="object")
    look = dict(mass=obj.mass_kg, rgba=[0.2, 0.55, 0.85, 1], friction=list(obj.friction))
    if obj.shape == "box":
        body.add_geom(name=OBJECT_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(obj.half_size_m), **look)
    else:  # a convex mesh: MuJoCo collides with its convex hull, which is the prism itself
        spec.add_mesh(name=OBJECT_MESH, uservert=object_geometry.vertices(obj).ravel().tolist())
        body.add_geom(name=OBJECT_GEOM, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=OBJECT_MESH, **look)

    # Explicit, so the object's own (grip) friction does not win MuJoCo's max() mix of the two
    # geoms' frictions; it replaces the dynamic stand-object contact (same solref, solimp).
    mu_s, torsional_s, rolling_s = STAND_FRICTION
    spec.add_pair(
        name="stand/object",
        geomname1=STAND_GEOM,
        geomname2=OBJECT_GEOM,
        condim=3,
        friction=[mu_s, mu_s, torsional_s, rolling_s, rolling_s],
    )

    for robot in scenario.robots:
        child = mujoco.MjSpec.from_file(str(models.model_path(robot.model)))
        frame = world.add_frame(
            pos=list(robot.base_pos_in_world_m), quat=_yaw_quat(np.deg2rad(robot.base_yaw_deg))
        )
        tops = child.worldbody.bodies  # the arm's base, whatever its name (a465 "base", Panda "link0")
        if len(tops) != 1:
            raise ConfigError(
                f"model {robot.model!r}", len(tops), "its MJCF worldbody must hold one body, the arm's base"
            )
        frame.attach_body(tops[0], f"{robot.name}/", "")
        mu, torsional, rolling = obj.friction
        spec.add_pair(
            name=f"{robot.name}/grip",
            geomname1=f"{robot.name}/{models.FINGERTIP_GEOM}",
            geomname2=OBJECT_GEOM,
            condim=6,
            friction=[mu, mu, torsional, rolling, rolling],
            solref=list(FINGERTIP_SOLREF),
            solimp=list(FINGERTIP_SOLIMP),
        )
        spec.add_sensor(
            name=f"{robot.name}/{TIP_FORCE_SENSOR}",
            type=mujoco.mjtSensor.mjSENS_CONTACT,
            objtype=mujoco.mjtObj.mjOBJ_GEOM,
            objname=f"{robot.name}/{models.FINGERTIP_GEOM}",
            reftype=mujoco.mjtObj.mjOBJ_GEOM,
            refname=OBJECT_GEOM,
            intprm=_TIP_FORCE_INTPRM,
        )
    return spec


def index(model: mujoco.MjModel, robot_names: list[str]) -> SceneIndex:
    """Resolve the names of the compiled scene into indices (see :class:`SceneIndex`)."""
    qpos, dof, ctrl, tip_geom, tip_site, ft, tip_force = {}, {}, {}, {}, {}, {}, {}
    for name in robot_names:
        # The robot's joints, in file order, are those attached under its prefix.
        jids = [j for j in range(model.njnt) if model.joint(j).name.startswith(f"{name}/")]
        qpos[name] = np.array([model.jnt_qposadr[j] for j in jids])
        dof[name] = np.array([model.jnt_dofadr[j] for j in jids])
        by_joint = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
        ctrl[name] = np.array([by_joint[j] for j in jids])
        tip_geom[name] = model.geom(f"{name}/{models.FINGERTIP_GEOM}").id
        tip_site[name] = model.site(f"{name}/{models.TIP_SITE}").id
        ft[name] = int(model.sensor_adr[model.sensor(f"{name}/ft_force").id])
        tip_force[name] = int(model.sensor_adr[model.sensor(f"{name}/{TIP_FORCE_SENSOR}").id])
    obj_joint = model.joint("object").id
    return SceneIndex(
        qpos,
        dof,
        ctrl,
        tip_geom,
        tip_site,
        ft,
        tip_force,
        object_body=model.body("object").id,
        object_geom=model.geom(OBJECT_GEOM).id,
        object_qpos=int(model.jnt_qposadr[obj_joint]),
    )

"""The topics of a run's bag: ROS names, standard types, and each row's message from truth.npz.

One message a topic per exported row k (stamp t_k, world frame, SI units; truth.npz's arrays,
:mod:`coop.results.recording`), per robot R:

    /R/joint_states            sensor_msgs/msg/JointState       the plant's truth: name = the model's
                                                                joint names, position q [rad],
                                                                velocity qdot [rad/s], effort tau [N m]
    /R/agent/joint_states      sensor_msgs/msg/JointState       what the agent saw and estimated:
                                                                position q_measured, velocity qdot_est
                                                                (NaN where it had none), no effort
    /R/contact_force           geometry_msgs/msg/WrenchStamped  force_world, the force the fingertip
                                                                applies on the object [N] (torque 0)
    /R/contact_force_desired   geometry_msgs/msg/WrenchStamped  f_d = lambda_d n + f_td [N]
                                                                (coop.scenario.tangential_force)
    /R/tip                     geometry_msgs/msg/PointStamped   tip_pos, the fingertip centre [m]
    /R/tip_desired             geometry_msgs/msg/PointStamped   tip_pos_desired [m]
    /R/tip_error               geometry_msgs/msg/Vector3Stamped tip_pos - tip_pos_desired [m], the
                                                                tracking error (a plot cannot subtract
                                                                two topics)

and for the world:

    /object/pose               geometry_msgs/msg/PoseStamped    object.pos [m], object.quat
    /tf                        tf2_msgs/msg/TFMessage           world -> object, and world -> each
                                                                moving geom's frame (bag_scene)
    /phase                     std_msgs/msg/String              the scenario's phase, at the first row
                                                                and at every row where it changes
    /tf_static                 tf2_msgs/msg/TFMessage           once: world -> R/base, the fixed geoms
    /scene/markers             visualization_msgs/msg/MarkerArray  once: the geometry (bag_scene)

The last two are sent once, at the first row, with the QoS of a latched topic (transient local,
as ``robot_state_publisher`` offers ``/tf_static``), so that ``ros2 bag play`` hands them to a
subscriber that comes late. Frames: ``world`` (the scenario's world, z up), ``R/base``,
``object`` and ``geom/<geom>``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from coop import models
from coop.results.bag_scene import WORLD_FRAME, BagScene
from coop.scenario.tangential_force import desired_force_world

OBJECT_FRAME = "object"


@dataclass(frozen=True)
class Topic:
    """A topic of the bag: ``build(i, stamp)`` is the message of exported row i (stamp: its
    builtin_interfaces/msg/Time). ``latched``: sent once, transient local."""

    name: str
    msgtype: str
    build: Callable[[int, object], object]
    latched: bool = False


def base_frame(robot: str) -> str:
    return f"{robot}/base"


def _quat_xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.asarray(wxyz, dtype=float)[..., [1, 2, 3, 0]]


class TopicBuilder:
    """The messages of ``truth`` (truth.npz's arrays, cut to the exported rows) of ``scenario``.

    ``typestore``: a rosbags type store (its standard ROS 2 message classes).
    """

    def __init__(self, scenario, truth: dict[str, np.ndarray], scene: BagScene | None, typestore):
        self.scenario, self.truth, self.scene, self.typestore = scenario, truth, scene, typestore
        t = typestore.types
        self.Header, self.JointState = t["std_msgs/msg/Header"], t["sensor_msgs/msg/JointState"]
        self.Vector3, self.Point = t["geometry_msgs/msg/Vector3"], t["geometry_msgs/msg/Point"]
        self.Quat, self.Pose = t["geometry_msgs/msg/Quaternion"], t["geometry_msgs/msg/Pose"]
        self.Wrench, self.WrenchStamped = t["geometry_msgs/msg/Wrench"], t["geometry_msgs/msg/WrenchStamped"]
        self.PointStamped, self.PoseStamped = (
            t["geometry_msgs/msg/PointStamped"],
            t["geometry_msgs/msg/PoseStamped"],
        )
        self.Vector3Stamped, self.String = t["geometry_msgs/msg/Vector3Stamped"], t["std_msgs/msg/String"]
        self.Transform, self.TransformStamped = (
            t["geometry_msgs/msg/Transform"],
            t["geometry_msgs/msg/TransformStamped"],
        )
        self.TFMessage = t["tf2_msgs/msg/TFMessage"]
        self.zero = self.Vector3(x=0.0, y=0.0, z=0.0)
        self._topics: list[Topic] | None = None

    # --- one message of each kind ---
    # Each topic's builder fills one message object row after row: the write serializes it at
    # once, and setting its floats costs a tenth of building the nested messages anew.

    def header(self, stamp, frame_id: str = WORLD_FRAME):
        return self.Header(stamp=stamp, frame_id=frame_id)

    def _vectors(self, rows_xyz: np.ndarray, stamped, field: str) -> Callable[[int, object], object]:
        """Rows of an (N, 3) array as ``stamped`` messages (PointStamped, Vector3Stamped) in world."""
        values = np.asarray(rows_xyz, dtype=float).tolist()  # Python floats: the same float64 bits
        inner = (self.Point if field == "point" else self.Vector3)(x=0.0, y=0.0, z=0.0)
        msg = stamped(**{"header": self.header(None), field: inner})
        header = msg.header

        def build(i, stamp):
            header.stamp = stamp
            inner.x, inner.y, inner.z = values[i]
            return msg

        return build

    def _wrenches(self, force_N: np.ndarray) -> Callable[[int, object], object]:
        values = np.asarray(force_N, dtype=float).tolist()
        force = self.Vector3(x=0.0, y=0.0, z=0.0)
        msg = self.WrenchStamped(header=self.header(None), wrench=self.Wrench(force=force, torque=self.zero))
        header = msg.header

        def build(i, stamp):
            header.stamp = stamp
            force.x, force.y, force.z = values[i]
            return msg

        return build

    def _joint_states(self, names: list[str], position, velocity, effort) -> Callable[[int, object], object]:
        empty = np.zeros(0)
        msg = self.JointState(
            header=self.header(None, ""), name=names, position=empty, velocity=empty, effort=empty
        )
        header = msg.header

        def build(i, stamp):
            header.stamp = stamp
            msg.position, msg.velocity = position[i], velocity[i]
            if effort is not None:
                msg.effort = effort[i]
            return msg

        return build

    def transform(self, stamp, child: str, pos, quat_xyzw):
        (x, y, z), (qx, qy, qz, qw) = (float(v) for v in pos), (float(v) for v in quat_xyzw)
        return self.TransformStamped(
            header=self.header(stamp),
            child_frame_id=child,
            transform=self.Transform(
                translation=self.Vector3(x=x, y=y, z=z), rotation=self.Quat(x=qx, y=qy, z=qz, w=qw)
            ),
        )

    # --- the topics ---

    def row_topics(self) -> list[Topic]:
        """Every topic with one message a row, in the order each row writes them (made once:
        each topic's builder holds its message and its rows as Python floats)."""
        if self._topics is None:
            self._topics = self._row_topics()
        return self._topics

    def _row_topics(self) -> list[Topic]:
        sc, tr = self.scenario, self.truth
        topics = []
        for spec in sc.robots:
            R = spec.name
            names = list(models.joint_names(spec.model))
            fd = desired_force_world(sc, R, tr["t"], tr[f"{R}.force_desired"])
            topics += [
                Topic(
                    f"/{R}/joint_states",
                    "sensor_msgs/msg/JointState",
                    self._joint_states(names, tr[f"{R}.q"], tr[f"{R}.qdot"], tr[f"{R}.tau"]),
                ),
                Topic(
                    f"/{R}/agent/joint_states",
                    "sensor_msgs/msg/JointState",
                    self._joint_states(names, tr[f"{R}.q_measured"], tr[f"{R}.qdot_est"], None),
                ),
                Topic(
                    f"/{R}/contact_force",
                    "geometry_msgs/msg/WrenchStamped",
                    self._wrenches(tr[f"{R}.force_world"]),
                ),
                Topic(f"/{R}/contact_force_desired", "geometry_msgs/msg/WrenchStamped", self._wrenches(fd)),
                Topic(
                    f"/{R}/tip",
                    "geometry_msgs/msg/PointStamped",
                    self._vectors(tr[f"{R}.tip_pos"], self.PointStamped, "point"),
                ),
                Topic(
                    f"/{R}/tip_desired",
                    "geometry_msgs/msg/PointStamped",
                    self._vectors(tr[f"{R}.tip_pos_desired"], self.PointStamped, "point"),
                ),
                Topic(
                    f"/{R}/tip_error",
                    "geometry_msgs/msg/Vector3Stamped",
                    self._vectors(
                        tr[f"{R}.tip_pos"] - tr[f"{R}.tip_pos_desired"], self.Vector3Stamped, "vector"
                    ),
                ),
            ]
        topics += [
            Topic("/object/pose", "geometry_msgs/msg/PoseStamped", self._object_pose()),
            Topic("/tf", "tf2_msgs/msg/TFMessage", self._tf()),
        ]
        return topics

    def _object_pose(self) -> Callable[[int, object], object]:
        pos = self.truth["object.pos"].tolist()
        quat = _quat_xyzw(self.truth["object.quat"]).tolist()
        p, q = self.Point(x=0.0, y=0.0, z=0.0), self.Quat(x=0.0, y=0.0, z=0.0, w=1.0)
        msg = self.PoseStamped(header=self.header(None), pose=self.Pose(position=p, orientation=q))
        header = msg.header

        def build(i, stamp):
            header.stamp = stamp
            p.x, p.y, p.z = pos[i]
            q.x, q.y, q.z, q.w = quat[i]
            return msg

        return build

    def _tf(self) -> Callable[[int, object], object]:
        """world -> object, then world -> each moving geom frame of the scene."""
        frames = [OBJECT_FRAME]
        pos = [self.truth["object.pos"].tolist()]
        quat = [_quat_xyzw(self.truth["object.quat"]).tolist()]
        if self.scene is not None:
            frames += self.scene.moving_frames
            pos += [p.tolist() for p in self.scene.moving_pos_m]
            quat += [q.tolist() for q in self.scene.moving_quat_xyzw]
        header = self.header(None)  # one header for every transform of the row: world, its stamp
        transforms = [self.transform(None, child, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)) for child in frames]
        for ts in transforms:
            ts.header = header
        columns = [
            (ts.transform.translation, ts.transform.rotation, p, q) for ts, p, q in zip(transforms, pos, quat)
        ]
        msg = self.TFMessage(transforms=transforms)

        def build(i, stamp):
            header.stamp = stamp
            for v, r, p, q in columns:
                v.x, v.y, v.z = p[i]
                r.x, r.y, r.z, r.w = q[i]
            return msg

        return build

    def tf_static(self, stamp):
        """world -> each robot's base (the scenario's base pose: position, yaw about z), and
        world -> each fixed geom's frame."""
        out = []
        for spec in self.scenario.robots:
            half = math.radians(spec.base_yaw_deg) / 2
            out.append(
                self.transform(
                    stamp,
                    base_frame(spec.name),
                    spec.base_pos_in_world_m,
                    (0.0, 0.0, math.sin(half), math.cos(half)),
                )
            )
        if self.scene is not None:
            for frame, (p, q) in self.scene.static_frames.items():
                out.append(self.transform(stamp, frame, p, q))
        return self.TFMessage(transforms=out)

    def phase_changes(self) -> list[tuple[int, str]]:
        """(exported row, phase name) at the first row and wherever the phase changes:
        Scenario.phase_at(t), the last phase started at or before t."""
        phases = self.scenario.phases
        starts = np.array([p.start_s for p in phases])
        which = np.clip(np.searchsorted(starts, self.truth["t"], side="right") - 1, 0, len(phases) - 1)
        rows = np.flatnonzero(np.diff(which, prepend=-1))
        return [(int(i), phases[which[i]].name) for i in rows]

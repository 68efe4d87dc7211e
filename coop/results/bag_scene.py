"""The 3-D scene of a bag: shapes drawn in frames, the frames' poses, and ROS markers of them.

A :class:`BagScene` is what a bag needs to draw the arms and the object without a URDF: one
:class:`Shape` per geom, each drawn in a frame of its own (``geom/<geom>``, e.g.
``geom/a465/forearm_geom``), the poses world -> frame of the frames that never move
(``/tf_static``) and of those that do, one per exported row (``/tf``). Who builds it knows the
compiled MuJoCo model (:mod:`coop.analysis.export`, from :class:`dashboards.scene3d.SceneGeometry`'s
poses); this module knows only ROS: :func:`markers` turns the shapes into one
``visualization_msgs/msg/MarkerArray``, every marker ``frame_locked`` to its geom's frame, so
that a viewer moves it with ``/tf`` and the array is sent once.

Shapes keep MuJoCo's conventions (frame: the geom's; metres): a box's ``size_m`` is its half
sizes, a sphere's ``(radius,)``, a cylinder's or a capsule's ``(radius, half length)`` along
the frame's z axis, a mesh's triangles ``(T, 3, 3)`` in the geom frame. ROS markers have no
capsule: a capsule is a cylinder and its two end spheres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: The frame of every pose in the bag: the scenario's world (the paper's palm frame, z up).
WORLD_FRAME = "world"
#: Prefix of the frame a geom is drawn in.
GEOM_FRAME_PREFIX = "geom/"


def geom_frame(geom_name: str) -> str:
    """The tf frame of geom ``geom_name`` (MuJoCo's name, e.g. ``a465/forearm_geom``)."""
    return GEOM_FRAME_PREFIX + geom_name


@dataclass(frozen=True)
class Shape:
    """One geom, drawn in frame ``frame_id`` (see the module docstring for ``size_m``)."""

    frame_id: str
    kind: str  # "box", "sphere", "cylinder", "capsule" or "mesh"
    size_m: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    center_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the shape's centre in its frame
    triangles_m: np.ndarray | None = None  # mesh: (T, 3, 3)


@dataclass(frozen=True)
class BagScene:
    """Shapes and the poses of their frames (world -> frame; quaternions (x, y, z, w), ROS's order).

    Attributes:
        shapes: every geom drawn.
        static_frames: frame -> (position [m] (3,), quaternion (4,)) of the frames that never move.
        moving_frames: the frames that move, in the order of the pose arrays' first axis.
        moving_pos_m: (G, N, 3) positions, one row per exported row of the run.
        moving_quat_xyzw: (G, N, 4) unit quaternions.
    """

    shapes: list[Shape]
    static_frames: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    moving_frames: list[str] = field(default_factory=list)
    moving_pos_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    moving_quat_xyzw: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 4)))


def _parts(shape: Shape) -> list[tuple[str, tuple[float, float, float], tuple[float, float, float]]]:
    """(Marker type name, centre in the frame [m], scale [m]) of each marker drawing ``shape``.
    A ROS marker's scale is its full extent: diameters and lengths, not radii or half sizes."""
    s = shape.size_m
    c = shape.center_m
    if shape.kind == "box":
        return [("CUBE", c, (2 * s[0], 2 * s[1], 2 * s[2]))]
    if shape.kind == "sphere":
        return [("SPHERE", c, (2 * s[0],) * 3)]
    if shape.kind == "cylinder":
        return [("CYLINDER", c, (2 * s[0], 2 * s[0], 2 * s[1]))]
    if shape.kind == "capsule":
        r, h = s[0], s[1]
        ends = [(c[0], c[1], c[2] + z) for z in (-h, h)]
        return [("CYLINDER", c, (2 * r, 2 * r, 2 * h))] + [("SPHERE", e, (2 * r,) * 3) for e in ends]
    if shape.kind == "mesh":
        return [("TRIANGLE_LIST", c, (1.0, 1.0, 1.0))]
    raise ValueError(f"no marker for a shape of kind {shape.kind!r}")


def markers(scene: BagScene, typestore, stamp) -> object:
    """The scene's ``visualization_msgs/msg/MarkerArray`` at ``stamp`` (a builtin_interfaces Time):
    namespace = the shape's frame, lifetime 0 (forever), frame_locked."""
    t = typestore.types
    Marker, Header = t["visualization_msgs/msg/Marker"], t["std_msgs/msg/Header"]
    Pose, Point, Quat = (
        t["geometry_msgs/msg/Pose"],
        t["geometry_msgs/msg/Point"],
        t["geometry_msgs/msg/Quaternion"],
    )
    Vector3, Color = t["geometry_msgs/msg/Vector3"], t["std_msgs/msg/ColorRGBA"]
    Duration, Image = t["builtin_interfaces/msg/Duration"], t["sensor_msgs/msg/CompressedImage"]
    MeshFile = t["visualization_msgs/msg/MeshFile"]
    out = []
    for shape in scene.shapes:
        r, g, b, a = (float(v) for v in shape.rgba)
        for i, (kind, center, scale) in enumerate(_parts(shape)):
            points = []
            if kind == "TRIANGLE_LIST" and shape.triangles_m is not None:
                points = [Point(x=x, y=y, z=z) for x, y, z in shape.triangles_m.reshape(-1, 3).tolist()]
            header = Header(stamp=stamp, frame_id=shape.frame_id)
            out.append(
                Marker(
                    header=header,
                    ns=shape.frame_id,
                    id=i,
                    type=getattr(Marker, kind),
                    action=Marker.ADD,
                    pose=Pose(
                        position=Point(x=float(center[0]), y=float(center[1]), z=float(center[2])),
                        orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0),
                    ),
                    scale=Vector3(x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
                    color=Color(r=r, g=g, b=b, a=a),
                    lifetime=Duration(sec=0, nanosec=0),
                    frame_locked=True,
                    points=points,
                    colors=[],
                    texture_resource="",
                    texture=Image(header=header, format="", data=np.zeros(0, np.uint8)),
                    uv_coordinates=[],
                    text="",
                    mesh_resource="",
                    mesh_file=MeshFile(filename="", data=np.zeros(0, np.uint8)),
                    mesh_use_embedded_materials=False,
                )
            )
    return t["visualization_msgs/msg/MarkerArray"](markers=out)

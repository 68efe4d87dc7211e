"""``coop export RUN_DIR``: a run as a rosbag2 bag (MCAP), with the arms drawn from MuJoCo's model.

    coop export RUN_DIR [--out PATH] [--every N] [--force]
    coop run --rosbag ...            (the same, at the end of the run)
    coop study NAME --keep-rosbag    (a bag in every run's folder)

:func:`coop.results.rosbag.export_bag` writes the bag; this module adds its 3-D scene
(:class:`coop.results.bag_scene.BagScene`): every geom of the compiled MuJoCo world of the
run's scenario, each drawn in its own frame ``geom/<geom>``, the frames' poses those the
dashboard computes (:meth:`dashboards.scene3d.SceneGeometry.poses`: MuJoCo's kinematics of the
recorded q and object pose, geom frame -> world), one per exported row.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coop.results.bag_scene import BagScene, Shape, geom_frame
from coop.results.rosbag import BagSummary, export_bag

#: MuJoCo geom type -> Shape.kind (the plane is drawn as the dashboard's thin floor box).
_KINDS = {"BOX": "box", "SPHERE": "sphere", "CYLINDER": "cylinder", "CAPSULE": "capsule", "MESH": "mesh"}


def _shape(geometry, g: int, name: str) -> Shape | None:
    import mujoco

    from dashboards.scene3d import FLOOR_HALF_M

    m = geometry.model
    kind = mujoco.mjtGeom(m.geom_type[g]).name.removeprefix("mjGEOM_")
    rgba = tuple(float(c) for c in m.geom_rgba[g])
    frame = geom_frame(name)
    if kind == "PLANE":  # infinite in MuJoCo: the dashboard's floor
        return Shape(frame, "box", FLOOR_HALF_M, rgba, center_m=(0.3, 0.0, -FLOOR_HALF_M[2]))  # type: ignore[arg-type]
    if kind not in _KINDS:
        return None
    if kind == "MESH":  # vertices in the geom frame, as MuJoCo compiled them
        mesh = m.geom_dataid[g]
        v0, f0, nf = m.mesh_vertadr[mesh], m.mesh_faceadr[mesh], m.mesh_facenum[mesh]
        triangles = m.mesh_vert[v0 + m.mesh_face[f0 : f0 + nf]].astype(float)  # (T, 3, 3)
        return Shape(frame, "mesh", (), rgba, triangles_m=triangles)  # type: ignore[arg-type]
    return Shape(frame, _KINDS[kind], tuple(float(v) for v in m.geom_size[g]), rgba)  # type: ignore[arg-type]


def mujoco_scene(scenario, truth: dict[str, np.ndarray]) -> BagScene:
    """The scene of ``scenario`` with the moving geoms' poses at every row of ``truth``."""
    from dashboards.scene3d import SceneGeometry, geom_quaternions_xyzw

    geometry = SceneGeometry(scenario)
    names = {g: path.removeprefix("world/geoms/") for g, path in geometry.static_geoms + geometry.geoms}
    shapes = [s for g, name in names.items() if (s := _shape(geometry, g, name)) is not None]
    drawn = {s.frame_id for s in shapes}
    d, m = geometry.data, geometry.model
    static = {}
    for g, _ in geometry.static_geoms:
        frame = geom_frame(names[g])
        if frame in drawn:  # poses after mj_kinematics at the initial configuration
            quat = geom_quaternions_xyzw(d.xquat[m.geom_bodyid[g]], m.geom_quat[g])
            static[frame] = (d.geom_xpos[g].copy(), quat)
    q = {r: truth[f"{r}.q"] for r in scenario.robot_names}
    pos, quat = geometry.poses(q, truth["object.pos"], truth["object.quat"])
    keep = [i for i, (g, _) in enumerate(geometry.geoms) if geom_frame(names[g]) in drawn]
    return BagScene(
        shapes=shapes,
        static_frames=static,
        moving_frames=[geom_frame(names[geometry.geoms[i][0]]) for i in keep],
        moving_pos_m=pos[keep],
        moving_quat_xyzw=quat[keep],
    )


def export_run(
    run_dir: Path, out: Path | None = None, every: int = 1, force: bool = False, workers: int | None = None
) -> BagSummary:
    """The bag of ``run_dir`` with its MuJoCo scene (coop.results.rosbag.export_bag)."""
    return export_bag(Path(run_dir), out, every=every, force=force, scene=mujoco_scene, workers=workers)

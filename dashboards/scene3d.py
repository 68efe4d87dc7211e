"""The 3D scene of a run for Rerun, drawn from MuJoCo's compiled model (Rerun has no MJCF importer).

Entities (world frame = the scenario's palm frame, z up, metres):

    world/geoms/<geom>       one shape per geom (static), moved by a Transform3D per sample;
                             geom names keep MuJoCo's ``"<robot>/"`` prefix, e.g. ``a465/forearm_geom``
    world/path/<robot>       the desired fingertip-centre path over the whole scenario (static)

Each geom's shape is logged once, in the geom's own frame; its pose (MuJoCo's geom_xpos, and
as a quaternion its body's xquat times its geom_quat) is sent per sample with
:meth:`SceneGeometry.send_poses`. MuJoCo conventions:
a capsule or cylinder is centred on its frame with its axis along z, ``size[1]`` its half
length; a box's ``size`` is its half sizes; a sphere's ``size[0]`` its radius; a mesh's vertices
(``mesh_vert``) are in the geom's frame, re-centred by the compiler.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np
import rerun as rr

from coop import models
from coop.scenario.task_path import TaskPath
from dashboards import columns
from plant.scene import build_spec, index

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: Half size of the floor drawn as a thin box [m] (MuJoCo's plane is infinite).
FLOOR_HALF_M = (0.6, 0.5, 0.001)


def _rgba(rgba) -> list[int]:
    return [int(round(255 * float(c))) for c in rgba]


def geom_quaternions_xyzw(body_wxyz: np.ndarray, geom_wxyz: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w), w >= 0, of geom frames -> world: the Hamilton product
    q_body q_geom of each body's world orientation (MuJoCo's xquat, (..., 4), w first) and the
    geom's orientation in its body (geom_quat, broadcast against it): what mj_kinematics turns
    into geom_xmat, without a matrix to convert back."""
    w1, x1, y1, z1 = np.moveaxis(body_wxyz, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(geom_wxyz, -1, 0)
    q = np.stack(
        [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        ],
        axis=-1,
    )
    q *= np.where(q[..., 3:4] < 0, -1.0, 1.0)  # one sign for all: w >= 0
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


class SceneGeometry:
    """The compiled MuJoCo world of ``scenario`` and forward kinematics of its geoms.

    Attributes:
        model, data: the compiled MjModel and a scratch MjData.
        geoms: (geom id, entity path) of every drawn geom.
        robot_qpos: robot name -> qpos addresses of its joints.
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.model = build_spec(scenario).compile()
        self.data = mujoco.MjData(self.model)
        idx = index(self.model, list(scenario.robot_names))
        self.robot_qpos = idx.robot_qpos
        self.object_qpos = idx.object_qpos
        self.geoms: list[tuple[int, str]] = []
        # Welded to the world (no joint between their body and it, as the arms' bases): they
        # never move, so their pose is logged once, not in every flush (2 calls fewer of 13).
        self.static_geoms: list[tuple[int, str]] = []
        for g in range(self.model.ngeom):
            name = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
            path = f"world/geoms/{name}"
            welded = self.model.body_weldid[self.model.geom_bodyid[g]] == 0
            (self.static_geoms if welded else self.geoms).append((g, path))
        mujoco.mj_kinematics(self.model, self.data)  # initial pose, for the static geoms

    def shape(self, g: int):
        """The Rerun archetype of geom ``g`` in its own frame."""
        m = self.model
        size, color = m.geom_size[g], _rgba(m.geom_rgba[g])
        kind = m.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_BOX:
            return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid")
        if kind == mujoco.mjtGeom.mjGEOM_PLANE:
            return rr.Boxes3D(
                half_sizes=[FLOOR_HALF_M],
                centers=[[0.3, 0.0, -FLOOR_HALF_M[2]]],
                colors=[color],
                fill_mode="solid",
            )
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:  # Rerun's capsule runs from z = 0 to z = length
            return rr.Capsules3D(
                lengths=[2 * size[1]], radii=[size[0]], translations=[[0.0, 0.0, -size[1]]], colors=[color]
            )
        if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:  # centred, along z, as in MuJoCo
            return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid")
        if kind == mujoco.mjtGeom.mjGEOM_MESH:  # vertices in the geom frame, as MuJoCo compiled them
            mesh = m.geom_dataid[g]
            v0, nv = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
            f0, nf = m.mesh_faceadr[mesh], m.mesh_facenum[mesh]
            return rr.Mesh3D(
                vertex_positions=m.mesh_vert[v0 : v0 + nv],
                triangle_indices=m.mesh_face[f0 : f0 + nf],
                albedo_factor=color,
            )
        return rr.Points3D([[0.0, 0.0, 0.0]], radii=[0.01], colors=[color])  # anything else: a dot

    def log_static(self, rec, path_step_s: float = 0.01) -> None:
        """Shapes of every geom, the fixed geoms' poses, and each robot's desired path."""
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for g, path in self.static_geoms + self.geoms:
            rec.log(path, self.shape(g), static=True)
        for g, path in self.static_geoms:
            rec.log(
                path,
                rr.Transform3D(
                    translation=self.data.geom_xpos[g], mat3x3=self.data.geom_xmat[g].reshape(3, 3)
                ),
                static=True,
            )
        t = np.arange(0.0, self.scenario.duration_s + path_step_s / 2, path_step_s)
        for spec in self.scenario.robots:
            tp = TaskPath(self.scenario, spec.name, models.fingertip_radius_m(spec.model))
            rec.log(
                f"world/path/{spec.name}",
                rr.LineStrips3D([tp.sample(t)[0]], radii=[0.0008], colors=[[40, 200, 90]]),
                static=True,
            )

    def poses(
        self, q: dict[str, np.ndarray], object_pos: np.ndarray, object_quat: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """World poses of the moving geoms for N samples.

        Args:
            q: robot name -> joint positions, (N, n) [rad].
            object_pos: (N, 3) [m]; object_quat: (N, 4), (w, x, y, z), object -> world.

        Returns:
            positions (G, N, 3) [m] and unit quaternions (G, N, 4) in Rerun's order
            (x, y, z, w), geom frame -> world, in the order of :attr:`geoms`. A quaternion,
            not MuJoCo's matrix: Rerun builds a Transform3D column of quaternions in about
            70 % of the time of one of matrices (BENCHMARKS.md), and one goes out a flush per
            moving geom (11 for two arms and the object).
        """
        N = len(object_pos)
        ids = [g for g, _ in self.geoms]
        m, d, a = self.model, self.data, self.object_qpos
        # Every configuration written at once, and the poses copied as two slices per step:
        # numpy's per-call overhead, not MuJoCo's kinematics, was most of the loop (three
        # calls a step instead of seven: BENCHMARKS.md).
        qpos = np.tile(d.qpos, (N, 1))
        for r, adr in self.robot_qpos.items():
            qpos[:, adr] = q[r]
        qpos[:, a : a + 3] = object_pos
        qpos[:, a + 3 : a + 7] = object_quat
        span = slice(min(ids), max(ids) + 1)  # slices are views: a list of ids would copy
        bodies = m.geom_bodyid[ids]
        body_span = slice(int(bodies.min()), int(bodies.max()) + 1)
        geom_xpos, xquat = d.geom_xpos[span], d.xquat[body_span]
        xpos, body_quat = np.empty((N, *geom_xpos.shape)), np.empty((N, *xquat.shape))
        for k in range(N):  # MuJoCo's kinematics, one configuration at a time
            d.qpos[:] = qpos[k]
            mujoco.mj_kinematics(m, d)
            xpos[k] = geom_xpos
            body_quat[k] = xquat
        pos = np.ascontiguousarray(xpos[:, [g - span.start for g in ids]].transpose(1, 0, 2))
        # every geom's quaternion at once, from its body's: 90 000 x 11 of them for every step
        # of the paper, where mju_mat2Quat one call at a time took most of 7 s
        body_of_geom = body_quat[:, bodies - body_span.start].transpose(1, 0, 2)  # (G, N, 4)
        return pos, geom_quaternions_xyzw(body_of_geom, m.geom_quat[ids][:, None, :])

    def send_poses(
        self, rec, t: np.ndarray, q: dict, object_pos: np.ndarray, object_quat: np.ndarray
    ) -> None:
        """Send the moving geoms' poses at sim times ``t`` [s] as one column per geom."""
        if len(t) == 0:
            return
        pos, quat = self.poses(q, object_pos, object_quat)
        index = [columns.TimeIndex(t)]
        for i, (_, path) in enumerate(self.geoms):  # as Arrow: dashboards.columns
            rec.send_columns(path, indexes=index, columns=columns.transforms(pos[i], quat[i]))

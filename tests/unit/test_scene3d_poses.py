"""The geom poses the dashboard sends (dashboards/scene3d.py, SceneGeometry.poses): positions
and quaternions in Rerun's (x, y, z, w) order, checked against MuJoCo's own forward kinematics
of the same configurations in a fresh MjData; the geoms it places once (the floor, the stand,
the arms' bases) stay where they were placed, whatever the configuration.

The quaternion (each geom's body's xquat times its geom_quat) is turned back into a matrix here
with the closed form of a unit quaternion and compared with MuJoCo's geom_xmat; tolerance 1e-12
(rounding of unit vectors; over the paper's 90 000 steps they differ from the quaternions of
the matrices by 3.3e-16 at most, BENCHMARKS.md).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from coop.scenario import load_scenario
from coop.scenarios import resolve_scenario_path
from dashboards.scene3d import SceneGeometry


def matrix_of_xyzw(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of the unit quaternion (x, y, z, w)."""
    x, y, z, w = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.mark.parametrize("name", ["short", "panda"])  # 3-joint arms, 7-joint arms
def test_poses_are_mujocos_geom_frames_as_xyzw_quaternions(name):
    scenario = load_scenario(resolve_scenario_path(name))
    geometry = SceneGeometry(scenario)
    rng = np.random.default_rng(7)
    N = 5
    q = {r: rng.uniform(-1.0, 1.0, size=(N, len(a))) for r, a in geometry.robot_qpos.items()}
    object_pos = rng.uniform(0.3, 0.7, size=(N, 3))
    object_quat = rng.normal(size=(N, 4))
    object_quat /= np.linalg.norm(object_quat, axis=1, keepdims=True)
    pos, quat = geometry.poses(q, object_pos, object_quat)
    G = len(geometry.geoms)
    assert pos.shape == (G, N, 3) and quat.shape == (G, N, 4)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=2), 1.0, atol=1e-12)
    assert (quat[..., 3] >= 0).all()  # one sign of the two a rotation has: w >= 0

    m = geometry.model
    d = mujoco.MjData(m)
    a = geometry.object_qpos
    for k in range(N):
        for r, adr in geometry.robot_qpos.items():
            d.qpos[adr] = q[r][k]
        d.qpos[a : a + 3], d.qpos[a + 3 : a + 7] = object_pos[k], object_quat[k]
        mujoco.mj_kinematics(m, d)
        for g, path in geometry.static_geoms:  # logged once: they must not move
            np.testing.assert_array_equal(d.geom_xpos[g], geometry.data.geom_xpos[g], err_msg=path)
            np.testing.assert_array_equal(d.geom_xmat[g], geometry.data.geom_xmat[g], err_msg=path)
        for i, (g, path) in enumerate(geometry.geoms):
            np.testing.assert_allclose(pos[i, k], d.geom_xpos[g], atol=1e-12, err_msg=path)
            np.testing.assert_allclose(
                matrix_of_xyzw(quat[i, k]), d.geom_xmat[g].reshape(3, 3), atol=1e-12, err_msg=path
            )

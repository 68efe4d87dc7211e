"""plant.scene.build_spec's object and light, read back from the compiled MuJoCo model: the
object's friction is the scenario's (the grasp holds by it; MuJoCo's default would also hold in
the bundled runs, so nothing else sees it dropped), its colour, and the one light (position and
direction, normalised by MuJoCo). The mutation run of 2026-12-24 found these unread
(docs/mutation.md)."""

from __future__ import annotations

import dataclasses

import numpy as np
from test_metrics import SHORT

from plant import scene


def test_the_objects_friction_and_colour_are_the_scenes():
    friction = (0.7, 0.01, 0.0002)  # not MuJoCo's default (1, 0.005, 0.0001)
    sc = dataclasses.replace(SHORT, object=dataclasses.replace(SHORT.object, friction=friction))
    geom = scene.build_spec(sc).compile().geom(scene.OBJECT_GEOM)
    np.testing.assert_allclose(geom.friction, friction, rtol=1e-12)
    np.testing.assert_allclose(geom.rgba, [0.2, 0.55, 0.85, 1.0], rtol=1e-6)  # float32 in MuJoCo


def test_the_light_shines_down_from_above_the_front_left():
    model = scene.build_spec(SHORT).compile()
    assert model.nlight == 1
    np.testing.assert_allclose(model.light_pos[0], [0.6, -1.0, 2.5], rtol=1e-12)
    direction = np.array([0.0, 0.4, -1.0])
    np.testing.assert_allclose(model.light_dir[0], direction / np.linalg.norm(direction), rtol=1e-12)


def test_each_fingertip_force_sensor_counts_only_contacts_with_the_object():
    """The contact sensor's second match is the object's geom, by type and name (without the
    type the compiled sensor has reftype 0, "unknown"). The bundled runs' fingertips touch
    nothing else, so the truth alone cannot tell."""
    import mujoco

    model = scene.build_spec(SHORT).compile()
    for robot in SHORT.robot_names:
        sensor = model.sensor(f"{robot}/tip_force")
        assert sensor.type[0] == mujoco.mjtSensor.mjSENS_CONTACT
        assert sensor.objtype[0] == mujoco.mjtObj.mjOBJ_GEOM
        assert sensor.objid[0] == model.geom(f"{robot}/fingertip").id
        assert sensor.reftype[0] == mujoco.mjtObj.mjOBJ_GEOM
        assert sensor.refid[0] == model.geom(scene.OBJECT_GEOM).id

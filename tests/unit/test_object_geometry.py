"""coop/scenario/object_geometry.py: the object's faces against closed forms, and the contact check.

Identities (tolerance 1e-12 unless stated): every vertex satisfies every face inequality
m_j . v <= d_j and lies on exactly 3 faces (box and triangular prism: each vertex is a corner
of 3 faces); the inward normals of an equilateral triangle's sides sum to zero; each side's
offset is the inradius. The compiled MuJoCo prism has the mass (1e-9 relative) and inertia
(1e-6 relative: the vertices are written to 7 digits) of the closed form: an equilateral
triangular prism of side a and height H has
I_zz = m a^2 / 12 and I_xx = I_yy = m (a^2 / 24 + H^2 / 12) about its centroid.
"""

from __future__ import annotations

import numpy as np
import pytest

from coop.errors import ConfigError
from coop.scenario import load_scenario, scenario_from_dict, scenario_to_dict, with_overrides
from coop.scenario import object_geometry as og
from coop.scenarios import bundled

PAPER = load_scenario(bundled("paper"))
THREE = load_scenario(bundled("three"))


@pytest.mark.parametrize("scenario", [PAPER, THREE], ids=["box", "prism"])
def test_vertices_lie_inside_and_on_three_faces(scenario):
    obj = scenario.object
    normals, offsets = og.face_planes(obj)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    gap = og.vertices(obj) @ normals.T - offsets  # (V, F), <= 0 inside
    assert gap.max() <= 1e-12
    assert np.all((np.abs(gap) <= 1e-12).sum(axis=1) == 3)


def test_equilateral_prism_normals_balance_and_offsets_are_the_inradius():
    normals, offsets = og.face_planes(THREE.object)
    side = normals[:3]
    assert np.allclose(side.sum(axis=0), 0.0, atol=1e-6)  # vertices are written to 7 digits
    assert np.allclose(offsets[:3], 0.1496, atol=1e-6)
    pushes = np.array([r.push_direction_in_world for r in THREE.robots])
    assert np.allclose(pushes.sum(axis=0), 0.0, atol=1e-6)  # equal lambda_d balance


@pytest.mark.parametrize("scenario", [PAPER, THREE], ids=["box", "prism"])
def test_every_robot_touches_a_distinct_face(scenario):
    faces = [
        og.contact_face(scenario.object, r.contact_offset_m, r.push_direction_in_world)
        for r in scenario.robots
    ]
    assert None not in faces and len(set(faces)) == len(faces)


def test_contact_check_rejects_points_off_the_face_and_wrong_normals():
    obj = PAPER.object
    assert og.contact_face(obj, [-0.1496, 0.0, 0.0], [1.0, 0.0, 0.0]) == 3  # the -x face
    assert og.contact_face(obj, [-0.1486, 0.0, 0.0], [1.0, 0.0, 0.0]) is None  # 1 mm inside
    assert og.contact_face(obj, [-0.1496, 0.05, 0.0], [1.0, 0.0, 0.0]) is None  # beyond y = 0.04
    assert og.contact_face(obj, [-0.1496, 0.0, 0.0], [-1.0, 0.0, 0.0]) is None  # pulls outward


def test_mesh_triangles_face_outward():
    obj = THREE.object
    v = og.vertices(obj)
    for tri in og.mesh_faces(obj):
        a, b, c = v[tri]
        assert np.cross(b - a, c - a) @ ((a + b + c) / 3) > 0


def test_polygon_orientation():
    ccw = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert og.polygon_is_convex_ccw(ccw) and not og.polygon_is_convex_ccw(ccw[::-1])
    assert not og.polygon_is_convex_ccw(np.array([[0, 0], [2, 0], [1, 0.2], [1, 2]]))  # reflex at (1, 0.2)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"object.prism_vertices_xy_m": [[0.3, 0.0], [-0.15, 0.26]]}, "object.prism_vertices_xy_m"),
        (
            {"object.prism_vertices_xy_m": [[0.2992, 0.0], [-0.1496, -0.2591148], [-0.1496, 0.2591148]]},
            "object.prism_vertices_xy_m",
        ),
        ({"object.half_height_m": 0.0}, "object.half_height_m"),
        ({"object.shape": "sphere"}, "object.shape"),
        ({"robots[1].contact_offset_m": [0.08, 0.13, 0.0]}, "robots[1].contact_offset_m"),
    ],
)
def test_bad_objects_are_one_sentence_config_errors(change, field):
    with pytest.raises(ConfigError) as err:
        with_overrides(THREE, **change)
    assert err.value.field == field and "\n" not in str(err.value)


def test_prism_scenario_round_trips():
    assert scenario_from_dict(scenario_to_dict(THREE)) == THREE
    assert "shape" not in scenario_to_dict(PAPER)["object"]  # the box is the default


def test_compiled_prism_has_the_closed_form_mass_and_inertia():
    from plant.scene import build_spec

    m = build_spec(THREE).compile()
    body = m.body("object").id
    a, H, mass = 0.1496 * 2 * np.sqrt(3), 0.1, THREE.object.mass_kg
    expected = sorted([mass * a**2 / 12, mass * (a**2 / 24 + H**2 / 12), mass * (a**2 / 24 + H**2 / 12)])
    assert m.body_mass[body] == pytest.approx(mass, rel=1e-9)
    assert sorted(m.body_inertia[body]) == pytest.approx(expected, rel=1e-6)
    stand_top = m.geom_pos[m.geom("stand").id][2] * 2
    assert stand_top == pytest.approx(THREE.object.center_on_stand_m[2] - 0.05, abs=1e-12)

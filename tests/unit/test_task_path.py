"""Fingertip task path: C2 continuity, derivatives, the paper's circle, the blend excursion."""

import math
import time

import numpy as np
import pytest

from coop.errors import ConfigError
from coop.scenario import load_scenario, scenario_from_dict, scenario_to_dict, with_overrides
from coop.scenario.task_path import TaskPath
from coop.scenarios import bundled

RADIUS = 0.0125  # a fingertip sphere radius [m]; any value >= 0 works
PAPER = load_scenario(bundled("paper"))
SHORT = load_scenario(bundled("short"))
CASES = [(PAPER, "a465"), (PAPER, "a255"), (SHORT, "a465"), (SHORT, "a255")]
IDS = [f"{s.name}-{r}" for s, r in CASES]


@pytest.fixture(scope="module", params=CASES, ids=IDS)
def path(request):
    scenario, robot = request.param
    return TaskPath(scenario, robot, RADIUS)


def _jump(f, tb):
    """Largest jump of position, velocity, acceleration between the last float before tb and tb."""
    left, right = f(np.nextafter(tb, -np.inf)), f(tb)
    return [float(np.abs(a - b).max()) for a, b in zip(left, right)]


def test_c2_continuous_at_every_boundary(path):
    assert len(path.breakpoints_s) >= 5
    for tb in path.breakpoints_s:
        assert max(_jump(path, tb)) < 1e-9, tb
        assert max(_jump(path.grasp_centre, tb)) < 1e-9, tb


def test_derivatives_match_central_differences(path):
    # h = 1e-5 s; truncation h^2/6 * |jerk or snap|: <= 4e-10 for the paper (the circle's snap is
    # R w^4 = 15 m/s^4), <= 2.5e-8 for the short scenario (its 0.2 s blends reach ~1.5e3 m/s^4);
    # rounding 1e-16 * 1 m / h = 1e-11. So tol = 1e-7 [m/s, m/s^2]. Points within 2h of a
    # breakpoint are skipped: there the jerk jumps (the path is only C2), which would spoil the
    # difference of the acceleration.
    h, tol = 1e-5, 1e-7
    t = np.linspace(0.0, path.scenario.duration_s, 40001)
    t = t[np.min(np.abs(t[:, None] - np.array(path.breakpoints_s)[None, :]), axis=1) > 2 * h]
    p_plus, v_plus, _ = path.sample(t + h)
    p_minus, v_minus, _ = path.sample(t - h)
    _, v, a = path.sample(t)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * h), v, rtol=0, atol=tol)
    np.testing.assert_allclose((v_plus - v_minus) / (2 * h), a, rtol=0, atol=tol)


@pytest.mark.parametrize("robot, x_paper, sign", [("a465", 0.5530, -1.0), ("a255", 0.8522, +1.0)])
def test_circle_is_the_paper_formula(robot, x_paper, sign):
    path = TaskPath(PAPER, robot, RADIUS)
    t = np.linspace(20.0, 70.0, 50001)
    p, v, a = path.sample(t)
    w = 2 * math.pi  # one circle per second
    np.testing.assert_allclose(p[:, 0], x_paper + sign * RADIUS, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p[:, 1], 0.0095 * np.sin(w * (t - 20)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(p[:, 2], 0.635 + 0.0095 * np.cos(w * (t - 20)) - 0.0095, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        v[:, 1:], 0.0095 * w * np.stack([np.cos(w * (t - 20)), -np.sin(w * (t - 20))], 1), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        a[:, 1:],
        -0.0095 * w * w * np.stack([np.sin(w * (t - 20)), np.cos(w * (t - 20))], 1),
        rtol=0,
        atol=1e-12,
    )
    np.testing.assert_allclose(v[:, 0], 0.0, atol=1e-15)


def test_blend_y_excursion_is_bounded():
    # The 1 s blends reach/leave the circle's speed R w along y from rest: the quintic's velocity
    # term is R w T (-4 tau^3 + 7 tau^4 - 3 tau^5), whose extreme is 16/81 R w T = 11.79 mm at
    # tau = 2/3, a little more than the circle's own R = 9.5 mm.
    path = TaskPath(PAPER, "a465", RADIUS)
    t = np.linspace(0.0, 90.0, 900001)
    g = path.sample_grasp_centre(t)[0]
    bound = 16 / 81 * 0.0095 * 2 * math.pi * 1.0
    assert np.abs(g[:, 1]).max() <= bound + 1e-12
    assert np.abs(g[:, 1]).max() == pytest.approx(bound, rel=1e-6)  # 0.011790656930969 m
    before = (t > 19.0) & (t < 20.0)
    assert g[before, 1].min() == pytest.approx(-bound, rel=1e-6) and g[before, 1].max() <= 1e-15
    assert g[:, 2].min() >= 0.605 - 1e-12  # never below the stand
    # z: the acceleration term R w^2 T^2 tau^3 (1 - tau)^2 / 2 dips at most 0.01728 R w^2 T^2 = 6.48 mm
    dip = 0.01728 * 0.0095 * (2 * math.pi) ** 2
    assert 0.635 - g[before, 2].min() == pytest.approx(dip, rel=1e-6)


def test_end_states_and_hold_offset():
    for robot in ("a465", "a255"):
        path, spec = TaskPath(PAPER, robot, RADIUS), PAPER.robot(robot)
        tip0 = np.array(spec.initial_tip_pos_in_world_m)
        for t in (0.0, 0.999, 88.0, 90.0):
            p, v, a = path(t)
            np.testing.assert_allclose(p, tip0, atol=1e-15)
            assert not v.any() and not a.any()
        offset = np.array(spec.contact_offset_m) - RADIUS * np.array(spec.push_direction_in_world)
        for t in np.linspace(15.0, 75.0, 601):
            np.testing.assert_allclose(path(t)[0], path.grasp_centre(t)[0] + offset, atol=1e-15)
        # at the grasp the sphere touches the face at the contact point, box on the stand
        contact_x = 0.5530 if robot == "a465" else 0.8522
        np.testing.assert_allclose(
            path(15.0)[0] + RADIUS * np.array(spec.push_direction_in_world),
            [contact_x, 0.0, 0.605],
            atol=1e-12,
        )
        np.testing.assert_allclose(path.grasp_centre(19.0)[0], [0.7026, 0.0, 0.635], atol=1e-12)
        # the put-down ends path.put_down_clearance_m (0.15 mm in paper.toml) above the rest
        assert PAPER.path.put_down_clearance_m == 0.00015
        np.testing.assert_allclose(path.grasp_centre(80.0)[0], [0.7026, 0.0, 0.60515], atol=1e-12)


def test_put_down_clearance_is_optional_and_moves_only_the_end_of_the_put_down():
    """path.put_down_clearance_m: absent = 0 (the put-down ends at the rest), >= 0, and it moves
    the grasp centre only from put_down_start_s on, by a C2 quintic."""
    assert SHORT.path.put_down_clearance_m == 0.0
    assert "put_down_clearance_m" not in scenario_to_dict(SHORT)["path"]
    assert scenario_to_dict(SHORT, full=True)["path"]["put_down_clearance_m"] == 0.0
    assert scenario_to_dict(PAPER)["path"]["put_down_clearance_m"] == 0.00015
    lifted = with_overrides(SHORT, **{"path.put_down_clearance_m": 0.001})
    a, b = TaskPath(SHORT, "a465", RADIUS), TaskPath(lifted, "a465", RADIUS)
    P = SHORT.path
    before = np.linspace(0.0, P.put_down_start_s, 500)
    for x, y in zip(a.sample(before), b.sample(before)):
        np.testing.assert_array_equal(x, y)
    cs = np.array(SHORT.object.center_on_stand_m)
    np.testing.assert_allclose(b.grasp_centre(P.put_down_end_s)[0], cs + [0.0, 0.0, 0.001], atol=1e-15)
    assert all(j < 1e-9 for j in _jump(b, P.put_down_end_s))
    with pytest.raises(ConfigError) as e:
        with_overrides(SHORT, **{"path.put_down_clearance_m": -0.001})
    assert e.value.field == "path.put_down_clearance_m"


def test_scalar_call_equals_sample(path):
    t = np.linspace(-1.0, path.scenario.duration_s + 1.0, 777)
    P, V, A = path.sample(t)
    for k in range(0, len(t), 7):
        p, v, a = path(t[k])
        assert p.shape == v.shape == a.shape == (3,)
        np.testing.assert_array_equal(np.stack([p, v, a]), np.stack([P[k], V[k], A[k]]))


def test_sampling_the_whole_paper_run_is_fast():
    path = TaskPath(PAPER, "a465", RADIUS)
    t = np.arange(PAPER.n_steps) * PAPER.control_period_s
    start = time.perf_counter()
    p, v, a = path.sample(t)
    assert time.perf_counter() - start < 2.0
    assert p.shape == v.shape == a.shape == (90000, 3) and np.isfinite(p).all()


def test_equal_path_times_skip_the_empty_pieces():
    s = with_overrides(PAPER, **{"path.lift_end_s": 20.0, "path.put_down_start_s": 70.0})
    path = TaskPath(s, "a465", 0.0)
    p, v, a = path.sample(np.linspace(0, 90, 9001))
    assert np.isfinite(p).all() and np.isfinite(a).all()
    np.testing.assert_allclose(path.grasp_centre(20.0)[0], [0.7026, 0.0, 0.635], atol=1e-12)


def test_any_number_of_robots():
    d = scenario_to_dict(PAPER)
    third = dict(d["robots"][0], name="helper", initial_tip_pos_in_world_m=[0.4, 0.3, 0.5])
    s = scenario_from_dict(dict(d, robots=[d["robots"][1], third]))
    for name in s.robot_names:
        assert max(_jump(TaskPath(s, name, RADIUS), 15.0)) < 1e-9


def test_bad_radius_or_robot_is_a_config_error():
    with pytest.raises(ConfigError, match="fingertip_radius_m"):
        TaskPath(PAPER, "a465", -0.01)
    with pytest.raises(ConfigError, match="a465, a255"):
        TaskPath(PAPER, "a999", 0.01)

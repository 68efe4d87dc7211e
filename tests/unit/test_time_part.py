"""agents/time_part.py: the tabulated TimePart of a step equals the one computed when asked.

The table (TimeParts, at start-up, batched inverse kinematics) and the per-call path (the
per-step Newton of JointDesired.solve) are two computations of the same functions of time. At
every 250th step of the short scenario with force.tangential = "weight_share" (so f_td is
active), both robots, free motion and contact: q_d agree to 1e-10 rad (each is within
1e-12 m of x_d; measured 3.1e-12 rad or less), qdot_d to 1e-10 rad/s, qddot_d to 1e-9
rad/s^2, and the rest (the path, flags, pdot_d, pddot_d, lambda_d, phi_d, f_td, x_d in the
world) to 1e-12. An off-grid time takes the per-call path.
"""

import numpy as np
import pytest

from agents.controller import ControllerObserver
from coop.scenario import load_scenario
from coop.scenario.overrides import with_overrides
from coop.scenarios import bundled

SHORT = with_overrides(load_scenario(bundled("short")), **{"force.tangential": "weight_share"})
TOL = {"q_d": 1e-10, "qdot_d": 1e-10, "qddot_d": 1e-9}


@pytest.mark.parametrize("robot", SHORT.robot_names)
def test_table_equals_the_per_call_path(robot):
    c = ControllerObserver(SHORT, robot)
    parts, T = c.time_parts, SHORT.control_period_s
    seen, f_t_max = set(), 0.0
    for k in range(0, SHORT.n_steps + 1, 250):
        t = k * T
        got, want = parts(t), parts.per_call(t)
        assert got.constrained == want.constrained
        seen.add(got.constrained)
        for f in ("x_d", "xdot_d", "xddot_d", "q_d", "qdot_d", "qddot_d"):
            np.testing.assert_allclose(
                getattr(got.desired, f), getattr(want.desired, f), rtol=0, atol=TOL.get(f, 1e-12), err_msg=f
            )
        for f in ("pdot_d", "pddot_d", "lambda_d", "phi_d", "x_d_world"):
            np.testing.assert_allclose(getattr(got, f), getattr(want, f), rtol=0, atol=1e-12, err_msg=f)
        if got.constrained:
            np.testing.assert_allclose(got.f_t, want.f_t, rtol=0, atol=1e-12)
            f_t_max = max(f_t_max, float(np.abs(got.f_t).max()))
    assert seen == {False, True}
    assert f_t_max > 0.4  # the weight share once the box is lifted: m g / 2 = 0.4905 N


def test_off_grid_time_takes_the_per_call_path():
    c = ControllerObserver(SHORT, SHORT.robot_names[0])
    t = 3.5 + 0.3 * SHORT.control_period_s
    assert c.timeline.index(t) is None
    got = c.time_parts(t)
    np.testing.assert_allclose(got.desired.x_d, c.timeline.path(t, table=False)[0], rtol=0, atol=1e-15)
    residual = np.linalg.norm(c.model.tip_position(got.desired.q_d) - got.desired.x_d)
    assert residual < 1e-12


def test_tabulating_leaves_the_per_call_warm_start_as_it_was():
    """JointDesired.tabulate solves its seeds with solve(), then puts solve()'s warm start
    back: after the table (made at construction) it is a fresh one's, at the IK seed, with no
    time solved yet."""
    for robot in SHORT.robot_names:
        desired = ControllerObserver(SHORT, robot).desired
        q_last, qdot_last, qddot_last, t_last, J_inv_last = desired._warm_state()
        np.testing.assert_array_equal(q_last, SHORT.robot(robot).ik_seed_rad)
        assert t_last is None and J_inv_last is None
        assert not qdot_last.any() and not qddot_last.any()


def test_a_tilted_face_gives_the_same_nonzero_path_rates_both_ways():
    """In the bundled scenarios the finger moves along its face in contact, so pdot_d and
    pddot_d are exactly 0 there and their sign went unseen (docs/mutation.md, "The time-only part of a step":
    ``+`` for ``-`` in the per-call path survived). On a face tilted by 0.3 rad about the base z axis the path
    crosses the face: pdot_d = -n . xdot_d is nonzero, and the table and the per-call path must agree on it to
    1e-12."""
    from agents.constraint import FaceConstraint
    from agents.time_part import TimeParts

    c = ControllerObserver(SHORT, SHORT.robot_names[0])
    n0, a = c.face.normal, 0.3
    Rz = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    tilted = FaceConstraint(Rz @ n0, c.face.offset_m)
    parts = TimeParts(c.timeline, c.desired, tilted, c._f_t, c.tangential_force)
    T, rates = SHORT.control_period_s, []
    for k in np.flatnonzero(c.timeline.constrained)[::250]:
        got, want = parts(k * T), parts.per_call(k * T)
        np.testing.assert_allclose([got.pdot_d, got.pddot_d], [want.pdot_d, want.pddot_d], rtol=0, atol=1e-12)
        assert got.pdot_d == pytest.approx(-float(tilted.normal @ got.desired.xdot_d), abs=1e-15)
        rates.append(abs(got.pdot_d))
    assert max(rates) > 1e-3, rates  # nonzero, so the sign is seen


def test_the_per_call_path_in_contact_with_no_tangential_force():
    """force.tangential = "zero" (the paper's law): f_td is None on the per-call path too
    (no test took that path in contact with the zero force before)."""
    plain = load_scenario(bundled("short"))
    c = ControllerObserver(plain, plain.robot_names[0])
    k = int(np.flatnonzero(c.timeline.constrained)[100])
    t = (k + 0.5) * plain.control_period_s  # off the grid: the per-call path
    got = c.time_parts(t)
    assert got.constrained and got.f_t is None


def _mid_motion_rows():
    """400 consecutive grid times from 1 s on, 8 seeds: the first row moves. Consecutive, as
    TimeParts asks: from seeds 50 rows apart on a coarser grid, the batch's unbounded Newton
    steps can land on another 2 pi turn of a joint (q of 64.9 rad seen with every 50th time)."""
    return slice(1000, 1400)


def test_a_model_the_batch_refuses_is_tabulated_time_by_time(monkeypatch):
    """JointDesired.tabulate's fallback, for a model that is not a serial revolute chain: here
    BatchKinematics is made to refuse the A465 (a stand-in for such a model). The rows are then
    solve()'s, time by time, and equal the batch table to the tolerances above; solve()'s warm
    start is put back, as after the batch. The rows start mid-motion, so that the first row's
    rates are not 0 (a batch that skipped it would leave np.empty's garbage there)."""
    import agents.desired as desired_mod
    from agents.batch_kinematics import NotASerialRevoluteChain

    c = ControllerObserver(SHORT, SHORT.robot_names[0])
    tl, desired, rows = c.timeline, c.desired, _mid_motion_rows()
    t = (np.arange(tl.n_steps + 1) * tl.T)[rows]
    batch = desired.tabulate(t, tl.x_d[rows], tl.xdot_d[rows], tl.xddot_d[rows])
    assert np.abs(batch[1][0]).max() > 1e-3  # the first row moves
    before = desired._warm_state()

    def refuse(robot):
        raise NotASerialRevoluteChain("a stand-in for a model with a prismatic joint")

    monkeypatch.setattr(desired_mod, "BatchKinematics", refuse)
    one_by_one = desired.tabulate(t, tl.x_d[rows], tl.xdot_d[rows], tl.xddot_d[rows])
    for name, got, want in zip(("q_d", "qdot_d", "qddot_d"), one_by_one, batch, strict=True):
        assert got.shape == want.shape == (len(t), 3), name
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL[name], err_msg=name)
    after = desired._warm_state()
    for a, b in zip(after, before, strict=True):
        assert (a is None) == (b is None)
        if b is not None:
            np.testing.assert_array_equal(a, b)


def test_the_time_by_time_table_checks_its_joint_positions_against_the_limits(monkeypatch):
    """The fallback's joint-limit check reads the rows' q_d (not their rates) and names the
    first time: the limit of the joint that moves most, on the side it moves to, is set halfway
    along its motion (on short's lift, a465's joint 2: -0.049 -> 0.052 rad)."""
    import agents.desired as desired_mod
    from agents.batch_kinematics import NotASerialRevoluteChain
    from agents.desired import JOINT_LIMIT_MARGIN_RAD, JointLimitError

    c = ControllerObserver(SHORT, SHORT.robot_names[0])
    tl, desired, rows = c.timeline, c.desired, _mid_motion_rows()
    t = (np.arange(tl.n_steps + 1) * tl.T)[rows]
    q_d = desired.tabulate(t, tl.x_d[rows], tl.xdot_d[rows], tl.xddot_d[rows])[0]
    j = int(np.argmax(np.abs(q_d[-1] - q_d[0])))
    q, half = q_d[:, j], 0.5 * (q_d[0, j] + q_d[-1, j])
    rising = q[-1] > q[0]
    side = "q_upper" if rising else "q_lower"
    limit = getattr(desired.robot, side).copy()
    limit[j] = half + (JOINT_LIMIT_MARGIN_RAD if rising else -JOINT_LIMIT_MARGIN_RAD)
    first = int(np.argmax(q > half if rising else q < half))
    assert 0 < first < len(t) - 1 and abs(q[-1] - q[0]) > 1e-3  # a row inside the span

    def refuse(robot):
        raise NotASerialRevoluteChain("a stand-in for a model with a prismatic joint")

    monkeypatch.setattr(desired_mod, "BatchKinematics", refuse)
    monkeypatch.setattr(desired.robot, side, limit)
    with pytest.raises(JointLimitError) as info:
        desired.tabulate(t, tl.x_d[rows], tl.xdot_d[rows], tl.xddot_d[rows])
    assert (info.value.joint, info.value.t_s) == (j, float(t[first]))
    assert info.value.q_rad == pytest.approx(q[first], abs=1e-9)


class _JitteryBatch:
    """Stands in for a BatchKinematics whose Newton steps never meet IK_TOLERANCE_M: it reports
    every fingertip position 1e-9 m off, the sign flipping at each call."""

    def __init__(self, batch):
        self.batch, self.sign = batch, 1.0

    def tip_jacobian(self, q):
        p, J = self.batch.tip_jacobian(q)
        self.sign = -self.sign
        return p + self.sign * 1e-9, J

    def tip_velocity_product(self, q, qdot):
        return self.batch.tip_velocity_product(q, qdot)


def test_rows_the_batch_newton_leaves_open_are_finished_by_solve_ik(monkeypatch):
    """A row still off by more than the tolerance after IK_MAX_ITERATIONS batched steps is
    solved alone by solve_ik from where the batch left it, and the rates are then taken at the
    final q: the table equals the one of a batch that converges."""
    import agents.desired as desired_mod

    c = ControllerObserver(SHORT, SHORT.robot_names[0])
    tl, desired, rows = c.timeline, c.desired, _mid_motion_rows()
    t = (np.arange(tl.n_steps + 1) * tl.T)[rows]
    want = desired.tabulate(t, tl.x_d[rows], tl.xdot_d[rows], tl.xddot_d[rows])
    real_batch, real_solve_ik, calls, postures = desired_mod.BatchKinematics, desired_mod.solve_ik, [0], set()

    def counting_solve_ik(robot, target, q_start, posture=None):
        calls[0] += 1
        postures.add(id(posture))
        return real_solve_ik(robot, target, q_start, posture)

    monkeypatch.setattr(desired_mod, "BatchKinematics", lambda robot: _JitteryBatch(real_batch(robot)))
    monkeypatch.setattr(desired_mod, "solve_ik", counting_solve_ik)
    got = desired.tabulate(t, tl.x_d[rows], tl.xdot_d[rows], tl.xddot_d[rows])
    assert calls[0] >= len(t)  # every row, the seeds' own solves aside
    # with the table's own posture (for an arm of n > 3 joints it fixes the redundant ones)
    assert postures == {id(desired.posture)}
    for name, g, w in zip(("q_d", "qdot_d", "qddot_d"), got, want, strict=True):
        np.testing.assert_allclose(g, w, rtol=0, atol=TOL[name], err_msg=name)

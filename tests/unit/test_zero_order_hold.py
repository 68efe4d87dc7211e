"""plant.zero_order_hold.ZeroOrderHold on its own, with times passed in [s]: what a missed
deadline applies, which late reply is held, and when silence is a fault (its mutation run,
docs/mutation.md "Real time's hold", found these paths seen only through ZenohExchange,
where the sequence guard hides the hold's own checks)."""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema import TorqueMsg
from plant.exchange import ExchangeFault
from plant.zero_order_hold import ZeroOrderHold

N = 3


def tau(seq: int, value: float | None = None) -> TorqueMsg:
    return TorqueMsg(seq=seq, tau=np.full(N, float(seq if value is None else value)), compute_s=1e-4)


def make() -> ZeroOrderHold:
    return ZeroOrderHold({"a465": N}, silence_s=0.25, first_reply_s=2.0)


def test_before_any_torque_a_miss_applies_zero_with_no_compute_time():
    """Zero torque rather than a guess; its compute_s, recorded as the agent's compute time
    in metrics.json, is 0, not a made-up figure."""
    h = make()
    got = h.at_deadline("a465", 0, start_s=10.0, now_s=10.0009)
    assert got.seq == 0 and np.array_equal(got.tau, np.zeros(N)) and got.compute_s == 0.0
    assert h.miss == {"a465": 1} and h.late == {"a465": 0}


def test_a_miss_applies_the_newest_valid_torque():
    h = make()
    h.heard_from("a465", 10.0)
    held = h.in_time("a465", tau(4))
    assert h.at_deadline("a465", 5, start_s=0.0, now_s=10.001) is held


def test_a_late_reply_is_held_only_if_newer_than_the_held_one():
    h = make()
    h.in_time("a465", tau(2, value=2.0))
    h.late_reply("a465", tau(1))  # older: counted, not held
    assert h.held["a465"].seq == 2 and h.late == {"a465": 1}
    h.late_reply("a465", tau(2, value=-9.0))  # the same step again: not newer, not held
    assert h.held["a465"].tau[0] == 2.0 and h.late == {"a465": 2}
    h.late_reply("a465", tau(3))  # newer: held
    assert h.held["a465"].seq == 3 and h.late == {"a465": 3}


def test_silence_is_a_fault_only_beyond_its_bound_and_says_how_long():
    """silence_s after the newest torque (first_reply_s after the first state before one);
    times chosen exact in binary, so the boundary itself is tested: exactly 0.25 s is
    allowed."""
    h = make()
    h.heard_from("a465", 1.0)
    h.at_deadline("a465", 7, start_s=0.0, now_s=1.25)  # exactly silence_s: still alive
    with pytest.raises(ExchangeFault) as e:
        h.at_deadline("a465", 8, start_s=0.0, now_s=1.3125)
    assert str(e.value) == "no torque from the agent of a465 for 312 ms (step 8)"
    assert e.value.kind == "deadline" and e.value.role == "agent/a465" and e.value.step == 8
    first = make()
    first.at_deadline("a465", 0, start_s=1.0, now_s=3.0)  # exactly first_reply_s
    with pytest.raises(ExchangeFault):
        first.at_deadline("a465", 1, start_s=1.0, now_s=3.0625)


def with_horizon(seq: int, stride: int = 10, samples: int = 3) -> TorqueMsg:
    """Torque seq = 1 N m on every joint, whose feedforward rises by (i + 1) N m per sample."""
    ahead = np.outer(np.arange(1, samples + 1), np.ones(N))
    return TorqueMsg(seq=seq, tau=np.ones(N), compute_s=1e-4, ahead=ahead, ahead_stride=stride)


@pytest.mark.parametrize(
    ("j", "change"),
    [(0, 0.0), (5, 0.5), (10, 1.0), (15, 1.5), (29, 2.9), (30, 3.0), (31, 3.0), (200, 3.0)],
)
def test_a_torque_with_a_horizon_applies_the_feedforward_change_since_its_step(j, change):
    """j periods after the held torque's step: tau + the horizon, linear between its samples
    (0 at j = 0, row i at (i + 1) stride), its last row past its end (closed form, exact)."""
    h = make()
    h.heard_from("a465", 10.0)
    h.in_time("a465", with_horizon(100))
    got = h.at_deadline("a465", 100 + j, start_s=0.0, now_s=10.001)
    assert got.seq == 100 and got.compute_s == 0.0
    np.testing.assert_allclose(got.tau, np.full(N, 1.0 + change), rtol=0, atol=1e-15)


def test_a_horizon_does_not_outlive_the_silence_bound():
    """Past silence_s the plant brakes, horizon or not."""
    h = make()
    h.heard_from("a465", 10.0)
    h.in_time("a465", with_horizon(100))
    with pytest.raises(ExchangeFault):
        h.at_deadline("a465", 400, start_s=0.0, now_s=10.26)


def test_a_pause_of_the_plant_is_no_silence_of_the_agent():
    h = make()
    h.heard_from("a465", 10.0)
    h.in_time("a465", tau(4))
    h.paused(0.5)  # the plant itself stood still for 0.5 s
    assert h.at_deadline("a465", 5, start_s=0.0, now_s=10.6).seq == 4


def test_a_later_torque_without_a_horizon_reads_the_change_off_the_newest_horizon():
    """Horizon at step 100 (feedforward +0.1 N m per period); torque 104 holds: 10 periods on
    (step 114), the change is A(14) - A(4) = 1.4 - 0.4 = 1.0 N m."""
    h = make()
    h.heard_from("a465", 10.0)
    h.in_time("a465", with_horizon(100))
    h.in_time("a465", TorqueMsg(seq=104, tau=np.full(N, 2.0), compute_s=1e-4))
    got = h.at_deadline("a465", 114, start_s=0.0, now_s=10.001)
    assert got.seq == 104
    np.testing.assert_allclose(got.tau, np.full(N, 3.0), rtol=0, atol=1e-15)


def test_a_late_reply_with_an_older_horizon_does_not_replace_the_newest():
    h = make()
    h.heard_from("a465", 10.0)
    h.in_time("a465", with_horizon(100))
    h.late_reply("a465", with_horizon(90))
    assert h.horizon["a465"].seq == 100


def test_the_change_is_linear_between_samples_of_any_slope():
    """Samples 2, 4, 6 N m (stride 10): 5 periods on, half-way to the first, 1.0 N m (the unit
    slope of with_horizon would not tell (x - i) * step from (x - i) / step)."""
    h = make()
    h.heard_from("a465", 10.0)
    steep = TorqueMsg(
        seq=100, tau=np.ones(N), compute_s=1e-4, ahead=2.0 * with_horizon(100).ahead, ahead_stride=10
    )
    h.in_time("a465", steep)
    for j, change in ((5, 1.0), (15, 3.0), (25, 5.0)):
        got = h.at_deadline("a465", 100 + j, start_s=0.0, now_s=10.001)
        np.testing.assert_allclose(got.tau, np.full(N, 1.0 + change), rtol=0, atol=1e-15)


def test_the_held_torque_with_its_change_keeps_its_estimates_and_carries_no_horizon():
    h = make()
    h.heard_from("a465", 10.0)
    qdot_hat, q_d = np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0, 3.0])
    base = with_horizon(100)
    h.in_time("a465", TorqueMsg(100, base.tau, 1e-4, qdot_hat, q_d, base.ahead, base.ahead_stride))
    got = h.at_deadline("a465", 105, start_s=0.0, now_s=10.001)
    assert got.qdot_hat is not None and got.qdot_hat.tolist() == qdot_hat.tolist()
    assert got.q_d is not None and got.q_d.tolist() == q_d.tolist()
    assert got.ahead is None and got.ahead_stride == 0 and got.compute_s == 0.0


def test_a_late_reply_with_a_newer_horizon_is_the_newest_and_one_of_the_same_step_is_not():
    h = make()
    h.heard_from("a465", 10.0)
    first = with_horizon(100)
    h.in_time("a465", first)
    h.late_reply("a465", with_horizon(100, stride=20))  # the same step again: the first stays
    assert h.horizon["a465"] is first
    newer = with_horizon(110)
    h.late_reply("a465", newer)
    assert h.horizon == {"a465": newer}

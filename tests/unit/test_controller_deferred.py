"""The paper's controller-observer with its work moved off the path from state to torque
(agents.controller): ``advance`` does the observer's update of the step just sent and the next
step's time part, ``prepare`` the time part alone; the next step then uses them, and its
numbers are those of a controller that did everything in its step, bit for bit.

What a step must not do again is shown by a stand-in for the time-part table that raises
(the prepared time part is the only one it may use). Real models, real scenario ``short``.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.controller import ControllerObserver
from coop.scenario import load_scenario
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))
ROBOT = "a465"
T = SHORT.control_period_s
STEPS = range(1990, 2010)  # the contact at t = 2 s


class NoTable:
    """A stand-in for TimeParts that a step with its time part prepared must not call."""

    def __call__(self, t):
        raise AssertionError(f"the time part of t = {t} was computed again")


Q_D = ControllerObserver(SHORT, ROBOT).time_parts.q_d


def measured(k: int) -> np.ndarray:
    """A measurement near the desired path at step k (the path plus a slow wobble) [rad]."""
    return Q_D[k] + 1e-3 * np.sin(0.01 * k + np.arange(3))


def test_advance_updates_the_observer_now_and_prepares_the_next_step():
    ref, c = ControllerObserver(SHORT, ROBOT), ControllerObserver(SHORT, ROBOT)
    parts = c.time_parts
    for k in STEPS:
        out = ref.step(k * T, measured(k))  # everything in the step
        if k > STEPS[0]:  # every step's time part but the first is prepared
            c.time_parts = NoTable()
        assert c.torque(k * T, measured(k)).tobytes() == out.tau.tobytes()
        c.time_parts = parts
        c.advance((k + 1) * T)
        # step k's update is done by advance, before step k + 1 comes
        obs, want = c.velocity.observer, ref.velocity.observer
        assert obs.q_hat.tobytes() == want.q_hat.tobytes()
        assert obs.qdot_o_hat.tobytes() == want.qdot_o_hat.tobytes()
    assert ref.last.constrained and not parts.timeline.constrained[STEPS[0]]


def test_prepare_computes_the_time_part_the_step_of_that_time_uses():
    ref, c = ControllerObserver(SHORT, ROBOT), ControllerObserver(SHORT, ROBOT)
    parts, k = c.time_parts, STEPS[0]
    c.prepare(k * T)
    c.time_parts = NoTable()
    assert c.step(k * T, measured(k)).tau.tobytes() == ref.step(k * T, measured(k)).tau.tobytes()
    c.time_parts = parts
    c.prepare((k + 5) * T)  # prepared for another time: the step of k + 1 computes its own
    c.time_parts = NoTable()
    with pytest.raises(AssertionError, match="computed again"):
        c.step((k + 1) * T, measured(k + 1))


def test_a_step_updates_the_observer_unless_asked_to_defer_it():
    now, later = ControllerObserver(SHORT, ROBOT), ControllerObserver(SHORT, ROBOT)
    k = STEPS[0]
    out = now.step(k * T, measured(k))
    q_hat0 = measured(k)  # the observer starts at the first measurement
    later.step(k * T, measured(k), defer_update=True)
    np.testing.assert_array_equal(later.velocity.observer.q_hat, q_hat0)  # not yet
    np.testing.assert_array_equal(now.velocity.observer.q_hat, q_hat0 + T * out.qdot_hat)
    later.complete()
    assert later.velocity.observer.q_hat.tobytes() == now.velocity.observer.q_hat.tobytes()


def test_the_true_velocity_reaches_the_oracle():
    c = ControllerObserver(SHORT, ROBOT, velocity="oracle")
    v = np.array([0.1, -0.2, 0.3])
    out = c.step(STEPS[0] * T, measured(STEPS[0]), qdot_true=v)
    np.testing.assert_array_equal(out.qdot_hat, v)

"""agents.velocity.ObserverVelocity, the paper's observer (13)-(14) as a velocity source: its
update is the observer's own over as many periods as it is told, and only after an estimate.

Checked against a twin agents.observer.Observer driven by hand with the same values: the
states agree exactly (the same float operations).
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.observer import Observer
from agents.velocity import ObserverVelocity

Q0 = np.array([0.1, -0.4, 0.7])
LAMBDA, K_D, T = 25.0, 12.0, 0.001


@pytest.mark.parametrize("periods", [1, 3])
def test_an_update_is_the_observers_own_over_the_periods_given(periods):
    source, twin = ObserverVelocity(Q0, LAMBDA, K_D, T), Observer(Q0, LAMBDA, K_D, T)
    q = Q0 + np.array([1e-3, -2e-3, 5e-4])
    qddot_r_hat = np.array([0.5, -1.0, 2.0])
    e = source.estimate(q, periods=periods)
    z, qdot_hat = twin.outputs(q)
    np.testing.assert_array_equal(e.z, z)
    np.testing.assert_array_equal(e.qdot_hat, qdot_hat)
    np.testing.assert_array_equal(e.qdot_o, qdot_hat - LAMBDA * z)  # (8)
    source.update(qddot_r_hat, periods)
    twin.update(z, qdot_hat, qddot_r_hat, periods)
    np.testing.assert_array_equal(source.observer.q_hat, twin.q_hat)
    np.testing.assert_array_equal(source.observer.qdot_o_hat, twin.qdot_o_hat)
    one = Observer(Q0, LAMBDA, K_D, T)
    one.update(z, qdot_hat, qddot_r_hat, 1)
    assert (periods == 1) == np.array_equal(one.q_hat, twin.q_hat)  # the periods count


def test_an_update_before_any_estimate_is_a_programming_error():
    with pytest.raises(AssertionError) as info:
        ObserverVelocity(Q0, LAMBDA, K_D, T).update(np.zeros(3))
    assert str(info.value) == "estimate() comes before update() at every step"

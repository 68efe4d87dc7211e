"""plant/torque_delay.py (scenario torque_delay_periods = d): the torque computed from the state
of step n reaches the plant at step n + d; before that, the step-0 torque is held. And
coop/launch/inproc.py stops a run whose agent computes a non-finite torque.

The agents are replaced by a fake AgentNode whose torque is (seq, seq, seq): it stands in for
the controller-observer, so the test sees which step's torque the exchange hands the plant.
The last test runs the real plant loop, which applies the delay whatever the exchange.
"""

import numpy as np
import pytest

from bus_schema import DiagMsg, StateMsg, TorqueMsg
from coop.errors import SimulationError
from coop.launch.inproc import InprocExchange
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled
from plant.torque_delay import TorqueDelay, with_torque_delay

SHORT = load_scenario(bundled("short"))


class FakeAgent:
    """Answers state k with the torque (k, k, k) [N m] (NaN from step ``nan_at`` on)."""

    n = 3

    def __init__(self, nan_at=None):
        self.nan_at = nan_at

    def on_state(self, msg, qdot_true=None, diag=True):
        value = np.nan if self.nan_at is not None and msg.seq >= self.nan_at else float(msg.seq)
        diag = DiagMsg(
            seq=msg.seq,
            sim_time_s=msg.sim_time_s,
            q_hat=msg.q,
            qdot_hat=np.zeros(3),
            z=np.zeros(3),
            s=np.zeros(3),
            r=np.zeros(3),
            q_d=msg.q,
            lambda_d=np.zeros(1),
            compute_s=0.0,
        )
        return TorqueMsg(seq=msg.seq, tau=np.full(3, value), compute_s=0.0), diag


def _exchange(delay, nan_at=None):
    ex = InprocExchange(SHORT)
    ex.agents = {name: FakeAgent(nan_at) for name in SHORT.robot_names}
    return with_torque_delay(ex, delay)


def _step(ex, k):
    states = {
        name: StateMsg(seq=k, sim_time_s=k * SHORT.control_period_s, q=np.full(3, 0.1))
        for name in SHORT.robot_names
    }
    return ex(states, truths={})


@pytest.mark.parametrize("delay", [0, 1, 2, 5])
def test_step_n_torque_reaches_the_plant_at_step_n_plus_d(delay):
    ex = _exchange(delay)
    for k in range(12):
        replies = _step(ex, k)
        for name in SHORT.robot_names:
            torque, diag = replies[name]
            expected = max(k - delay, 0)  # before step d: the step-0 torque is held
            np.testing.assert_array_equal(torque.tau, np.full(3, float(expected)))
            assert torque.seq == expected and diag.seq == k  # diagnostics are not delayed


def test_fifo_alone_holds_the_first_item_then_delays():
    fifo = TorqueDelay(3)
    assert [fifo.push(x) for x in "abcdefg"] == list("aaaabcd")
    assert [TorqueDelay(0).push(x) for x in "ab"] == ["a", "b"]
    for bad in (-1, 1.5, True):
        with pytest.raises(ValueError):
            TorqueDelay(bad)


def test_a_non_finite_torque_ends_the_run_as_a_simulation_error():
    ex = _exchange(0, nan_at=4)
    for k in range(4):
        _step(ex, k)
    with pytest.raises(SimulationError, match="non-finite torque at step 4"):
        _step(ex, 4)


def test_the_plant_loop_applies_the_delay_to_any_exchange():
    from agents.node import initial_poses
    from plant.loop import PlantLoop

    delay = 3
    scenario = with_overrides(SHORT, torque_delay_periods=delay)
    loop = PlantLoop(scenario, initial_poses(scenario))
    ex = InprocExchange(scenario)  # no delay of its own
    ex.agents = {name: FakeAgent() for name in SHORT.robot_names}
    loop.run(ex, steps=10)
    truth = loop.recorder.truth()
    for name in SHORT.robot_names:  # (k, k, k) N m is inside every joint's limits here
        expected = np.maximum(np.arange(10) - delay, 0).astype(float)
        np.testing.assert_array_equal(truth[f"{name}.tau"][:10], np.repeat(expected[:, None], 3, axis=1))

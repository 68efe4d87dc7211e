"""plant/loop.py: what the loop sends and records, with the real plant and stand-in exchanges.

The exchanges here stand in for the agents (a fixed torque, or a fault at a chosen step), so
that each test sees one thing the loop does: which encoder stream each robot reads, which rows
a run that stops on a fault keeps, that the truth it records is the plant's at the state it
sent, and that the torque it records is the one applied.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.node import initial_poses
from bus_schema import TorqueMsg
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled
from plant.encoders import Encoders
from plant.exchange import ExchangeFault
from plant.loop import PlantLoop

SHORT = load_scenario(bundled("short"))
NOISY = with_overrides(SHORT, sensing__noise_std_rad=1e-3, sensing__seed=7)


class ConstantTorque:
    """Answers every state with a constant torque per robot [N m] and records what it saw.

    ``fail_at``: at that step it calls ``during`` (the row is recorded) and then raises, as
    ZenohExchange does when an agent goes away while the plant waits for it."""

    def __init__(self, tau: dict[str, np.ndarray], fail_at: int | None = None):
        self.tau, self.fail_at = tau, fail_at
        self.seen: list[dict] = []

    def __call__(self, states, truths, during):
        self.seen.append({r: (s.q.copy(), truths[r].q.copy()) for r, s in states.items()})
        during()
        k = next(iter(states.values())).seq
        if k == self.fail_at:
            raise ExchangeFault("stand-in fault", role="agent/a255", kind="agent_gone", step=k)
        return {r: (TorqueMsg(seq=k, tau=t, compute_s=0.0), None) for r, t in self.tau.items()}


def _zero_torques(scenario):
    return {r: np.zeros(3) for r in scenario.robot_names}


def test_each_robot_reads_its_own_encoder_stream_seeded_seed_plus_its_index():
    """Robot i's noise is seeded ``sensing.seed + i``: adding a robot changes no other's."""
    loop = PlantLoop(NOISY, initial_poses(NOISY))
    ex = ConstantTorque(_zero_torques(NOISY))
    loop.run(ex, steps=1)
    for i, name in enumerate(NOISY.robot_names):
        q_sent, q_true = ex.seen[0][name]
        expected = Encoders(0.0, 1e-3, 7 + i).measure(q_true)
        np.testing.assert_array_equal(q_sent, expected)
        assert np.abs(q_sent - q_true).max() > 1e-5  # the noise is there (std 1e-3 rad)


def test_the_truth_recorded_is_the_plants_at_the_state_sent():
    """The loop reads the truth after the states went out; the row must still be the state
    the measurement was taken of: true q of row k = the q the encoders read at step k."""
    loop = PlantLoop(SHORT, initial_poses(SHORT))
    ex = ConstantTorque(_zero_torques(SHORT))
    loop.run(ex, steps=20)
    rows = loop.recorder.arrays
    for name in SHORT.robot_names:
        for k in (0, 10, 19):
            q_sent, q_true = ex.seen[k][name]
            np.testing.assert_array_equal(rows[f"{name}.q"][k], q_true)
            np.testing.assert_array_equal(rows[f"{name}.q_measured"][k], q_sent)  # ideal encoders
        # the arms fall under zero torque: the rows change, so equality above is not trivial
        assert np.abs(rows[f"{name}.q"][19] - rows[f"{name}.q"][0]).max() > 1e-6


def test_a_fault_keeps_only_the_rows_that_were_simulated():
    """A fault while collecting step k: row k was recorded (during) but never simulated, so
    the run keeps rows 0..k-1."""
    loop = PlantLoop(SHORT, initial_poses(SHORT))
    with pytest.raises(ExchangeFault):
        loop.run(ConstantTorque(_zero_torques(SHORT), fail_at=5), steps=20)
    assert loop.recorder.rows == 5
    assert len(loop.recorder.truth()["t"]) == 5


def test_the_applied_torque_is_recorded_clipped():
    """The row's tau is what the plant applied: an out-of-range request is clipped."""
    loop = PlantLoop(SHORT, initial_poses(SHORT))
    huge = {r: np.full(3, 1e6) for r in SHORT.robot_names}
    loop.run(ConstantTorque(huge), steps=3)
    for name in SHORT.robot_names:
        hi = loop.plant._ctrl_hi[loop.plant._ctrl[name]]
        np.testing.assert_array_equal(loop.recorder.arrays[f"{name}.tau"][2], hi)
        assert np.all(hi < 1e6)

"""The TorqueMsg the agent node builds around a controller's step (agents.node.AgentNode.on_state):
the state's seq, the step's compute time inside the call, a horizon once a stride (real time)
and none otherwise, a wrong shape named with its step, and the paper's oracle velocity handed
to its step.

The user controllers are small classes written into files of the test's own folder (real
Python files loaded as a user's would be); states are built by the test (no bus).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from test_agent_node_calls import PLAIN, SHORT, node_of

from agents.controller import initial_joint_positions
from agents.node import AgentNode
from bus_schema import StateMsg

Q = np.array([0.1, -0.2, 0.3])

FEEDFORWARD = """
class User:
    def __init__(self, scenario, robot, options):
        self.rows = scenario.n_steps + 1
    def step(self, t_s, q_rad):
        return np.zeros(3)
    def feedforward(self):
        return np.outer(np.arange(self.rows), np.ones(3))
"""


def test_the_torque_carries_the_states_seq_and_a_compute_time_inside_the_call(tmp_path):
    node = node_of(tmp_path, PLAIN)
    for seq in (0, 4, 9):
        before = time.perf_counter()
        torque, _ = node.on_state(StateMsg(seq, seq * 1e-3, Q))
        took_s = time.perf_counter() - before
        assert torque.seq == seq
        assert 0.0 <= torque.compute_s <= took_s  # an identity of the clock, not a speed bound
        assert torque.ahead is None and torque.ahead_stride == 0  # lockstep: no horizon


def test_a_horizon_rides_once_a_stride_and_says_its_stride(tmp_path):
    path = tmp_path / "ff.py"
    path.write_text("import numpy as np\n\n" + FEEDFORWARD)
    from coop.scenario import with_overrides

    node = AgentNode(with_overrides(SHORT, **{"robots[1].controller": f"{path}:User"}), "a255", horizon=True)
    stride = node.horizon.stride
    assert stride == 10  # agents.feedforward.AHEAD_STRIDE
    carried = {}
    for seq in [*range(0, 3 * stride + 1), 3 * stride + 4, 4 * stride + 4]:
        torque, _ = node.on_state(StateMsg(seq, seq * 1e-3, Q))
        if torque.ahead is not None:
            carried[seq] = torque.ahead_stride
        else:
            assert torque.ahead_stride == 0, seq
    # every stride periods from the last that carried one, gaps included
    assert carried == {
        0: stride,
        stride: stride,
        2 * stride: stride,
        3 * stride: stride,
        4 * stride + 4: stride,
    }


WRONG = """
class User:
    def __init__(self, scenario, robot, options):
        pass
    def step(self, t_s, q_rad):
        return np.zeros(2)
"""


def test_a_wrong_shape_is_named_with_its_step(tmp_path):
    node = node_of(tmp_path, WRONG)
    with pytest.raises(ValueError) as info:
        node.on_state(StateMsg(7, 0.007, Q))
    assert str(info.value) == "step 7: the controller returned shape (2,), not (3,)"


def test_the_papers_step_uses_the_oracle_velocity_it_is_given():
    """In process the paper's law may run on the true joint velocity (velocity "oracle"): two
    nodes fed the same states and different true velocities give different torques."""
    nodes = [AgentNode(SHORT, "a255", velocity="oracle") for _ in range(2)]
    q0 = initial_joint_positions(SHORT, "a255")
    taus = []
    for node, qdot in zip(nodes, (np.zeros(3), np.array([0.3, -0.2, 0.1])), strict=True):
        for seq in range(3):
            torque, _ = node.on_state(StateMsg(seq, seq * 1e-3, q0), qdot_true=qdot)
        taus.append(torque.tau)
    assert np.abs(taus[0] - taus[1]).max() > 1e-3  # N m

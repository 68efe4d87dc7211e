"""How the agent node calls a user's controller (agents.node): every keyword a class asks for
reaches it (periods beside a sensor, the oracle's true velocity, a reading from the state
message itself), nothing it does not ask for is passed, a torque of another type arrives as
float64, and prepare() hands over the step's time; ``periods`` goes by position only to a
third parameter of that name (the cheapest call, the paper's), by keyword otherwise, and a
callable whose signature cannot be read is given (t_s, q_rad) alone.

The controllers are small classes written into files of the test's own folder (real Python
files loaded as a user's would be); the state messages are built by the test (no bus).
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from agents.node import AgentNode, _takes, _third_is_periods
from bus_schema import StateMsg
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import resolve_scenario_path

SHORT = load_scenario(resolve_scenario_path("short"))
Q = np.array([0.1, -0.2, 0.3])


def node_of(tmp_path, body: str) -> AgentNode:
    path = tmp_path / "user.py"
    path.write_text("import numpy as np\n\n" + textwrap.dedent(body))
    return AgentNode(with_overrides(SHORT, **{"robots[1].controller": f"{path}:User"}), "a255")


SENSED = """
class User:
    sensors = ("wrist_force",)
    def __init__(self, scenario, robot, options):
        self.calls = []
    def step(self, t_s, q_rad, periods=1, wrist_force_N=None):
        self.calls.append((t_s, periods, wrist_force_N))
        return -2.0 * q_rad
"""


def test_a_sensed_step_gets_periods_and_the_state_messages_own_reading(tmp_path):
    node = node_of(tmp_path, SENSED)
    f = np.array([1.0, 2.0, 3.0])
    for seq in (0, 3):
        torque, _ = node.on_state(StateMsg(seq, seq * 1e-3, Q, wrist_force_N=f))
    assert [(t, p) for t, p, _ in node.controller.calls] == [(0.0, 1), (0.003, 3)]
    assert all(np.array_equal(w, f) for _, _, w in node.controller.calls)
    assert np.array_equal(torque.tau, -2.0 * Q)  # the measured q reached the step


ORACLE = """
class User:
    def __init__(self, scenario, robot, options):
        self.got = "not called"
    def step(self, t_s, q_rad, qdot_true_rad_s="not given"):
        self.got = qdot_true_rad_s
        return np.zeros(3)
"""


def test_the_true_velocity_reaches_a_step_that_asks_for_it_and_only_when_given(tmp_path):
    node = node_of(tmp_path, ORACLE)
    v = np.array([0.5, 0.6, 0.7])
    node.on_state(StateMsg(0, 0.0, Q), qdot_true=v)
    assert node.controller.got is v
    node.on_state(StateMsg(1, 0.001, Q))
    assert node.controller.got == "not given"


PLAIN = """
class User:
    def __init__(self, scenario, robot, options):
        self.out = np.zeros(3)
        self.prepared = []
    def step(self, t_s, q_rad):
        return self.out
    def prepare(self, t_s):
        self.prepared.append(t_s)
"""


def test_a_step_that_takes_no_true_velocity_is_not_given_one(tmp_path):
    node = node_of(tmp_path, PLAIN)
    torque, _ = node.on_state(StateMsg(0, 0.0, Q), qdot_true=np.ones(3))
    assert np.array_equal(torque.tau, np.zeros(3))


@pytest.mark.parametrize(
    "out",
    [[1.0, 2.0, 3.0], [1, 2, 3], np.array([1.0, 2.0, 3.0], dtype=np.float32)],
    ids=["list", "ints", "float32"],
)
def test_a_torque_of_another_type_arrives_as_float64(tmp_path, out):
    node = node_of(tmp_path, PLAIN)
    node.controller.out = out
    torque, _ = node.on_state(StateMsg(0, 0.0, Q))
    assert type(torque.tau) is np.ndarray and torque.tau.dtype == np.float64
    assert torque.tau.tolist() == [1.0, 2.0, 3.0]


def test_prepare_hands_the_controller_the_steps_time(tmp_path):
    node = node_of(tmp_path, PLAIN)
    node.prepare(5)
    node.prepare(2000)
    assert node.controller.prepared == [5 * SHORT.control_period_s, 2000 * SHORT.control_period_s]
    node_of(tmp_path, SENSED).prepare(5)  # a class without prepare(): nothing to call


KEYWORD_PERIODS = """
class User:
    def __init__(self, scenario, robot, options):
        self.periods = []
    def step(self, t_s, q_rad, *, periods=1):
        self.periods.append(periods)
        return np.zeros(3)
"""


def test_a_keyword_only_periods_is_passed_by_keyword(tmp_path):
    node = node_of(tmp_path, KEYWORD_PERIODS)
    for seq in (0, 1, 4):
        node.on_state(StateMsg(seq, seq * 1e-3, Q))
    assert node.controller.periods == [1, 1, 3]


def test_periods_go_by_position_only_to_a_third_parameter_named_periods():
    """The cheapest call, step(t, q, periods), is the one the paper's step gets; any other
    signature gets its keywords by name (agents.node._step_with)."""

    def positional(t_s, q_rad, periods): ...
    def defaulted(t_s, q_rad, periods=1, wrist_force_N=None): ...
    def keyword_only(t_s, q_rad, *, periods=1): ...
    def other_name(t_s, q_rad, k): ...
    def two(t_s, q_rad): ...

    assert _third_is_periods(positional) and _third_is_periods(defaulted)
    assert not any(map(_third_is_periods, (keyword_only, other_name, two)))
    paper = AgentNode(SHORT, "a255")
    assert _third_is_periods(paper.controller.step) and paper._periods_third


def test_a_callable_without_a_signature_takes_nothing_more():
    """A C callable (here the builtin max, whose signature inspect cannot read) gets neither
    periods by position nor the true velocity: only (t_s, q_rad) is certain."""
    assert not _third_is_periods(max)
    assert not _takes(max, "qdot_true_rad_s")
    assert _takes(lambda t_s, q_rad, qdot_true_rad_s=None: 0, "qdot_true_rad_s")

"""The agent node builds the robot's chosen controller (agents.node, AgentNode.__init__): the
caller's velocity source reaches the paper's controller (in process: the oracle), and a choice
refused while the node builds it (its constructor fails, or in real time its feedforward()
table is wrong) is the ConfigError of ``robots[i].controller`` holding the choice as written,
as the start-up check's would be (agents.controller_loader).

The user's controllers are small classes written into files of the test's own folder (real
Python files loaded as a user's would be); the state messages are built by the test (no bus).
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from agents.node import AgentNode
from bus_schema import StateMsg
from coop.errors import ConfigError
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import resolve_scenario_path

SHORT = load_scenario(resolve_scenario_path("short"))
FIELD = "robots[1].controller"


def test_the_callers_velocity_source_reaches_the_papers_controller():
    """At rest on the first step the observer's estimate is zero (q_hat(0) = q(0)); the
    oracle's is the true velocity it is handed."""
    assert SHORT.velocity == "observer"
    q = np.array([0.1, -0.2, 0.3])
    v = np.array([0.5, -0.6, 0.7])
    oracle = AgentNode(SHORT, "a255", velocity="oracle")
    torque, _ = oracle.on_state(StateMsg(0, 0.0, q), qdot_true=v)
    assert torque.qdot_hat.tolist() == v.tolist()
    observer = AgentNode(SHORT, "a255")
    torque, _ = observer.on_state(StateMsg(0, 0.0, q), qdot_true=v)
    assert torque.qdot_hat.tolist() == [0.0, 0.0, 0.0]


def _choice(tmp_path, body: str) -> tuple:
    path = tmp_path / "user.py"
    path.write_text("import numpy as np\n\n" + textwrap.dedent(body))
    spec = f"{path}:User"
    return with_overrides(SHORT, **{FIELD: spec}), spec


def test_a_constructor_that_raises_is_refused_with_the_choice_as_written(tmp_path):
    scenario, spec = _choice(
        tmp_path,
        """
        class User:
            def __init__(self, scenario, robot, options):
                self.kp = options["kp"]
            def step(self, t_s, q_rad):
                return np.zeros(3)
        """,
    )
    with pytest.raises(ConfigError) as info:
        AgentNode(scenario, "a255")
    assert (info.value.field, info.value.value) == (FIELD, spec)
    assert "User(scenario, robot, options) raised KeyError: 'kp'" in info.value.fix


def test_a_wrong_feedforward_for_the_horizon_is_refused_with_the_choice_as_written(tmp_path):
    scenario, spec = _choice(
        tmp_path,
        """
        class User:
            def __init__(self, scenario, robot, options):
                pass
            def step(self, t_s, q_rad):
                return np.zeros(3)
            def feedforward(self):
                return np.zeros((5, 3))
        """,
    )
    AgentNode(scenario, "a255")  # lockstep: the table is never asked for
    with pytest.raises(ConfigError) as info:
        AgentNode(scenario, "a255", horizon=True)
    assert (info.value.field, info.value.value) == (FIELD, spec)
    assert "User.feedforward() returned shape (5, 3)" in info.value.fix

"""The agent node through the controller interface (agents.node, agents.paper_controller).

The paper's controller-observer behind the interface gives ControllerObserver.step's numbers bit
for bit, whether its observer update is deferred to prepare() (the agent process) or not (in
process); a user's controller gets what its class asks for (periods, sensor readings), and
what it has (recorded(), diagnostics(), feedforward()) reaches the messages.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from agents.controller import ControllerObserver
from agents.controller_loader import own_part
from agents.node import AgentNode
from bus_schema import DiagMsg, StateMsg
from coop.errors import ConfigError
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import resolve_scenario_path

SHORT = load_scenario(resolve_scenario_path("short"))
#: Steps 1800-2400: free motion, the contact at t = 2 s and the force's ramp.
STEPS = range(1800, 2400)


def measured(c: ControllerObserver, k: int) -> np.ndarray:
    """A measurement near the desired path at step k (the path plus a slow wobble) [rad]."""
    return c.time_parts.q_d[k] + 1e-3 * np.sin(0.01 * k + np.arange(c.model.n))


@pytest.mark.parametrize("deferred", [False, True], ids=["in-process", "agent-process"])
@pytest.mark.parametrize("robot", SHORT.robot_names)
def test_the_paper_through_the_node_is_controller_observer_bit_for_bit(robot, deferred):
    ref = ControllerObserver(own_part(SHORT, robot), robot)
    node = AgentNode(SHORT, robot)
    for k in STEPS:
        q = measured(ref, k)
        out = ref.step(k * SHORT.control_period_s, q)
        torque, diag = node.on_state(StateMsg(k, k * SHORT.control_period_s, q), diag=True)
        if deferred:
            node.prepare(k + 1)
        assert torque.tau.tobytes() == out.tau.tobytes()
        assert torque.qdot_hat.tobytes() == out.qdot_hat.tobytes()
        assert torque.q_d.tobytes() == out.q_d.tobytes()
        want = DiagMsg(k, k * SHORT.control_period_s, out.q_hat, out.qdot_hat, out.z, out.s_hat,
                       out.r_hat, out.q_d, out.lambda_d, diag.compute_s)  # fmt: skip
        assert diag == want and diag.encode() == want.encode() and diag.named == {}
    assert ref.time_parts.timeline.constrained[STEPS[-1]]  # the range reached the contact


def _user(tmp_path, body: str, options: dict | None = None):
    path = tmp_path / "user.py"
    path.write_text("import numpy as np\n\n" + textwrap.dedent(body))
    changes: dict = {"robots[1].controller": f"{path}:User"}
    if options:
        changes["robots[1].controller_options"] = options
    return AgentNode(with_overrides(SHORT, **changes), "a255")


PD = """
class User:
    def __init__(self, scenario, robot, options):
        self.calls = []
    def step(self, t_s, q_rad, periods=1):
        self.calls.append(periods)
        return -2.0 * q_rad
    def diagnostics(self):
        return {"calls": float(len(self.calls)), "qdot_hat": np.ones(3)}
"""


def test_a_users_torque_periods_and_diagnostics_reach_the_messages(tmp_path):
    node = _user(tmp_path, PD)
    q = np.array([0.1, -0.2, 0.3])
    for seq in (0, 1, 4):
        torque, diag = node.on_state(StateMsg(seq, seq * 1e-3, q))
    assert node.controller.calls == [1, 1, 3]  # a skipped state is a gap of periods
    assert np.array_equal(torque.tau, -2.0 * q)
    assert torque.qdot_hat is None and torque.q_d is None  # no recorded(): NaN in truth.npz
    assert diag.named == {"calls": np.array([3.0])} and np.array_equal(diag.qdot_hat, np.ones(3))
    assert diag.q_hat is None and diag.z is None  # nothing of the paper's is assumed
    assert DiagMsg.decode(diag.encode(), key="k") == diag


def test_a_step_without_periods_gets_none_and_a_wrong_shape_stops_the_step(tmp_path):
    body = """
    class User:
        def __init__(self, scenario, robot, options):
            self.n = 3
        def step(self, t_s, q_rad):
            return np.zeros(self.n)
    """
    node = _user(tmp_path, body)
    _, diag = node.on_state(StateMsg(0, 0.0, np.zeros(3)))
    # no diagnostics(): an empty DiagMsg all the same, for the dashboard to pair with its truth
    assert diag.seq == 0 and diag.named == {} and diag.qdot_hat is None
    node.on_state(StateMsg(5, 0.005, np.zeros(3)))  # a gap: step() has no periods to hear of it
    node.controller.n = 2
    with pytest.raises(ValueError, match=r"returned shape \(2,\), not \(3,\)"):
        node.on_state(StateMsg(6, 0.006, np.zeros(3)))


def test_a_sensor_reading_arrives_as_its_keyword_and_must_come(tmp_path):
    body = """
    class User:
        sensors = ("wrist_force",)
        def __init__(self, scenario, robot, options):
            self.got = None
        def step(self, t_s, q_rad, wrist_force_N):
            self.got = wrist_force_N
            return np.zeros(3)
    """
    node = _user(tmp_path, body)
    f = np.array([1.0, 2.0, 3.0])
    node.on_state(StateMsg(0, 0.0, np.zeros(3)), readings={"wrist_force": f})
    assert node.controller.got is f
    with pytest.raises(ValueError, match="no wrist_force reading of robot a255"):
        node.on_state(StateMsg(1, 0.001, np.zeros(3)))


def test_in_real_time_a_feedforward_makes_the_horizon_and_none_leaves_the_hold(tmp_path):
    rows = SHORT.n_steps + 1
    body = f"""
    class User:
        def __init__(self, scenario, robot, options):
            self.rows = options.get("rows", {rows})
        def step(self, t_s, q_rad):
            return np.zeros(3)
        def feedforward(self):
            return np.outer(np.arange(self.rows), np.ones(3))
    """
    node = AgentNode(
        with_overrides(SHORT, **{"robots[1].controller": _file(tmp_path, body)}), "a255", horizon=True
    )
    torque, _ = node.on_state(StateMsg(0, 0.0, np.zeros(3)))
    assert np.array_equal(torque.ahead[:, 0], 10.0 * np.arange(1, 27))  # stride 10, 26 samples
    plain = AgentNode(
        with_overrides(SHORT, **{"robots[1].controller": _file(tmp_path, PD, "pd")}), "a255", horizon=True
    )
    assert plain.horizon is None and plain.on_state(StateMsg(0, 0.0, np.zeros(3)))[0].ahead is None
    short = with_overrides(
        SHORT, **{"robots[1].controller": _file(tmp_path, body), "robots[1].controller_options": {"rows": 5}}
    )
    with pytest.raises(
        ConfigError, match=r"robots\[1\]\.controller .*feedforward\(\) returned shape \(5, 3\)"
    ):
        AgentNode(short, "a255", horizon=True)


def _file(tmp_path, body: str, stem: str = "ff") -> str:
    path = tmp_path / f"{stem}.py"
    path.write_text("import numpy as np\n\n" + textwrap.dedent(body))
    return f"{path}:User"


def test_the_papers_diagnostics_before_a_step_say_so():
    node = AgentNode(SHORT, "a255")
    with pytest.raises(AssertionError) as info:
        node.controller.diagnostics()
    assert str(info.value) == "diagnostics() before the first step"

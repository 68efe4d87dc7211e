"""The controller interface's start-up check (agents.controller_loader): every wrong choice of
``robots[i].controller`` stops before the run with one sentence naming the robot, the field and
the fix; every built-in passes the whole check.

The controllers here are small classes written into files of the test's own folder: real
Python files loaded as a user's would be (no simulation, no bus).
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from agents import controller_loader
from agents.builtin_controllers import BUILT_IN
from agents.controller_api import SENSORS, step_keywords
from coop.errors import ConfigError
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import resolve_scenario_path

SHORT = load_scenario(resolve_scenario_path("short"))
ROBOT = SHORT.robot_names[1]  # a255
FIELD = "robots[1].controller"

GOOD = """
import numpy as np

class Zero:
    def __init__(self, scenario, robot, options):
        self.n = len(scenario.robot(robot).gains.K_R)
    def step(self, t_s, q_rad):
        return np.zeros(self.n)
"""


def choose(tmp_path, source: str, cls: str = "Zero", options: dict | None = None):
    """SHORT with robot a255 on ``cls`` of a file holding ``source``."""
    path = tmp_path / "mine.py"
    path.write_text(textwrap.dedent(source))
    changes: dict = {f"{FIELD}": f"{path}:{cls}"}
    if options is not None:
        changes["robots[1].controller_options"] = options
    return with_overrides(SHORT, **changes)


def refusal(scenario) -> str:
    with pytest.raises(ConfigError) as error:
        controller_loader.check(scenario, ROBOT)
    message = str(error.value)
    assert error.value.field == FIELD and FIELD in message and f"robot {ROBOT}" in message, message
    assert "\n" not in message  # one sentence
    return message


def test_a_good_controller_passes_and_is_its_class(tmp_path):
    assert controller_loader.check(choose(tmp_path, GOOD), ROBOT).__name__ == "Zero"


@pytest.mark.parametrize("name", sorted(BUILT_IN))
def test_every_built_in_passes_the_whole_check(name):
    # a controller that reads the wrist force sensor runs on a robot that has one
    sensed = "wrist_force" in getattr(
        controller_loader.load_class(BUILT_IN[name], ROBOT, FIELD), "sensors", ()
    )
    scenario = with_overrides(SHORT, **{FIELD: name, "robots[1].force_sensor": sensed})
    assert controller_loader.check(scenario, ROBOT, built_in_too=True).__name__


def test_an_unknown_name_lists_the_built_ins():
    message = refusal(with_overrides(SHORT, **{FIELD: "pape"}))
    assert "no built-in controller 'pape'" in message and "paper" in message


def test_a_missing_file_names_the_path(tmp_path):
    message = refusal(with_overrides(SHORT, **{FIELD: f"{tmp_path}/nowhere.py:Zero"}))
    assert "no file" in message and "nowhere.py" in message


def test_a_missing_module_says_to_install_it():
    message = refusal(with_overrides(SHORT, **{FIELD: "no_such_package.mod:Zero"}))
    assert "no module 'no_such_package.mod'" in message and "PYTHONPATH" in message


def test_a_module_whose_own_import_fails_is_an_import_error_not_a_missing_module(tmp_path, monkeypatch):
    (tmp_path / "broken_pkg").mkdir()
    (tmp_path / "broken_pkg" / "__init__.py").write_text("")
    (tmp_path / "broken_pkg" / "ctl.py").write_text("import not_installed_dependency\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    message = refusal(with_overrides(SHORT, **{FIELD: "broken_pkg.ctl:Zero"}))
    assert (
        "importing broken_pkg.ctl failed: ModuleNotFoundError: No module named 'not_installed_dependency'"
        in (message)
    ), message


def test_an_import_error_carries_the_modules_first_error_line_and_where(tmp_path):
    source = GOOD + "\nraise RuntimeError('no licence file\\nsecond line')\n"
    line = source.splitlines().index("raise RuntimeError('no licence file\\nsecond line')") + 1
    message = refusal(choose(tmp_path, source))
    assert f"importing mine.py failed: RuntimeError: no licence file (line {line} of mine.py)" in message, (
        message
    )
    assert "second line" not in message


def test_a_syntax_error_names_its_line(tmp_path):
    message = refusal(choose(tmp_path, "def broken(:\n    pass\n"))
    assert "SyntaxError" in message and "(line 1 of mine.py)" in message, message


def test_no_such_class_lists_the_files_classes(tmp_path):
    message = refusal(choose(tmp_path, GOOD, cls="Zeros"))
    assert "has no class Zeros" in message and "it defines Zero" in message


def test_a_function_is_not_a_class(tmp_path):
    message = refusal(choose(tmp_path, "def Zero(scenario, robot, options):\n    pass\n"))
    assert "is a function, not a class" in message


def test_a_class_without_step_is_refused(tmp_path):
    message = refusal(choose(tmp_path, "class Zero:\n    def __init__(self, s, r, o):\n        pass\n"))
    assert "has no step method" in message


def test_a_constructor_failure_says_what_it_raised_and_points_at_the_options(tmp_path):
    source = GOOD.replace("self.n = ", "self.kp = options['kp']\n        self.n = ")
    message = refusal(choose(tmp_path, source))
    assert "Zero(scenario, robot, options) raised KeyError: 'kp'" in message
    assert "robots[1].controller_options" in message


def test_options_reach_the_constructor(tmp_path):
    source = GOOD.replace("self.n = ", "assert options == {'kp': [1.0, 2.0]}, options\n        self.n = ")
    assert controller_loader.check(choose(tmp_path, source, options={"kp": [1.0, 2.0]}), ROBOT)


def test_the_paper_takes_no_options():
    scenario = with_overrides(SHORT, **{"robots[1].controller_options": {"kp": 3.0}})
    message = refusal_built_in(scenario)
    assert "takes no options" in message


def refusal_built_in(scenario) -> str:
    with pytest.raises(ConfigError) as error:
        controller_loader.check(scenario, ROBOT, built_in_too=True)
    assert FIELD in str(error.value)
    return str(error.value)


@pytest.mark.parametrize(
    ("returns", "expected"),
    [
        ("np.zeros(self.n + 1)", "returned shape (4,)"),
        ("np.zeros((self.n, 1))", "returned shape (3, 1)"),
        ("'torques'", "returned a str"),
        ("np.array([0.0, np.nan, 0.0])", "returned [0.0, nan, 0.0]"),
        ("np.array([0.0, np.inf, 0.0])", "returned [0.0, inf, 0.0]"),
    ],
)
def test_a_first_step_of_the_wrong_shape_or_value_is_refused(tmp_path, returns, expected):
    message = refusal(choose(tmp_path, GOOD.replace("np.zeros(self.n)", returns)))
    assert "the first Zero.step(0.0, q0) on the initial pose" in message and expected in message, message


def test_a_first_step_that_raises_says_what(tmp_path):
    message = refusal(choose(tmp_path, GOOD.replace("return np.zeros(self.n)", "return 1 / 0")))
    assert "raised ZeroDivisionError: division by zero" in message, message


def test_the_first_step_gets_the_initial_pose_read_only(tmp_path):
    source = GOOD.replace(
        "return np.zeros(self.n)",
        "assert t_s == 0.0 and not q_rad.flags.writeable\n        return -q_rad",
    )
    assert controller_loader.check(choose(tmp_path, source), ROBOT)


def test_an_unknown_sensor_is_refused(tmp_path):
    message = refusal(choose(tmp_path, GOOD.replace("class Zero:", "class Zero:\n    sensors = ('eyes',)")))
    assert "asks for 'eyes'" in message and "wrist_force" in message


def test_diagnostics_that_break_the_contract_are_refused_at_start_up(tmp_path):
    source = GOOD + "    def diagnostics(self):\n        return {'bad name': 1.0}\n"
    message = refusal(choose(tmp_path, source))
    assert "Zero.diagnostics() after the first step" in message


def test_step_keywords_reads_periods_and_sensors():
    class Plain:
        def step(self, t_s, q_rad): ...

    class Skips:
        sensors = ("wrist_force",)

        def step(self, t_s, q_rad, periods=1, wrist_force_N=None): ...

    assert step_keywords(Plain) == (False, ())
    assert step_keywords(Skips) == (True, (SENSORS["wrist_force"],))

    class Builtin:  # a C callable has no signature to read: no periods, no sensors
        step = max

    assert step_keywords(Builtin) == (False, ())


def test_two_robots_on_one_file_share_one_module(tmp_path):
    path = tmp_path / "shared.py"
    path.write_text(textwrap.dedent(GOOD))
    both = with_overrides(SHORT, **{"robots[0].controller": f"{path}:Zero", FIELD: f"{path}:Zero"})
    a, b = (controller_loader.check(both, r) for r in both.robot_names)
    assert a is b


def test_a_controller_is_built_on_its_own_robot_only(tmp_path):
    source = GOOD.replace(
        "self.n = ", "assert [r.name for r in scenario.robots] == [robot]\n        self.n = "
    )
    scenario = choose(tmp_path, source)
    assert scenario.finger_count == 2
    controller = controller_loader.construct(
        controller_loader.load_class(f"{tmp_path / 'mine.py'}:Zero", ROBOT, FIELD),
        scenario,
        ROBOT,
        FIELD,
        "x",
    )
    assert np.array_equal(controller.step(0.0, np.zeros(3)), np.zeros(3))


def test_a_feedforward_of_the_wrong_shape_is_refused_at_start_up(tmp_path):
    source = GOOD + "    def feedforward(self):\n        return np.zeros((10, self.n))\n"
    message = refusal(choose(tmp_path, source))
    assert "Zero.feedforward() returned shape (10, 3)" in message and "(6001, 3)" in message, message

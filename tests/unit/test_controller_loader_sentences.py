"""The start-up check's refusals read whole (agents.controller_loader): each sentence, its field
and value (a constructor's failure and the paper's refusal of options too), and the checks
of ``recorded()`` and ``feedforward()`` after the first step, one contract at a time; and a
built-in's keywords (the paper's ``velocity``) reach its constructor.
tests/unit/test_controller_loader.py checks which choices are refused; this file reads what the
user is told.

The controllers are small classes written into files of the test's own folder (real Python
files loaded as a user's would be; no simulation, no bus).
"""

from __future__ import annotations

import hashlib
import textwrap

import numpy as np
import pytest
from test_controller_loader import FIELD, GOOD, ROBOT, SHORT

from agents import controller_loader
from coop.errors import ConfigError
from coop.scenario import with_overrides


def choose(tmp_path, source: str, cls: str = "Zero"):
    """SHORT with robot a255 on ``cls`` of a file holding ``source``; the scenario and spec."""
    path = tmp_path / "mine.py"
    path.write_text(textwrap.dedent(source))
    spec = f"{path}:{cls}"
    return with_overrides(SHORT, **{FIELD: spec}), spec


def refused(scenario, spec: str) -> str:
    """The refusal's text after ``robots[1].controller = 'SPEC' is invalid: robot a255: ``."""
    with pytest.raises(ConfigError) as info:
        controller_loader.check(scenario, ROBOT)
    e = info.value
    assert e.field == FIELD and e.value == spec
    head = f"{FIELD} = {spec!r} is invalid: robot {ROBOT}: "
    assert str(e).startswith(head), str(e)
    return str(e)[len(head) :]


def test_a_missing_file_says_where_paths_are_relative_to(tmp_path):
    spec = f"{tmp_path}/nowhere.py:Zero"
    assert refused(with_overrides(SHORT, **{FIELD: spec}), spec) == (
        f"there is no file {tmp_path}/nowhere.py; give a path relative to the scenario file's folder "
        "(on the command line: to the current directory) of a Python file, as 'path/to/file.py:Class'"
    )


def test_a_file_is_loaded_as_one_module_named_after_its_path(tmp_path):
    scenario, spec = choose(tmp_path, GOOD)
    cls = controller_loader.check(scenario, ROBOT)
    digest = hashlib.sha1(str(tmp_path / "mine.py").encode()).hexdigest()[:8]
    assert cls.__module__ == f"coop_controller_mine_{digest}"


def test_a_file_python_cannot_load_is_refused_in_one_sentence(tmp_path):
    path = tmp_path / "mine.txt"  # no loader for the suffix: no module spec
    path.write_text(GOOD)
    refuse = controller_loader._Refusal(FIELD, "x", ROBOT)
    with pytest.raises(ConfigError) as info:
        controller_loader._import_file(path, refuse)
    assert info.value.fix == f"robot {ROBOT}: {path} cannot be loaded as a Python module; give a .py file"


def test_an_import_error_raised_in_a_library_points_at_the_files_line(tmp_path):
    source = "import json\n\njson.loads('{')\n"  # the error's deepest frame is in json's decoder
    scenario, spec = choose(tmp_path, source)
    assert refused(scenario, spec) == (
        "importing mine.py failed: JSONDecodeError: Expecting property name enclosed in double quotes: "
        "line 1 column 2 (char 1) (line 3 of mine.py); fix that file"
    )


@pytest.mark.parametrize(
    ("returns", "expected"),
    [
        ("np.zeros(self.n + 1)", "returned shape (4,); return 3 joint torques [N m], one per joint"),
        ("'torques'", "returned a str; return 3 joint torques [N m]"),
        ("np.array([0.0, np.nan, 0.0])", "returned [0.0, nan, 0.0]; return finite torques"),
    ],
)
def test_a_wrong_first_step_is_refused_with_its_fix(tmp_path, returns, expected):
    scenario, spec = choose(tmp_path, GOOD.replace("np.zeros(self.n)", returns))
    assert refused(scenario, spec) == f"the first Zero.step(0.0, q0) on the initial pose {expected}"


def test_a_first_step_that_raises_is_told_to_fix_the_step(tmp_path):
    scenario, spec = choose(tmp_path, GOOD.replace("return np.zeros(self.n)", "return 1 / 0"))
    line = textwrap.dedent(GOOD).splitlines().index("        return np.zeros(self.n)") + 1
    assert refused(scenario, spec) == (
        "the first Zero.step(0.0, q0) on the initial pose raised ZeroDivisionError: division by zero "
        f"(line {line} of mine.py); fix the step"
    )


def test_a_step_that_takes_periods_is_given_one_period(tmp_path):
    source = GOOD.replace(
        "def step(self, t_s, q_rad):", "def step(self, t_s, q_rad, periods=7):\n        assert periods == 1"
    )
    assert controller_loader.check(choose(tmp_path, source)[0], ROBOT).__name__ == "Zero"


RECORDED = GOOD + "    def recorded(self):\n        return {}\n"  # no diagnostics()


@pytest.mark.parametrize(
    ("returns", "shown"),
    [
        ("None", "None"),
        ("[np.zeros(3), np.zeros(3)]", "[array([0., 0., 0.]), array([0., 0., 0.])]"),
        ("(np.zeros(3), None, np.zeros(3))", "(array([0., 0., 0.]), None, array([0., 0., 0.]))"),
        ("(np.zeros(4), None)", "(array([0., 0., 0., 0.]), None)"),
    ],
)  # fmt: skip
def test_recorded_must_be_two_joint_arrays_or_none(tmp_path, returns, shown):
    scenario, spec = choose(tmp_path, RECORDED.replace("return {}", f"return {returns}"))
    assert refused(scenario, spec) == (
        f"Zero.recorded() after the first step: ValueError: returned {shown}, not (qdot_hat or None, "
        "q_d or None) of 3 each; fix it"
    )


@pytest.mark.parametrize("returns", ["(None, None)", "(np.zeros(3), None)", "(None, [1.0, 2.0, 3.0])"])
def test_recorded_may_leave_either_out(tmp_path, returns):
    scenario, _ = choose(tmp_path, RECORDED.replace("return {}", f"return {returns}"))
    assert controller_loader.check(scenario, ROBOT).__name__ == "Zero"


def test_diagnostics_that_raise_are_named_with_their_error(tmp_path):
    scenario, spec = choose(tmp_path, GOOD + "    def diagnostics(self):\n        return {}['x']\n")
    assert refused(scenario, spec) == "Zero.diagnostics() after the first step: KeyError: 'x'; fix it"


FEEDFORWARD = GOOD + "    def feedforward(self):\n        return TABLE\n"


@pytest.mark.parametrize(
    ("table", "expected"),
    [
        ("1 / 0", "Zero.feedforward() raised ZeroDivisionError: division by zero; fix it"),
        ("np.full((6001, 3), np.inf)", "Zero.feedforward() returned non-finite torques; return finite ones"),
        ("np.zeros(3)",
         "Zero.feedforward() returned shape (3,); return (6001, 3), the torque at every t_k = k T"),
    ],
)  # fmt: skip
def test_a_wrong_feedforward_is_refused_with_its_fix(tmp_path, table, expected):
    scenario, spec = choose(tmp_path, FEEDFORWARD.replace("TABLE", table))
    assert refused(scenario, spec) == expected


def test_the_feedforward_table_is_float_torques(tmp_path):
    class Integers:  # a table of ints (0 N m): the horizon is sent as float64 (bus_schema)
        def feedforward(self):
            return np.zeros((SHORT.n_steps + 1, 3), dtype=int)

    table = controller_loader.check_feedforward(Integers(), SHORT, ROBOT, FIELD, "x")
    assert table.dtype == np.float64 and table.shape == (6001, 3) and not table.any()


def test_a_missing_sensor_names_its_field_and_both_fixes():
    scenario = with_overrides(SHORT, **{FIELD: "force_feedback"})
    with pytest.raises(ConfigError) as info:
        controller_loader.check(scenario, ROBOT)
    e = info.value
    assert (e.field, e.value) == ("robots[1].force_sensor", False)
    assert e.fix == (
        f"robot {ROBOT}: its controller 'force_feedback' reads the wrist_force sensor, which this robot "
        "does not have; set robots[1].force_sensor = true (--set 'robots[1].force_sensor=true'), or "
        "choose a controller that needs no sensor"
    )


def test_a_constructor_that_raises_is_told_to_fix_the_class_or_its_options(tmp_path):
    source = GOOD.replace("self.n = ", "self.kp = options['kp']\n        self.n = ")
    scenario, spec = choose(tmp_path, source)
    line = textwrap.dedent(source).splitlines().index("        self.kp = options['kp']") + 1
    assert refused(scenario, spec) == (
        f"Zero(scenario, robot, options) raised KeyError: 'kp' (line {line} of mine.py); "
        "fix the class or robots[1].controller_options"
    )


def test_a_built_ins_keywords_reach_its_constructor(tmp_path):
    class Keyed:  # stands in for the paper's controller, which takes velocity= (agents.node)
        def __init__(self, scenario, robot, options, velocity=None):
            self.velocity = velocity

    built = controller_loader.construct(Keyed, SHORT, ROBOT, FIELD, "paper", velocity="oracle")
    assert built.velocity == "oracle"


def test_the_papers_controller_names_the_options_it_refuses_and_where_its_settings_are():
    scenario = with_overrides(SHORT, **{"robots[1].controller_options": {"kp": 3.0, "kd": 1.0}})
    with pytest.raises(ConfigError) as info:
        controller_loader.check(scenario, ROBOT, built_in_too=True)
    assert (info.value.field, info.value.value) == (FIELD, "paper")
    said = (
        "PaperController(scenario, robot, options) raised ValueError: the paper's controller takes no "
        "options (got kp, kd): its gains are robots[i].gains, its velocity source the scenario's "
        "velocity (line "
    )
    assert said in info.value.fix, info.value.fix

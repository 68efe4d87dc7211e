"""``robots[i].controller`` and ``robots[i].controller_options`` in the scenario: defaults, the
form of a choice, ``--set``, and file paths relative to the file (or the command line's
current directory) that writes them, absolute once loaded (coop.scenario.controller_choice)."""

from __future__ import annotations

import pytest

from coop.errors import ConfigError
from coop.results import rundir
from coop.scenario import load_scenario, scenario_from_dict, scenario_to_dict, with_overrides
from coop.scenario.overrides import ScenarioOptions, load_with_overrides
from coop.scenarios import resolve_scenario_path

SHORT = load_scenario(resolve_scenario_path("short"))


def test_the_default_is_the_paper_with_no_options_and_a_file_leaves_them_out():
    assert [(r.controller, r.controller_options) for r in SHORT.robots] == [("paper", {}), ("paper", {})]
    assert all(
        "controller" not in r and "controller_options" not in r for r in scenario_to_dict(SHORT)["robots"]
    )


def test_a_choice_and_its_options_survive_the_round_trip():
    s = with_overrides(
        SHORT, **{"robots[1].controller": "pkg.mod:Cls", "robots[1].controller_options": {"kp": [1.0, 2.0]}}
    )
    d = scenario_to_dict(s)
    assert d["robots"][1]["controller"] == "pkg.mod:Cls"
    assert d["robots"][1]["controller_options"] == {"kp": [1.0, 2.0]}
    assert scenario_from_dict(d) == s


def test_set_reaches_an_option_without_touching_the_scenario_it_came_from():
    s = with_overrides(SHORT, **{"robots[1].controller_options": {"kp": 1.0}})
    t = with_overrides(s, **{"robots[1].controller_options.kd": 2.0})
    assert t.robots[1].controller_options == {"kp": 1.0, "kd": 2.0}
    assert s.robots[1].controller_options == {"kp": 1.0}


@pytest.mark.parametrize("bad", [3, "", "  ", "mod:", ":Cls", "file.py:1x", "pa per", ["paper"]])
def test_a_choice_of_no_known_form_names_the_field(bad):
    with pytest.raises(ConfigError) as error:
        with_overrides(SHORT, **{"robots[1].controller": bad})
    assert error.value.field == "robots[1].controller"
    assert "path/to/file.py:Class" in str(error.value)


def test_options_must_be_a_table():
    with pytest.raises(ConfigError) as error:
        with_overrides(SHORT, **{"robots[0].controller_options": 3})
    assert error.value.field == "robots[0].controller_options"


def test_a_file_path_is_relative_to_the_scenario_files_folder(tmp_path):
    d = scenario_to_dict(SHORT)
    d["robots"][1]["controller"] = "ctl/mine.py:Mine"
    (tmp_path / "sc").mkdir()
    import tomli_w

    (tmp_path / "sc" / "mine.toml").write_text(tomli_w.dumps(d))
    s = load_scenario(tmp_path / "sc" / "mine.toml")
    assert s.robots[1].controller == f"{tmp_path / 'sc' / 'ctl' / 'mine.py'}:Mine"
    assert s.robots[0].controller == "paper"  # a name is not a path


def test_a_changes_entry_is_relative_to_the_including_file(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "derived.toml").write_text(
        'base = "short"\n[changes]\n"robots[1].controller" = "../c/mine.py:Mine"\n'
    )
    s = load_scenario(tmp_path / "a" / "derived.toml")
    assert s.robots[1].controller == f"{tmp_path / 'c' / 'mine.py'}:Mine"


def test_a_set_value_is_relative_to_the_current_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    s = load_with_overrides(ScenarioOptions("short", set=('robots[1].controller="x/mine.py:Mine"',)))
    assert s.robots[1].controller == f"{tmp_path / 'x' / 'mine.py'}:Mine"


def test_the_run_directorys_scenario_names_the_same_file_from_anywhere(tmp_path, monkeypatch):
    s = with_overrides(SHORT, **{"robots[1].controller": f"{tmp_path}/mine.py:Mine"})
    rundir.write_scenario(tmp_path / "run", s)
    monkeypatch.chdir(tmp_path / "run")
    assert load_scenario(tmp_path / "run" / rundir.SCENARIO) == s

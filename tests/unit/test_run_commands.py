"""coop/launch/commands.py and RunOptions: what `coop run` hands its children about the
dashboard (no process is started).

The plant of a run with a dashboard awaits it (--await-dashboard DASHBOARD_WAIT_S); one without
does not. --linger reaches the dashboard, needs --viewer web, and is at least 0.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from coop.errors import ConfigError
from coop.launch.commands import DASHBOARD_WAIT_S, LAUNCH_STARTUP_S, role_commands
from coop.options import RunOptions
from coop.scenario import load_scenario
from coop.scenarios import bundled

ROBOTS = ("a465", "a255")


def commands(**kw) -> dict[str, list[str]]:
    return role_commands(Path("s.toml"), Path("out"), "run-01", "tcp/127.0.0.1:1", ROBOTS, RunOptions(**kw))


def flag(argv: list[str], name: str) -> str | None:
    return argv[argv.index(name) + 1] if name in argv else None


def test_the_plant_awaits_the_dashboard_it_is_started_with():
    cmds = commands()
    assert float(flag(cmds["plant"], "--await-dashboard")) == DASHBOARD_WAIT_S  # type: ignore[arg-type]
    assert "--await-dashboard" not in commands(no_dashboard=True)["plant"]
    assert "dashboard" not in commands(no_dashboard=True)


def test_linger_reaches_the_dashboard_only():
    cmds = commands(viewer="web", linger=15.0)
    assert float(flag(cmds["dashboard"], "--linger")) == 15.0  # type: ignore[arg-type]
    assert all("--linger" not in argv for name, argv in cmds.items() if name != "dashboard")
    assert "--linger" not in commands(viewer="web")["dashboard"]


@pytest.mark.parametrize(
    "linger, viewer, fix",
    [(-1.0, "web", "positive"), (math.nan, "web", "positive"), (5.0, None, "--viewer web")],
)
def test_bad_linger_is_one_sentence_naming_the_flag(linger, viewer, fix):
    with pytest.raises(ConfigError, match="--linger") as err:
        RunOptions(linger=linger, viewer=viewer).validate(load_scenario(bundled("short")))
    assert fix in str(err.value)


@pytest.mark.parametrize("transport", ["zenoh", "inproc"])
def test_a_deadline_in_lockstep_is_refused_not_ignored(transport):
    """--deadline is real time's; in lockstep the plant waits for every torque, so it would
    mean nothing (issue 32: it used to be dropped silently)."""
    short = load_scenario(bundled("short"))
    with pytest.raises(ConfigError, match="--deadline") as err:
        RunOptions(deadline=0.0009, transport=transport).validate(short)
    assert "--mode realtime" in str(err.value)
    RunOptions(deadline=0.0009, mode="realtime").validate(short)  # where it means something
    RunOptions().validate(short)  # no deadline: lockstep as ever


def test_coop_plant_refuses_a_deadline_in_lockstep_too():
    from coop.options import PlantOptions
    from coop.runtime.session import Endpoints

    short = load_scenario(bundled("short"))
    bus = Endpoints(listen=("tcp/127.0.0.1:7447",))  # the endpoints are checked first
    with pytest.raises(ConfigError, match="--deadline"):
        PlantOptions(run="run-01", deadline=0.0009, endpoints=bus).validate(short)
    PlantOptions(run="run-01", deadline=0.0009, mode="realtime", endpoints=bus).validate(short)


def test_coop_run_with_a_lockstep_deadline_exits_2_with_one_sentence(tmp_path, capsys):
    from coop.cli.main import main

    out = tmp_path / "run"
    status = main(
        ["run", "--transport", "inproc", "--deadline", "0.0009", "--out", str(out), "--no-progress"]
    )
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("coop: error: --deadline") and err.count("\n") == 1, err
    assert "Traceback" not in err and not out.exists()  # refused before anything ran


def test_every_role_waits_for_the_others_as_long_as_the_launcher_allows():
    """Under `coop run` the launcher watches its children (an agent dead before the first step
    stops the run), so every role gets LAUNCH_STARTUP_S instead of the hand-started roles' 30 s."""
    cmds = commands()
    assert sorted(cmds) == ["agent a255", "agent a465", "dashboard", "plant"]
    assert all(float(flag(argv, "--startup-timeout")) == LAUNCH_STARTUP_S for argv in cmds.values())  # type: ignore[arg-type]

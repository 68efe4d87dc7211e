"""A wrong controller stops every command at its start, with exit 2 and one sentence naming
robots[i].controller: ``coop run`` in process and over Zenoh (in the launcher, before any
process is spawned), and ``coop agent`` before it opens a session."""

from __future__ import annotations

import pytest

from coop.cli.main import main
from coop.runtime.session import free_port

WRONG = "robots[1].controller=pape"


@pytest.mark.parametrize("transport", ["inproc", "zenoh"])
def test_coop_run_refuses_a_wrong_controller_before_the_run(transport, tmp_path, capsys, monkeypatch):
    def no_spawn(*args, **kwargs):  # stands in for the launcher's children: none may start
        raise AssertionError("a role process was started")

    monkeypatch.setattr("coop.launch.launcher._spawn", no_spawn)
    code = main(
        ["run", "--scenario", "short", "--transport", transport, "--set", WRONG, "--out", str(tmp_path)]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("coop: error: robots[1].controller = 'pape' is invalid: robot a255:"), err
    assert not (tmp_path / "truth.npz").exists()


def test_coop_agent_refuses_a_wrong_controller_at_its_start(capsys):
    port = free_port()  # nothing listens there: a session would wait --startup-timeout
    argv = ["agent", "--run", "r1", "--scenario", "short", "--robot", "a255"]
    code = main([*argv, "--connect", f"tcp/127.0.0.1:{port}", "--startup-timeout", "30", "--set", WRONG])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "robots[1].controller = 'pape' is invalid: robot a255:" in err, err


def test_a_step_that_raises_during_the_run_stops_it_in_one_sentence(tmp_path, capsys):
    (tmp_path / "late.py").write_text(
        "import numpy as np\n\n"
        "class Late:\n"
        "    def __init__(self, scenario, robot, options):\n        pass\n"
        "    def step(self, t_s, q_rad):\n"
        "        if t_s >= 0.05:\n            raise RuntimeError('out of gains')\n"
        "        return np.zeros(3)\n"
    )
    argv = [
        "run",
        "--scenario",
        "short",
        "--transport",
        "inproc",
        "--no-progress",
        "--out",
        str(tmp_path / "run"),
    ]
    code = main([*argv, "--set", f'robots[1].controller="{tmp_path / "late.py"}:Late"'])
    err = capsys.readouterr().err.strip()
    # A fault during the run, as over Zenoh: exit 1 (2 is a refusal before it starts).
    assert code == 1 and len(err.splitlines()) == 1, err
    assert "the controller of a255 failed at step 50: RuntimeError: out of gains" in err, err
    assert (tmp_path / "run" / "metrics.json").exists()  # the rows up to the failure are kept

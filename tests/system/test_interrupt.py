"""Ctrl-C on ``coop run`` (issue 12, section 2): a real process group, as a terminal has.

The launcher runs in a session of its own (``start_new_session``), as a shell's foreground
job does, and SIGINT goes to that whole group, as the terminal sends it on Ctrl-C. Its
children (plant, agents, dashboard) are in sessions of their own (coop/launch/launcher.py), so the
SIGINT reaches them only through the launcher's forwarding. The run uses
``--access-control``: the credentials are then a private temporary directory, named in every
child's ``--zenoh-config``, which the launcher must remove.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from benchmarks.procfs import alive
from coop.results import rundir
from tests.processes import (
    children_of,
    cmdline,
    coop,
    finish,
    flag_values,
    wait_for_truth,
    wait_while,
)


@pytest.mark.parametrize(
    "how, code_expected, word",
    [("ctrl-c", 130, "interrupted"), ("sigterm", 143, "terminated")],
)
def test_ctrl_c_stops_every_child_removes_the_credentials_and_exits_130(tmp_path, how, code_expected, word):
    """Ctrl-C (SIGINT to the launcher's group) exits 130; SIGTERM to the launcher alone, as
    `timeout` or a service manager sends it, stops the children the same way and exits 143."""
    out = tmp_path / "run"
    launcher = coop(
        "run",
        "--scenario",
        "paper",
        "--duration",
        "30",  # about 15 s over the bus: under way at the signal (short may be over by then)
        "--access-control",
        "--out",
        str(out),
        "--no-progress",
        "--viewer",
        "none",
        start_new_session=True,
    )
    assert os.getpgid(launcher.pid) == launcher.pid  # its own group, as a foreground job
    kids: list[int] = []

    def all_started() -> bool:
        # Plant, two agents, dashboard; a child forked but not yet exec'd still reads "run".
        kids[:] = children_of(launcher.pid)
        return len(kids) == 4 and all(cmdline(k)[3:4] != ["run"] for k in kids)

    wait_while(launcher, all_started, "the launcher did not start its four roles", 0.2)
    roles = {cmdline(k)[3]: k for k in kids}  # [python, -m, coop.cli, ROLE, ...]
    assert sorted(roles) == ["agent", "dashboard", "plant"], roles
    configs = {
        Path(a) for k in kids for i, a in enumerate(cmdline(k)) if i and cmdline(k)[i - 1] == "--zenoh-config"
    }
    (access_dir,) = {c.parent for c in configs}  # one private directory for the run
    assert access_dir.is_dir() and access_dir.name.startswith("coop-access-"), access_dir
    assert all(os.getpgid(k) == k for k in kids)  # each child leads a group of its own
    # A fixed sleep was not enough on a loaded host: a signal before the first step left no
    # run directory to check. Watch the truth with the dashboard's own credentials instead.
    arg = flag_values(cmdline(roles["dashboard"]), "--zenoh-config", "--connect", "--run")
    wait_for_truth(arg["--connect"], arg["--run"], 500, launcher, zenoh_config=arg["--zenoh-config"])
    assert launcher.poll() is None, "the run ended before the Ctrl-C"

    sent = time.monotonic()
    if how == "ctrl-c":
        os.killpg(launcher.pid, signal.SIGINT)  # what the terminal does on Ctrl-C
    else:
        os.kill(launcher.pid, signal.SIGTERM)  # the launcher alone: it must stop its children
    code, log = finish(launcher)
    took = time.monotonic() - sent
    print(f"\n{how} -> launcher exit {code} after {took:.2f} s")
    assert code == code_expected, log
    assert log.strip().splitlines()[-1] == f"coop: {word}; the children were stopped", log
    assert [k for k in kids if alive(k)] == [], "a child outlived the launcher"
    assert not access_dir.exists(), f"credentials left behind in {access_dir}"
    # The children stopped on the forwarded signal within the launcher's grace (5 s), not on
    # its SIGKILL (which it names): the plant ended its run as "stopped" and wrote the run
    # directory, the dashboard its counters.
    assert "did not stop in time" not in log, log
    assert (out / "dashboard.json").is_file()
    m = rundir.read_metrics(out)
    assert m["end_reason"] == "stopped" and 0 < m["steps"] < 30000, (m["end_reason"], m["steps"])

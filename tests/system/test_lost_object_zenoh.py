"""A run that completes but loses the object exits 3 over Zenoh: ``coop run`` (launcher, plant
and agents as processes) and ``coop plant`` started by hand (issue 32, item 2). The box and the
cut of the run are tests/integration/test_lost_object.py's (lost at 2.800 s, cut at 2.81 s).
"""

from __future__ import annotations

from coop.results.outcome import OBJECT_LOST
from coop.runtime.session import free_port
from tests.integration.test_lost_object import SLIPPERY, check_lost
from tests.processes import HANG_GUARD_S, ROBOTS, cli, coop, finish, role_args

#: Lockstep runs at normal scheduling (coop/runtime/rt_priority.py): on a host whose cores are
#: taken (load average 30-50 here on 2026-12-24), a step waited more than the default 1 s and
#: the run stopped on a timeout fault. This test is about the exit status, not the timeout.
PATIENT = ("--timeout", "30")


def test_coop_run_over_zenoh_exits_3_with_one_sentence(tmp_path):
    out = tmp_path / "run"
    p = cli(
        "run", *SLIPPERY, *PATIENT, "--no-dashboard", "--no-progress", "--out", str(out), timeout=HANG_GUARD_S
    )
    assert p.returncode == OBJECT_LOST, p.stderr[-3000:]
    check_lost(out, p.stderr)
    check_lost(out, p.stderr, prefix="coop plant")  # the plant said it too, and exited 3 (else: "failed")
    assert "failed" not in p.stderr


def test_coop_plant_by_hand_exits_3(tmp_path):
    run, port, out = "lost-by-hand", free_port(), tmp_path / "run"
    overrides = SLIPPERY[2:]  # the friction and the cut; role_args gives the scenario
    wait = ("--startup-timeout", "120")  # a loaded host took over 20 s to start the three (2026-12-24)
    plant = coop(*role_args(run, port, "plant", "--out", str(out), *overrides, *wait, *PATIENT))
    agents = [coop(*role_args(run, port, "agent", "--robot", r, *overrides[:2], *wait)) for r in ROBOTS]
    code, log = finish(plant, 600)
    assert code == OBJECT_LOST, log[-3000:]
    check_lost(out, log, prefix="coop plant")
    assert [finish(a, 60)[0] for a in agents] == [0, 0]  # the plant ended the run as complete

"""A process dies (issue 5, section 2): safe stop, fault records, exits; torque limits.

Real processes over Zenoh on localhost, the short scenario, each test with its own run id
and port. Measured figures are printed (run with ``-s`` to see them).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import time

import numpy as np
import pytest

from bus_schema import StateMsg, TorqueMsg, keys
from coop.results import rundir
from coop.runtime.session import free_port, local_endpoint, make_config, open_session
from plant.zenoh_exchange import SILENCE_S
from tests.processes import (
    ABOVE_OTHER_RUNS,
    ENV,
    NORMAL_SCHEDULING,
    REALTIME_LOOP_ENV,
    ROBOTS,
    ROLE_WAIT,
    SCHED_FIFO_20,
    above_the_roles,
    children_of,
    cmdline,
    coop,
    finish,
    flag_values,
    freeze,
    role_args,
    session_while,
    wait_for_truth,
    wait_while,
    watching_steps,
)

#: Real time runs at a 4 ms control period: at 1 ms these 2 shared cores cannot keep up
#: (BENCHMARKS.md: 99 % of deadlines missed and the object lost), and a run that has already
#: diverged would fault on its own before the kill under test.
REALTIME_PERIOD_S = 0.004


#: Each test's watcher of the plant's steps (tests.processes.watching_steps), opened by _start
#: before the agents and closed after the test: {run id: wait(k)}.
_STEP_WATCHERS: dict = {}


@pytest.fixture(autouse=True)
def _close_watchers():
    with contextlib.ExitStack() as stack:
        _STEP_WATCHERS["stack"] = stack
        yield
    _STEP_WATCHERS.clear()


def wait_for_step(run: str, k: int) -> None:
    """Block until the plant of the run that _start started published state k of a465."""
    _STEP_WATCHERS[run](k)


def _start(tmp_path, *plant_extra, mode="lockstep", dashboard=False, roles=(), before_agents=None):
    """Plant and agents (and a dashboard) by hand; ``roles``: flags for the plant and the agents.

    A watcher of the plant's steps (:func:`wait_for_step`) is on the bus before the agents
    start, and so before the first step: a test that began to look after them was outrun by
    the 6 s run on a loaded host. ``before_agents(port, run, plant)``, if given, is called
    there too: whatever it sets up on the bus is there before the first step, since the plant
    steps only once every agent is."""
    run, port = keys.new_run_id(), free_port()
    m = ["--mode", mode, *roles]
    if mode == "realtime":
        m += ["--control-period", str(REALTIME_PERIOD_S)]
    # With a dashboard, the plant waits for it, so a dashboard slow to start is there before the fault.
    wait = ["--await-dashboard", ROLE_WAIT] if dashboard else []
    env = REALTIME_LOOP_ENV if mode == "realtime" else ENV  # the object's bounds need the bus's own latency
    plant = coop(*role_args(run, port, "plant", "--out", str(tmp_path), *m, *wait, *plant_extra), env=env)
    _STEP_WATCHERS[run] = _STEP_WATCHERS["stack"].enter_context(watching_steps(port, run, plant))
    if before_agents is not None:
        before_agents(port, run, plant)
    agents = {r: coop(*role_args(run, port, "agent", "--robot", r, *m), env=env) for r in ROBOTS}
    dash_out = str(tmp_path / "dashboard")
    dash = coop(*role_args(run, port, "dashboard", "--out", dash_out), env=env) if dashboard else None
    return run, port, plant, agents, dash


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_agent_killed_plant_brakes_and_records_the_fault(tmp_path, mode):
    # Lockstep under normal scheduling: the test, a normal process, kills at t = 2.5 s only
    # if it runs when that state comes; under the roles' SCHED_FIFO, at load 40, the kill
    # landed at t = 3.75-4.04 s, past the lift the bound below was measured in (2026-12-24).
    # Real time above another run's roles (tests.processes.ABOVE_OTHER_RUNS).
    roles = NORMAL_SCHEDULING if mode == "lockstep" else ABOVE_OTHER_RUNS
    run, port, plant, agents, _ = _start(tmp_path, mode=mode, roles=roles)
    period = REALTIME_PERIOD_S if mode == "realtime" else 0.001
    with above_the_roles():  # so that the kill lands at t = 2.5 s, whatever the host runs
        wait_for_step(run, round(2.5 / period))  # t = 2.5 s: the lift, object squeezed
        killed_at = time.time()
        agents["a465"].send_signal(signal.SIGKILL)
    code, log = finish(plant, 30)
    other_code, other_log = finish(agents["a255"], 10)
    assert finish(agents["a465"])[0] == -signal.SIGKILL
    assert code == 1, log
    assert other_code == 1 and "the plant ended the run (fault" in other_log, other_log
    m = rundir.read_metrics(tmp_path)  # the run directory is kept, with the fault in it
    (fault,) = m["faults"]
    assert fault["role"] == "agent/a465" and fault["kind"] == "agent_gone", fault
    latency_ms = (fault["detected_unix_s"] - killed_at) * 1e3
    print(f"\n{mode}: SIGKILL -> plant detection {latency_ms:.1f} ms; safe stop {m['safe_stop']}")
    # The premise of the object's bounds below: the brake began in the lift (short.toml: 2-3 s),
    # where they were measured. Beside another run the test, then at normal scheduling, killed
    # at t = 3.18 s, in the circles (0.52 mm; 2026-12-24, a36e170). Measured since: 2.5 s in
    # lockstep, 2.676 s in real time (a detection of 171.5 ms, host at load 8).
    assert 2.5 <= m["safe_stop"]["start_s"] < 3.0, m["safe_stop"]
    # Through the agent's token, before the plant's own backstop would have seen the silence
    # (real time: SILENCE_S, 250 ms; lockstep: --timeout, 1 s): "agent_gone", not "deadline"
    # or "timeout". SAFETY.md: 7 ms lockstep, 14 ms real time on a quiet host; 43.9 and
    # 63.8 ms lockstep at load 40-50 (2026-12-24), where the fixed 20 ms of real time failed
    # with two CPU hogs (the test's own clock read is late there too).
    assert 0 <= latency_ms < (SILENCE_S if mode == "realtime" else 1.0) * 1e3, latency_ms
    stop = m["safe_stop"]
    assert stop["hold_s"] == pytest.approx(1.0) and m["end_reason"] == "fault"
    # Held, not dropped nor flung, during the braked second. Measured (killed at t = 2.5 s,
    # in the lift): lockstep 0.25-0.26 mm; real time 0.24-0.25 mm (four runs, before and after
    # main's physics change b144906; the kill lands a few ms apart from run to run, and the
    # braked state with it). Bounds about 1.25x, real time's with room for that spread.
    bound_mm = 0.33 if mode == "lockstep" else 0.4
    assert stop["object_displacement_mm"] < bound_mm, stop
    assert abs(stop["object_drop_mm"]) <= stop["object_displacement_mm"] + 1e-9, stop
    truth = rundir.read_truth(tmp_path)
    rows = round(fault["time_s"] / m["control_period_s"])
    assert truth["t"].shape[0] == rows + stop["steps"]
    end = {r: truth[f"{r}.force_normal"][-50:] for r in ROBOTS}
    assert all(np.all(f > 1.0) for f in end.values()), "the object is no longer squeezed"
    assert all(np.abs(truth[f"{r}.qdot"][-1]).max() < 0.05 for r in ROBOTS)  # braked to rest


def test_launcher_exits_non_zero_with_one_sentence_when_an_agent_is_killed(tmp_path):
    out = tmp_path / "run"
    # The paper's first 30 s (about 15 s over the bus): still under way when the agent is
    # killed, where the short scenario may already be over (3-5 s over the bus, BENCHMARKS.md,
    # "Current figures").
    launcher = coop(
        "run", "--scenario", "paper", "--duration", "30", "--out", str(out), "--no-progress", "--no-dashboard"
    )
    pids: dict[str, int] = {}  # "plant", "a465"

    def found() -> bool:
        for pid in children_of(launcher.pid):
            argv = cmdline(pid)
            if argv[3:4] == ["plant"]:
                pids["plant"] = pid
            elif argv[3:4] == ["agent"] and "a465" in argv:
                pids["a465"] = pid
        return len(pids) == 2

    wait_while(launcher, found, f"no plant or no agent a465 among the launcher's children: {pids}", 0.2)
    plant = flag_values(cmdline(pids["plant"]), "--listen", "--run")
    wait_for_truth(plant["--listen"], plant["--run"], 500, launcher)  # the run is under way
    agent_pid = pids["a465"]
    os.kill(agent_pid, signal.SIGKILL)
    code, log = finish(launcher, 60)
    assert code == 1, log
    last = log.strip().splitlines()[-1]
    assert last.startswith("coop: error: the run stopped on a fault of agent/a465 (agent_gone)"), log
    assert "braked" in last and str(out) in last
    assert (out / rundir.TRUTH).is_file() and rundir.read_metrics(out)["faults"]


def test_an_agent_dead_before_the_first_step_stops_the_launched_run(tmp_path):
    """Under `coop run` the roles wait for each other as long as they start (LAUNCH_STARTUP_S,
    600 s: on a loaded host a start-up took longer than the 30 s of a hand-started role), so
    the launcher must see an agent die before the run has started: the plant would wait for
    it in vain. Killed as soon as it is forked, long before its imports are done."""
    launcher = coop(
        "run", "--scenario", "short", "--out", str(tmp_path / "run"), "--no-progress", "--no-dashboard"
    )
    agent = None
    while agent is None and launcher.poll() is None:
        agent = next((k for k in children_of(launcher.pid) if "a465" in cmdline(k)), None)
        time.sleep(0.005)
    assert agent is not None, "the launcher ended before it started agent a465"
    os.kill(agent, signal.SIGKILL)
    code, log = finish(launcher, 120)  # not the 600 s the plant would wait
    assert code == 1, log
    last = log.strip().splitlines()[-1]
    # Before the first step (the launcher saw no truth yet): the launcher names the agent; had
    # the run started on a fast host, the plant records the fault itself.
    assert "agent a465 (status -9)" in last or "fault of agent/a465 (agent_gone)" in last, log


def test_agents_exit_within_a_second_when_the_plant_is_killed(tmp_path):
    """The agents (SCHED_FIFO) exit within a second of the plant's SIGKILL; the dashboard sees
    the plant go within that second too (dashboard.json's "end_seen_unix_s"), and exits 1. Its
    exit itself is not bounded: niced, it yields the cores to everyone, and on a loaded host
    writing what it recorded took it more than 5 s."""
    run, port, plant, agents, dash = _start(tmp_path, dashboard=True)
    wait_for_step(run, 1000)
    plant.kill()
    killed, killed_unix_s = time.monotonic(), time.time()
    exits = {}
    while len(exits) < 2 and time.monotonic() - killed < 5:
        for name, p in agents.items():
            if name not in exits and p.poll() is not None:
                exits[name] = time.monotonic() - killed
        time.sleep(0.005)
    for name, p in [*agents.items(), ("dashboard", dash)]:
        code, log = finish(p, 5 if name in agents else 120)
        assert code == 1 and "plant went away" in log, log
    stats = json.loads((tmp_path / "dashboard" / "dashboard.json").read_text())
    exits["dashboard (saw it)"] = stats["end_seen_unix_s"] - killed_unix_s
    print(f"\nplant SIGKILL -> {', '.join(f'{n} {t * 1e3:.0f} ms' for n, t in exits.items())}")
    assert len(exits) == 3 and max(exits.values()) < 1.0, exits
    assert finish(plant)[0] == -signal.SIGKILL


def test_forged_torques_are_clipped_or_rejected_never_nan(tmp_path):
    """An intruder (no access control) answers every a465 state first with a huge torque,
    or with a NaN one: the plant clips the first, rejects the second, applies no NaN. The roles
    run under normal scheduling, so that the intruder can win the race. It is on the bus
    before the agents start (a loaded host's 0.5 s run was otherwise over before its session
    had connected)."""
    sent = {"huge": 0, "nan": 0}
    subs: list = []
    with contextlib.ExitStack() as stack:

        def intruder(port: int, run: str, plant) -> None:
            s = session_while(plant, local_endpoint(port), stack)
            pub = s.declare_publisher(keys.torque(run, "a465"))

            def on_state(sample):
                msg = StateMsg.decode(sample.payload.to_bytes(), key=keys.state(run, "a465"))
                kind = "nan" if msg.seq % 2 else "huge"
                tau = np.full(3, np.nan) if kind == "nan" else np.array([1e6, -1e6, 1e9])
                pub.put(TorqueMsg(seq=msg.seq, tau=tau, compute_s=0.0).encode())
                sent[kind] += 1

            subs.append(s.declare_subscriber(keys.state(run, "a465"), on_state))

        _, _, plant, agents, _ = _start(
            tmp_path, "--duration", "0.5", roles=NORMAL_SCHEDULING, before_agents=intruder
        )
        code, log = finish(plant)
        results = [finish(a) for a in agents.values()]  # they end on its "complete"
        subs.clear()
    m = rundir.read_metrics(tmp_path)
    truth = rundir.read_truth(tmp_path)
    tau = truth["a465.tau"]
    print(
        f"\nforged: sent {sent}; plant exit {code}; clipped {m['robots']['a465']['torque_clipped']}, "
        f"rejected non-finite {m['bus_rejects']['non_finite']}, "
        f"duplicates {m['bus_rejects']['duplicate_seq']}"
    )
    assert sent["huge"] > 50 and sent["nan"] > 50
    assert np.all(np.isfinite(tau))
    assert np.all(np.abs(tau) <= np.array([200, 200, 100]) + 1e-12)
    assert m["bus_rejects"]["non_finite"] > 0  # the NaN ones never got past the decoder
    assert m["robots"]["a465"]["torque_clipped"] > 0  # the huge ones that won the race
    assert m["robots"]["a255"]["torque_clipped"] == 0
    # The run completes: a clipped or rejected torque is no fault, and the agents end with
    # the plant's "complete".
    assert code == 0, log
    assert [c for c, _ in results] == [0, 0], results


def test_frozen_agent_in_lockstep_is_a_timeout_fault(tmp_path):
    """SIGSTOP, not SIGKILL: the agent's liveliness token stays (its lease is 10 s), so only
    the plant's watchdog can see it. The plant waits for torques in ``recv()``, which has no
    timeout; the watchdog wakes it once a reply is ``--timeout`` overdue (checked every
    plant.zenoh_exchange.WATCHDOG_S = 50 ms). Fault kind "timeout", every arm braked."""
    run, port, plant, agents, _ = _start(
        tmp_path, "--timeout", "0.5", roles=SCHED_FIFO_20
    )  # the delay is bounded
    wait_for_step(run, 2500)  # t = 2.5 s: the lift, object squeezed
    frozen_at = time.time()
    agents["a465"].send_signal(signal.SIGSTOP)
    try:
        code, log = finish(plant, 30)
    finally:
        agents["a465"].send_signal(signal.SIGCONT)
    frozen_code, frozen_log = finish(agents["a465"], 10)
    other_code, other_log = finish(agents["a255"], 10)
    assert code == 1, log
    # Both agents end with status 1: the other on the plant's fault end; the frozen one,
    # resumed, on that end or on the plant's departure, whichever it reads first.
    assert other_code == 1 and "the plant ended the run (fault" in other_log, other_log
    assert frozen_code == 1 and (
        "the plant ended the run (fault" in frozen_log or "plant went away" in frozen_log
    ), frozen_log
    m = rundir.read_metrics(tmp_path)
    (fault,) = m["faults"]
    assert fault["role"] == "agent/a465" and fault["kind"] == "timeout", fault
    delay_s = fault["detected_unix_s"] - frozen_at
    print(f"\nSIGSTOP -> timeout fault after {delay_s * 1e3:.0f} ms, waited {fault['waited_s'] * 1e3:.0f} ms")
    # The plant waited the timeout, plus at most one watchdog period and its own wake-up.
    # Timed from the state's publication by the plant, not from the test's SIGSTOP: beside
    # another SCHED_FIFO run the state of the step in flight went out 4.4 ms before this
    # test's clock read (detected 495.6 ms after it; benchmarks/stress, 2026-12-24, 0e158c7).
    assert 0.5 <= fault["waited_s"] < 0.5 + 0.05 + 0.25, fault
    # And from the SIGSTOP at most that: the state it waited on went out around the SIGSTOP.
    assert delay_s < 0.5 + 0.05 + 0.25, delay_s
    assert m["end_reason"] == "fault" and m["safe_stop"]["hold_s"] == pytest.approx(1.0)


def test_an_agent_whose_plant_never_appears_exits_1_with_one_sentence():
    """A router is up but no plant joins the run: the agent's main thread blocks in recv() for
    its states, and a timer ends the wait when no plant appeared within --startup-timeout.
    (With no router at all, the session cannot open and the agent exits 2 with Zenoh's
    reason, as any role does with a wrong endpoint.)"""
    run, port = keys.new_run_id(), free_port()
    argv = role_args(run, port, "agent", "--robot", "a465")
    argv[argv.index("--startup-timeout") + 1] = "1.5"
    token_at: list[float] = []
    with open_session(make_config(listen=[local_endpoint(port)])) as router:  # a router, no plant
        # The agent's timer starts once its token is out; its imports before that took 2 s
        # on a quiet host and 17 s beside another run, so the wait is timed from the token.
        watch = router.liveliness().declare_subscriber(
            keys.alive(run, keys.agent_role("a465")), lambda sample: token_at.append(time.monotonic())
        )
        code, log = finish(coop(*argv), 120)
        exited = time.monotonic()
        del watch
    assert code == 1, log
    assert f"no plant on run {run} after 1.5 s" in log, log
    assert log.strip().count("\n") == 0, log  # one line, no traceback
    assert token_at, "the agent's token never reached the router"
    waited = exited - token_at[0]
    print(f"\nagent: token -> exit {waited:.2f} s (--startup-timeout 1.5)")
    # At least the 1.5 s; and not role_args' 600 s, which it would wait had the flag been
    # lost (token to exit: 2.23 s at load 40, 2026-12-24; the exit itself takes a while there).
    assert 1.5 - 0.05 <= waited < 20.0, waited


def test_realtime_agent_frozen_briefly_is_held_then_skips_to_the_newest_state(tmp_path):
    """End to end of the real-time hold (the units are in tests/integration/test_realtime_hold.py): agent
    a465 is stopped (SIGSTOP) for 100 ms, less than SILENCE_S (250 ms), during the lift. The
    plant holds its latest torque (about 25 periods of 4 ms: one run of identical rows of what
    that torque carried, the agent's qdot_hat, in truth.npz), plus its horizon's change of the
    feedforward (agents/feedforward.py: the applied torque moves on through the hold), no
    fault; once resumed, the agent finds the states of the pause queued and skips to the
    newest one; the run completes."""
    run, port, plant, agents, _ = _start(tmp_path, mode="realtime", roles=ABOVE_OTHER_RUNS)
    with above_the_roles():  # the freeze lands in the lift, whatever the host runs
        wait_for_step(run, round(2.5 / REALTIME_PERIOD_S))
        stopped_s = freeze(agents["a465"], 0.1)
    code, log = finish(plant, 60)
    # The premise: a stop well under SILENCE_S (250 ms), whatever else runs on the host.
    assert stopped_s < 0.15, stopped_s
    results = {r: finish(a, 10) for r, a in agents.items()}
    assert code == 0, log
    assert [c for c, _ in results.values()] == [0, 0], results
    m = rundir.read_metrics(tmp_path)
    assert m["faults"] == [] and m["steps"] == 1500
    skipped = int(re.search(r"\((\d+) stale states skipped\)", results["a465"][1]).group(1))
    # From 0.5 s before the pause: the first 50 rows of a run are equal too, the arm at rest
    # at its start (the same in lockstep).
    truth = rundir.read_truth(tmp_path)
    start = round(2.0 / REALTIME_PERIOD_S)
    est, tau = truth["a465.qdot_est"][start:], truth["a465.tau"][start:]
    same = np.all(est[1:] == est[:-1], axis=1)  # a row equal to the one before: a held torque
    runs = "".join("1" if s else "0" for s in same)
    longest = max(len(run_) for run_ in runs.split("0"))
    first = runs.index("1" * longest) + 1  # the held rows: est[first : first + longest + 1]
    held_tau = tau[first : first + longest + 1]
    assert np.abs(held_tau - held_tau[0]).max() > 1e-6  # the horizon moved the held torque on
    miss = m["deadline_miss"]["per_robot"]
    print(
        f"\nrealtime SIGSTOP 100 ms: a465 skipped {skipped} states, longest hold {longest} rows, "
        f"misses {miss}, late {m['deadline_miss']['late']}, object held {m['object_held']}"
    )
    assert longest >= 20, longest  # 100 ms / 4 ms = 25 periods, less the wake-up of SIGCONT
    assert miss["a465"] >= longest
    assert skipped >= 15, skipped  # most of the ~25 states queued during the pause

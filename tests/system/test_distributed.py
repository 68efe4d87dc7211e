"""Integration tests of the distributed runtime: real processes, real Zenoh on localhost.

Every test uses its own run id and its own free port (tests/processes.py). The short scenario
over Zenoh takes about 10 s on 2 shared cores; the hand-started runs are cut to a fraction of
a second with --duration.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from agents.process import agent_keys
from bus_schema import keys
from coop.results import outcome, rundir
from coop.runtime.session import free_port, local_endpoint
from tests.processes import (
    HANG_GUARD_S,
    ROBOTS,
    ROLE_WAIT,
    coop,
    finish,
    role_args,
    session_while,
    wait_for_steps,
)


@pytest.fixture(scope="module")
def zenoh_short(tmp_path_factory):
    """One `coop run` of the short scenario over Zenoh (lockstep), shared by two tests."""
    out = tmp_path_factory.mktemp("zenoh-short")
    code, log = finish(coop("run", "--scenario", "short", "--out", str(out), "--no-progress"))
    return out, code, log


def test_short_scenario_end_to_end_over_zenoh(zenoh_short):
    out, code, log = zenoh_short
    assert code == 0, log
    for name in (rundir.METRICS, rundir.TRUTH, rundir.SCENARIO):
        assert (out / name).is_file()
    m = rundir.read_metrics(out)
    assert m["transport"] == "zenoh" and m["mode"] == "lockstep"
    assert m["steps"] == 6000 and m["object_held"] is True
    pids = [m["plant_pid"], *(m["robots"][r]["pid"] for r in ROBOTS), m["dashboard_pid"]]
    assert len(set(pids)) == len(pids), pids
    assert os.getpid() not in pids and m["launcher_pid"] not in pids
    assert all(p > 0 for p in pids)
    assert sum(m["bus_rejects"].values()) == 0
    assert m["latency_us"]["p50"] > 0
    # A lockstep simulation leaves the host's scheduler alone unless --rt-priority asks.
    assert m["plant_rt_priority"] == 0 and "SCHED_FIFO" not in log, log


def test_inproc_and_zenoh_lockstep_are_bit_identical(zenoh_short, tmp_path):
    from coop.launch.inproc import run_inproc
    from coop.scenario import load_scenario

    out, code, log = zenoh_short
    assert code == 0, log
    run_inproc(load_scenario(out / rundir.SCENARIO), tmp_path)
    a, b = rundir.read_truth(tmp_path), rundir.read_truth(out)
    assert a.keys() == b.keys()
    different = [k for k in a if not np.array_equal(a[k], b[k])]
    assert different == []


def test_two_runs_side_by_side_never_mix(zenoh_short, tmp_path):
    """Two `coop run --scenario short` at the same time on the same host, each with its own
    port and run directory (and, from the launcher, its own run id): each one's truth.npz is
    bit-identical to the solo run of the module's fixture. A state or torque of one run
    reaching the other would change its numbers, or stall its lockstep."""
    out, code, log = zenoh_short
    assert code == 0, log
    ports = [free_port(), free_port()]
    while ports[1] == ports[0]:
        ports[1] = free_port()
    runs = [
        coop(
            "run",
            "--scenario",
            "short",
            "--port",
            str(port),
            "--out",
            str(tmp_path / f"run{i}"),
            "--no-progress",
            "--no-dashboard",
        )
        for i, port in enumerate(ports)
    ]
    results = [finish(p) for p in runs]
    assert [c for c, _ in results] == [0, 0], results
    solo = rundir.read_truth(out)
    for i in range(2):
        side = rundir.read_truth(tmp_path / f"run{i}")
        assert side.keys() == solo.keys()
        assert [k for k in solo if not np.array_equal(solo[k], side[k])] == [], i


def test_agent_code_subscribes_to_its_own_data_key_only():
    run = keys.new_run_id()
    for robot, other in (("a465", "a255"), ("a255", "a465")):
        declared = agent_keys(run, robot)
        assert declared["data"] == [keys.state(run, robot)]
        every = [k for ks in declared.values() for k in ks]
        assert not any(other in k for k in every), every
        assert not any("*" in k for k in every), every  # no wildcard could catch the other's


def test_an_agent_session_receives_nothing_of_the_other_robot(tmp_path):
    """A session subscribed like agent a465 sees only a465 (and run-wide) traffic, while a
    wildcard spy proves that a255's traffic did flow on the same router.

    The agents start once the spies are subscribed, and the plant steps only once every agent
    is there: with all started together, a loaded host's 0.3 s run was over before the test's
    session had connected (its open then timed out on a closed port)."""
    run, port = keys.new_run_id(), free_port()
    plant = coop(*role_args(run, port, "plant", "--duration", "0.3", "--out", str(tmp_path)))
    like_a465, spy, lock = [], [], threading.Lock()
    with contextlib.ExitStack() as scope:
        s = session_while(plant, local_endpoint(port), scope)

        def collect(into):
            return lambda sample: (lock.acquire(), into.append(str(sample.key_expr)), lock.release())

        subs = [
            s.declare_subscriber(k, collect(like_a465))
            for k in agent_keys(run, "a465")["data"] + agent_keys(run, "a465")["control"]
        ]
        subs.append(s.declare_subscriber(f"coop/{run}/**", collect(spy)))
        agents = [coop(*role_args(run, port, "agent", "--robot", r)) for r in ROBOTS]
        results = [finish(p) for p in (plant, *agents)]
        time.sleep(0.2)
    del subs
    assert all(code == 0 for code, _ in results), results
    assert any("a255" in k for k in spy), "the spy saw no a255 traffic at all"
    assert like_a465 and not any("a255" in k for k in like_a465)
    assert set(like_a465) <= {keys.state(run, "a465"), keys.end(run)}


@pytest.mark.parametrize("plant_first", [False, True], ids=["agents-first", "plant-first"])
def test_start_order_does_not_matter(tmp_path, plant_first):
    run, port = keys.new_run_id(), free_port()
    # The plant waits for the dashboard: a 0.2 s run is otherwise over before a dashboard on a
    # loaded host has opened its session, and the dashboard then times out on a closed port.
    plant_argv = role_args(
        run, port, "plant", "--duration", "0.2", "--out", str(tmp_path), "--await-dashboard", ROLE_WAIT
    )
    start_plant = lambda: coop(*plant_argv)  # noqa: E731
    procs = [start_plant()] if plant_first else []
    procs += [coop(*role_args(run, port, "agent", "--robot", r)) for r in ROBOTS]
    procs.append(coop(*role_args(run, port, "dashboard")))
    if not plant_first:
        time.sleep(1.5)  # the agents are up and retrying before the plant listens
        procs.insert(0, start_plant())
    results = [finish(p) for p in procs]
    assert [code for code, _ in results] == [0] * len(procs), results
    assert rundir.read_metrics(tmp_path)["steps"] == 200


def test_the_plant_awaits_a_late_dashboard(tmp_path):
    """`--await-dashboard S`: the plant holds its first step until a dashboard can record (its
    token comes after its start-up), so even one started 3 s after the others sees every step
    from k = 0. Without the wait, this 0.5 s run is over long before the dashboard is up."""
    run, port = keys.new_run_id(), free_port()
    dash_out = tmp_path / "dash"
    plant_flags = ("--duration", "0.5", "--out", str(tmp_path), "--await-dashboard", ROLE_WAIT)
    plant = coop(*role_args(run, port, "plant", *plant_flags))
    agents = [coop(*role_args(run, port, "agent", "--robot", r)) for r in ROBOTS]
    time.sleep(3.0)
    assert plant.poll() is None  # still waiting: the agents alone do not start it
    dashboard = coop(*role_args(run, port, "dashboard", "--out", str(dash_out), "--viewer", "none"))
    results = [finish(p) for p in (plant, *agents, dashboard)]
    assert [code for code, _ in results] == [0] * 4, results
    assert "no dashboard ready" not in results[0][1]
    stats = json.loads((dash_out / "dashboard.json").read_text())
    assert stats["received"]["truth"] == 50 and stats["logged_samples"] == 50  # k = 0, 10, ..., 490


def test_agent_exits_within_a_second_when_the_plant_dies(tmp_path):
    run, port = keys.new_run_id(), free_port()
    # The paper's first 30 s (about 15 s over the bus): still under way when the plant dies
    # (the short scenario's 6 s may be over by then: 3-5 s over the bus, BENCHMARKS.md, "Current figures").
    longer = ("--scenario", "paper", "--duration", "30")
    plant = coop(*role_args(run, port, "plant", "--out", str(tmp_path), *longer))
    agents = [coop(*role_args(run, port, "agent", "--robot", r, *longer)) for r in ROBOTS]
    wait_for_steps(port, run, 500, plant)  # the run is under way
    assert plant.poll() is None and all(a.poll() is None for a in agents)
    plant.kill()
    killed = time.monotonic()
    for a in agents:
        code, log = finish(a, timeout=5)
        assert code == 1 and "plant went away" in log, log
    assert time.monotonic() - killed < 1.5  # 1 s promised, plus the reading of the pipes
    finish(plant)


def test_oracle_is_refused_over_the_bus():
    run, port = keys.new_run_id(), free_port()
    code, log = finish(coop(*role_args(run, port, "agent", "--robot", "a465", "--velocity", "oracle")))
    assert code == 2 and "oracle" in log and "Traceback" not in log


@pytest.mark.slow
def test_paper_scenario_over_zenoh(tmp_path):
    # A hang guard for 90 000 lockstep steps: under the stress harness's 1-3 ms on every put,
    # the delays alone add 360 s, and beside another run the 900 s once allowed was overrun
    # (2026-12-25, 0c9487e).
    code, log = finish(
        coop("run", "--scenario", "paper", "--out", str(tmp_path), "--no-progress"), 3 * HANG_GUARD_S
    )
    assert code == 0, log
    m = rundir.read_metrics(tmp_path)
    assert m["steps"] == 90000 and m["object_held"] is True and m["faults"] == []


def test_realtime_mode_completes_and_reports_deadlines(tmp_path):
    """Real time on the short scenario at a 4 ms period: the run completes, and
    metrics.json reports the deadline misses (count and ratio) and the state-to-torque
    latency percentiles. Holding the object is not asserted: on 2 shared cores the agents
    may miss most deadlines (the zero-order hold then applies older torques)."""
    out = tmp_path / "rt"
    # 4 ms: at 1 ms these 2 cores cannot keep up in real time (BENCHMARKS.md).
    code, log = finish(
        coop(
            "run",
            "--scenario",
            "short",
            "--mode",
            "realtime",
            "--control-period",
            "0.004",
            "--out",
            str(out),
            "--no-progress",
            "--no-dashboard",
        ),
    )
    # 3: completed, the object lost (outcome.OBJECT_LOST), which this test does not bound: under
    # the stress harness's 1-3 ms a put the box was lost with every reply late (2026-12-24).
    assert code in (0, outcome.OBJECT_LOST), log
    m = rundir.read_metrics(out)
    assert m["mode"] == "realtime" and m["run_complete"] is True
    assert (code == outcome.OBJECT_LOST) == (m["object_lost_s"] is not None), (code, m["object_lost_s"])
    miss = m["deadline_miss"]
    print(f"\nreal time at 4 ms: deadline misses {miss}, latency {m['latency_us']}")
    assert m["steps"] == 1500 and miss["deadline_s"] == pytest.approx(0.002)  # default: T / 2
    assert miss["count"] == sum(miss["per_robot"].values())
    assert miss["ratio"] == pytest.approx(miss["count"] / (m["steps"] * len(ROBOTS)))
    # Every late reply was a miss first (counted when it came in, after its deadline).
    assert all(0 <= miss["late"][r] <= miss["per_robot"][r] for r in ROBOTS), miss
    # Measured 0.2 % and 2.3 % (two runs, 6 and 68 of 3000 replies), and 18.3 % in the CI run of e8b8718
    # (2026-12-17) on a host at load 5: a wall-clock figure on shared cores, so the bound is loose; it guards
    # against a systematic loss, e.g. agents that answer every state too late (about 100 %), or a hold that
    # never takes the newest reply.
    # Injected bus latency (COOP_NET_DELAY_MS, the stress harness's bus-delay condition, or
    # flags) is in the run's own metrics: a round trip it makes longer than the deadline is
    # late by construction (1-3 ms a hop gave 100 % late, correctly reported, 2026-12-24).
    net = m.get("net_faults") or {"delay_ms": 0.0, "jitter_ms": 0.0, "kinds": []}
    hops = sum(k in net["kinds"] for k in ("state", "torque"))
    added_min_us = 1e3 * (net["delay_ms"] - net["jitter_ms"]) * hops
    added_mean_us = 1e3 * net["delay_ms"] * hops
    lat = m["latency_us"]
    if added_min_us >= miss["deadline_s"] * 1e6:
        assert miss["ratio"] > 0.9 and lat["p50"] > added_min_us, (miss, lat)
        return
    assert miss["ratio"] < 0.5, miss
    # Measured p50 826 us, p99 4149 us, max 6666 us (2026-12-17, e8b8718, the suite running on a loaded host):
    # the tail is the host's, so only the median is bounded, by the deadline (2000 us) plus the plant's poll:
    # most torques come in by it. A round trip with an agent's step cannot take under 100 us (lockstep: about
    # 400 us, BENCHMARKS.md).
    assert 100 < lat["p50"] < 2000 + 300 + added_mean_us, lat
    assert lat["p50"] <= lat["p99"] <= lat["max"], lat
    assert np.isfinite(rundir.read_truth(out)["a465.tau"]).all()
    from coop.runtime import rt_priority

    if _fifo_allowed():  # the plant ran under SCHED_FIFO (coop/runtime/rt_priority.py), and the agents
        assert m["plant_rt_priority"] == rt_priority.DEFAULT_PRIORITY
        assert log.count(f"SCHED_FIFO priority {rt_priority.DEFAULT_PRIORITY}") == len(ROBOTS), log
    else:
        assert m["plant_rt_priority"] == 0 and "normal scheduling" in log


def _fifo_allowed() -> bool:
    probe = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


def test_a_torque_delay_is_the_same_over_zenoh_as_in_process(tmp_path):
    """scenario torque_delay_periods is applied by the plant loop, whatever the transport:
    lockstep over Zenoh equals in process bit for bit with d = 3 as with d = 0."""
    from coop.launch.inproc import run_inproc
    from coop.scenario import load_scenario

    out = tmp_path / "zenoh"
    code, log = finish(
        coop(
            "run",
            "--scenario",
            "short",
            "--duration",
            "0.5",
            "--set",
            "torque_delay_periods=3",
            "--out",
            str(out),
            "--no-progress",
            "--no-dashboard",
        ),
    )
    assert code == 0, log
    scenario = load_scenario(out / rundir.SCENARIO)
    assert scenario.torque_delay_periods == 3
    run_inproc(scenario, tmp_path / "inproc", stop_after_s=0.5)
    a, b = rundir.read_truth(tmp_path / "inproc"), rundir.read_truth(out)
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []
    tau = b["a465.tau"]
    assert np.array_equal(tau[1], tau[0]) and np.array_equal(tau[3], tau[0])  # step-0 torque held

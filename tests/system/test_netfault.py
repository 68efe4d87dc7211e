"""Network faults injected in the bus layer (coop/runtime/netfault.py): seeded loss, delay, jitter."""

from __future__ import annotations

import os
import re
import threading
import time

import numpy as np
import pytest

from coop.errors import ConfigError
from coop.results import rundir
from coop.runtime.netfault import NetFaults
from tests.processes import ABOVE_OTHER_RUNS, HANG_GUARD_S, cli


class FakePublisher:
    def __init__(self):
        self.got, self.at, self.lock = [], [], threading.Lock()

    def put(self, payload) -> None:
        with self.lock:
            self.got.append(payload)
            self.at.append(time.perf_counter())


def test_loss_is_seeded_and_near_its_probability():
    n = 20000
    runs = []
    for seed in (0, 0, 1):
        pub = FakePublisher()
        wrapped = NetFaults(loss=0.01, kinds=("torque",), seed=seed).wrap(pub, "torque", "a465")
        for i in range(n):
            wrapped.put(i)
        runs.append(pub.got)
    assert runs[0] == runs[1]  # same seed, same drops
    assert runs[0] != runs[2]
    lost = n - len(runs[0])
    assert 0.01 * n - 4 * np.sqrt(0.01 * n) < lost < 0.01 * n + 4 * np.sqrt(0.01 * n), lost


def test_unchosen_kinds_are_untouched():
    pub = FakePublisher()
    f = NetFaults(loss=0.5, kinds=("torque",))
    assert f.wrap(pub, "state", "a465") is pub and f.wrap(pub, "diag", "a465") is pub


def test_delay_and_jitter_are_within_bounds():
    pub = FakePublisher()
    wrapped = NetFaults(delay_s=0.002, jitter_s=0.001, kinds=("state",)).wrap(pub, "state", "a")
    sent = []
    for i in range(200):
        sent.append(time.perf_counter())
        wrapped.put(i)
        time.sleep(0.0005)
    time.sleep(0.05)
    assert sorted(pub.got) == list(range(200))
    delays = np.array([pub.at[pub.got.index(i)] - sent[i] for i in range(200)])
    assert delays.min() >= 0.001 - 1e-4  # never earlier than delay - jitter
    assert 0.0015 < np.median(delays) < 0.004  # about 2 ms; the thread adds its wake-up time
    assert np.ptp(delays) > 0.0008  # the jitter is there


@pytest.mark.parametrize(
    "kw",
    [
        dict(loss=1.0),
        dict(loss=-0.1),
        dict(delay_s=-1e-3),
        dict(delay_s=1e-3, jitter_s=2e-3),
        dict(kinds=("bogus",)),
    ],
)
def test_bad_settings_are_config_errors(kw):
    with pytest.raises(ConfigError):
        NetFaults(**{"kinds": ("state",), **kw})


def coop_run(*argv, timeout=HANG_GUARD_S):
    return cli("run", "--scenario", "short", "--no-progress", "--no-dashboard", *argv, timeout=timeout)


def test_loss_in_lockstep_and_kinds_missing_are_refused(tmp_path):
    for argv in (
        ["--net-loss", "0.01", "--net-keys", "torque"],
        ["--net-delay-ms", "2"],
        ["--mode", "realtime", "--net-loss", "0.01", "--net-keys", "tau"],
    ):
        p = coop_run("--out", str(tmp_path / "x"), *argv)
        assert p.returncode == 2 and "Traceback" not in p.stderr and "--net-" in p.stderr, p.stderr


def test_delay_in_lockstep_does_not_change_the_numbers(tmp_path):
    """Lockstep waits for every message: a delayed one changes the wall time only."""
    from coop.launch.inproc import run_inproc
    from coop.scenario import load_scenario

    out = tmp_path / "delayed"
    p = coop_run(
        "--out",
        str(out),
        "--duration",
        "0.5",
        "--net-delay-ms",
        "2",
        "--net-jitter-ms",
        "1",
        "--net-keys",
        "state,torque,diag,truth",
    )
    assert p.returncode == 0, p.stderr
    m = rundir.read_metrics(out)
    assert m["net_faults"]["counts"]["state"]["delayed"] == 2 * 500  # both robots, every step
    assert m["latency_us"]["p50"] > 3000  # 2 ms each way on state and torque
    run_inproc(load_scenario(out / rundir.SCENARIO), tmp_path / "inproc", stop_after_s=0.5)
    a, b = rundir.read_truth(tmp_path / "inproc"), rundir.read_truth(out)
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []


def realtime_until_held(
    tmp_path,
    scenario: str,
    timeout: float,
    *extra: str,
    timing=("--control-period", "0.004", "--deadline", "0.0039"),
):
    """``coop run`` in real time (by default at T = 4 ms, torque due 3.9 ms into the step), 1 %
    loss and 2 +- 1 ms delay on the torques (seed 0), up to two attempts: (out, process,
    metrics) of the first that completes with the object held; the test fails if both fail,
    with both reasons.

    Why a second attempt: a real-time run measures the machine as much as the code, and on
    2 shared cores a stall of another job can take tens of ms at once. A retry is printed
    (pytest -s, or the captured output of a failure), so that retries are counted, not hidden.
    """
    failures = []
    for attempt in range(2):
        out = tmp_path / f"rt{attempt}"
        p = cli(
            "run",
            "--scenario",
            scenario,
            "--no-progress",
            "--no-dashboard",
            "--out",
            str(out),
            "--mode",
            "realtime",
            *ABOVE_OTHER_RUNS,  # above another run's roles, at 20 by default
            *timing,
            *extra,
            "--net-loss",
            "0.01",
            "--net-delay-ms",
            "2",
            "--net-jitter-ms",
            "1",
            "--net-keys",
            "torque",
            "--net-seed",
            "0",
            timeout=timeout,
        )
        m = rundir.read_metrics(out) if (out / rundir.METRICS).is_file() else {}
        if p.returncode == 0 and m.get("object_held") is True:
            return out, p, m
        failures.append((p.returncode, m.get("object_lost_s"), m.get("robots"), p.stderr[-1500:]))
        print(
            f"realtime_until_held: attempt {attempt + 1} of {scenario} failed, retrying: {failures[-1][:2]}"
        )
    pytest.fail(f"both real-time runs failed: {failures}")


def test_realtime_with_loss_delay_and_jitter_keeps_the_object(tmp_path):
    """Short scenario in real time at T = 4 ms, 1 % loss and 2 +- 1 ms delay on the torques
    (agent -> plant), torque due 3.9 ms into the step: the run completes, the object is held.
    (At T = 1 ms this machine cannot keep up in real time even without faults; with the same
    delay on the states as well, i.e. 4 ms more round trip, the object is lost; see SAFETY.md.)

    A real-time run measures the machine too: on 2 cores that another job loads (load
    average 5), one run in three lost the object. So the run gets a second attempt, and
    the test fails only if both fail; the first failure is reported in the assertion of
    the second.
    """
    out, p, m = realtime_until_held(tmp_path, "short", 120)
    assert m["mode"] == "realtime" and m["steps"] == 1500
    assert m["latency_us"]["p50"] > 2000  # the delay was applied (clean: about 1 ms)
    assert m["net_faults"]["kinds"] == ["torque"]
    assert np.isfinite(rundir.read_truth(out)["a465.tau"]).all()


def test_realtime_at_1khz_with_loss_delay_and_jitter_keeps_the_object(tmp_path):
    """Issue 10's fault target, shortened: the short scenario in real time at the paper's
    T = 1 ms with the paper's gains, torque due 0.9 ms into the step, 1 % loss and 2 +- 1 ms
    delay on the torques: the run completes and the object is held. (The 90 s paper run of
    the same settings is in BENCHMARKS.md.)

    Its premise is two cores: on one (the stress harness's one-core, ``taskset -c 0``) the 6 s
    run took 7.37 s of wall time and lost the box, 2 of 2 attempts (2026-12-24, 1cc0f0f), where
    the same 1 kHz without the faults (test_stalls) and these faults at 4 ms held: the plant,
    two agents and their delay lines on one core cannot hold 1 ms with 2 +- 1 ms more."""
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("1 kHz real time with 2 +- 1 ms delay needs two cores; this process may use one")
    out, p, m = realtime_until_held(tmp_path, "short", 120, timing=("--deadline", "0.0009"))
    assert m["mode"] == "realtime" and m["steps"] == 6000 and m["control_period_s"] == 0.001
    assert m["latency_us"]["p50"] > 2000  # the 2 ms delay was applied to the torques
    assert m["deadline_miss"]["deadline_s"] == 0.0009
    assert np.isfinite(rundir.read_truth(out)["a465.tau"]).all()


#: K_R / 4 of the paper's gains: what the paper scenario needs to keep the object in real time
#: at T = 4 ms over a bus with 2 +- 1 ms delay (STUDIES.md, delay: the paper's K_R tolerates
#: about 5 ms of total loop delay, K_R / 4 about four times that).
REALTIME_GAINS = (
    "--set",
    "robots[0].gains.K_R=[20.0, 20.0, 20.0]",
    "--set",
    "robots[1].gains.K_R=[10.0, 5.0, 10.0]",
)


@pytest.mark.slow
def test_paper_scenario_in_real_time_with_loss_and_delay_keeps_the_object(tmp_path):
    """The issue's target: the paper scenario (90 s) in real time, 1 % loss and 2 +- 1 ms delay
    on the torques, completes with the object held. T = 4 ms (1 ms is out of reach in real time
    on these 2 cores), torque due 3.9 ms into the step, K_R / 4, plant and agents under
    SCHED_FIFO (the default in --mode realtime). Measured under load average 5: force RMS
    0.47 N, tracking RMS 0.50 / 0.35 mm, 55 % deadline misses; one retry, as above."""
    out, p, m = realtime_until_held(tmp_path, "paper", 300, *REALTIME_GAINS)
    assert m["mode"] == "realtime" and m["steps"] == 22500 and m["run_complete"] is True
    # The torque faults are injected in the agents' publishers; each agent reports its counts.
    counts = re.findall(r"'torque': \{'sent': (\d+), 'dropped': (\d+)", p.stdout + p.stderr)
    assert len(counts) == 2, p.stdout + p.stderr
    for sent, dropped in counts:
        assert 0.005 < int(dropped) / int(sent) < 0.015  # 1 % loss, seeded (measured 0.94, 0.91 %)
    for r in ("a465", "a255"):
        assert m["robots"][r]["force_rms_err_N"] < 1.5, m["robots"]  # measured 0.47 N
        assert m["robots"][r]["track_rms_mm"] < 2.0, m["robots"]  # measured 0.50 / 0.35 mm

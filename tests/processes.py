"""The tests' way to start the project's commands as child processes (real processes, real
Zenoh): one place for the interpreter, the environment and the hand-started roles' flags.

Every test that starts roles by hand uses its own run id and its own free port, so tests
can run in parallel (pytest -n) without hearing each other.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

from benchmarks import freezer, procfs
from benchmarks.procfs import children_of as children_of  # the tests' toolbox has them too
from benchmarks.procfs import cmdline as cmdline
from bus_schema import StateMsg, TruthMsg, keys
from coop.runtime.netfault import DELAY_ENV
from coop.runtime.session import local_endpoint, make_config, open_session

REPO = Path(__file__).resolve().parents[1]
#: The children import the checkout's packages, whatever the working directory.
ENV = {**os.environ, "PYTHONPATH": str(REPO)}
ROBOTS = ("a465", "a255")
#: Role flags for normal scheduling, for a test whose own normal process (an intruder, a
#: fuzzer) must get its share of the cores: under SCHED_FIFO (real time's default, or asked
#: for) it never would. Lockstep runs at normal scheduling by default; the flag says so anyway.
NORMAL_SCHEDULING = ("--rt-priority", "0")
#: Role flags for SCHED_FIFO 20, lockstep's default before 2026-12-24 (927b34e), for a test
#: that bounds a wall-clock latency of the plant (how soon it detects a fault): on a loaded
#: host a normal process waited seconds for the cores (BENCHMARKS.md, "2026-12-24: lockstep at
#: normal scheduling"), which is the host's latency, not the plant's.
SCHED_FIFO_20 = ("--rt-priority", "20")
#: SCHED_FIFO priority of a real-time run whose deadlines a test bounds: above the 20 that
#: every run's roles get by default, as a person gives the run that matters on a shared
#: host. At 20, beside another run at 20 (the stress harness's beside-run: a lockstep paper
#: run, 155 % of the 2 cores), the stalled-agent test's *other* agent sent no torque for
#: 1937 ms and the plant braked (2026-12-24, 0e158c7): equal priorities share the cores, and
#: both runs wanted more than two.
REALTIME_TEST_PRIORITY = 40
#: Role flags for :data:`REALTIME_TEST_PRIORITY`.
ABOVE_OTHER_RUNS = ("--rt-priority", str(REALTIME_TEST_PRIORITY))
#: SCHED_FIFO priority of the thread that stops and resumes a role (:func:`freeze`, and
#: bench_stall.py): above the roles it stops, so that the stop lasts what the test asked for.
FREEZER_PRIORITY = freezer.FREEZER_PRIORITY
#: The environment of a real-time closed loop whose outcome a test bounds (the object held, how
#: far it moves): ENV without the stress harness's bus latency (COOP_NET_DELAY_MS). At T = 4 ms
#: and the default gains, 1-3 ms on every put lost the box with no fault at all (the short
#: scenario, 2 of 2 runs, at t = 3.5 and 4.2 s; 2026-12-24, 7a939b1): a loop delay beyond what
#: the paper's K_R tolerates (STUDIES.md, "delay"). That tolerance is test_netfault's subject,
#: with its own --net-* flags; lockstep tests keep the latency, which changes no number there.
REALTIME_LOOP_ENV = {k: v for k, v in ENV.items() if k != DELAY_ENV}


#: A guard against a hang, not a bound on speed: the waits below last as long as the process
#: they watch (a plant, a launcher) runs, since on a loaded host its start-up alone took more
#: than the 30 s they once allowed (benchmarks/stress, 2026-12-24). [s]
HANG_GUARD_S = 600.0


def cli(*argv: str, timeout: float | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    """``python -m coop.cli ARGV`` to its end, output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "coop.cli", *argv],
        env=ENV if env is None else env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def run_lockstep(scenario: str, out: Path, timeout: float = HANG_GUARD_S) -> Path:
    """``coop run --scenario SCENARIO`` (plant, agents and dashboard over Zenoh, lockstep, no
    viewer) into ``out``, which the test then reads; fails the test if it does not exit 0."""
    p = cli(
        "run", "--scenario", scenario, "--out", str(out), "--no-progress", "--viewer", "none", timeout=timeout
    )
    assert p.returncode == 0, p.stderr[-3000:]
    return out


def truth_differing_in_process(run_dir: Path, out: Path) -> list[str]:
    """The truth arrays of the run in ``run_dir`` that a rerun of its scenario.toml in process
    (into ``out``) does not give bit for bit; [] for a lockstep run."""
    import numpy as np

    from coop.launch.inproc import run_inproc
    from coop.results import rundir
    from coop.scenario import load_scenario

    run_inproc(load_scenario(run_dir / rundir.SCENARIO), out)
    a, b = rundir.read_truth(out), rundir.read_truth(run_dir)
    assert a.keys() == b.keys()
    return [k for k in a if not np.array_equal(a[k], b[k])]


def freeze(p: subprocess.Popen, seconds: float) -> float:
    """SIGSTOP ``p``, SIGCONT it ``seconds`` later, from a thread at SCHED_FIFO
    :data:`FREEZER_PRIORITY` (benchmarks/freezer.py); the stop's length as measured [s]."""
    return freezer.freeze(p.pid, seconds)


def above_the_roles():
    """A context manager: this process's threads, its Zenoh threads among them, at SCHED_FIFO
    :data:`FREEZER_PRIORITY` for the block (benchmarks/freezer.py), for a test that must act
    on a role at the state that it waits for. At normal scheduling, beside another run's
    SCHED_FIFO roles and its own, a test waiting for t = 2.5 s killed the agent at t = 3.18 s
    (2026-12-24, a36e170)."""
    return freezer.this_process_raised()


def coop(*argv: str, env: dict | None = None, **kw) -> subprocess.Popen:
    """``python -m coop.cli ARGV`` as a child process that runs on (pipes for its output)."""
    return subprocess.Popen(
        [sys.executable, "-m", "coop.cli", *argv],
        env=ENV if env is None else env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def finish(p: subprocess.Popen, timeout: float = HANG_GUARD_S) -> tuple[int, str]:
    """Wait for ``p`` [s]; (exit code, stdout + stderr). A child still running is killed and
    the test fails with the end of its stderr. The default is a hang guard: a test that bounds
    a role's exit as what it checks gives its own ``timeout``. A launcher is sent SIGTERM
    first, which it forwards to its roles: killed outright, it left them running, holding its
    pipes, and the test waited on them (the paper under bus-delay, 2026-12-25, 0c9487e)."""
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        # 30 s: the launcher's grace for its roles is 5 s
        out, err = procfs.stop(p, 30.0, lambda t: p.communicate(timeout=t))
        pytest.fail(f"{p.args[3]} did not finish in {timeout} s: {err[-2000:]}")
    return p.returncode, out + err


#: What a hand-started role's --startup-timeout (and a plant's --await-dashboard) is in the
#: tests [s]: the test watches its processes, as the launcher does under `coop run`
#: (LAUNCH_STARTUP_S), so a role waits for the others as long as they start. 20 s was
#: overrun beside another run, where a role's start-up alone took 17 s (2026-12-24).
ROLE_WAIT = "600"


def role_args(run: str, port: int, role: str, *extra: str) -> list[str]:
    """The argv of one hand-started role of the short scenario on ``127.0.0.1:port``: the
    plant listens, the others connect; a dashboard records into a temporary folder."""
    ep = local_endpoint(port)
    flag = ["--listen", ep] if role == "plant" else ["--connect", ep]
    if role == "dashboard" and "--out" not in extra:
        # its recording.rrd goes to a temporary folder, not into the checkout's runs/
        flag += ["--out", tempfile.mkdtemp(prefix="coop-dashboard-")]
    return [role, "--run", run, "--scenario", "short", *flag, "--startup-timeout", ROLE_WAIT, *extra]


#: One attempt to connect, repeated while the watched process lives [s].
CONNECT_ATTEMPT_S = 1.0


def session_while(alive: subprocess.Popen, endpoint: str, scope, zenoh_config: str | None = None):
    """A Zenoh session to ``endpoint`` (entered into the ExitStack ``scope``), tried in short
    attempts for as long as ``alive`` (the plant that will listen there, or its launcher)
    runs; fails the test once that process has ended."""
    from coop.errors import CoopError

    deadline = time.monotonic() + HANG_GUARD_S
    while True:
        conf = make_config(zenoh_config, connect=[endpoint], connect_timeout_s=CONNECT_ATTEMPT_S)
        try:
            return scope.enter_context(open_session(conf))
        except CoopError as error:
            if alive.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"no session to {endpoint} (process status {alive.returncode}): {error}")


def wait_while(alive: subprocess.Popen, done, failure: str, every_s: float = 0.1) -> None:
    """Block until ``done()`` holds, for as long as ``alive`` runs (fail the test once it has
    ended first, or after HANG_GUARD_S)."""
    deadline = time.monotonic() + HANG_GUARD_S
    while not done():
        if alive.poll() is not None:
            pytest.fail(f"{failure}: the process ended first (status {alive.returncode})")
        if time.monotonic() > deadline:
            pytest.fail(f"{failure} in {HANG_GUARD_S:g} s")
        time.sleep(every_s)


@contextlib.contextmanager
def _watching(endpoint: str, key: str, seq_of, zenoh_config, alive):
    """A subscriber to ``key`` on ``endpoint``; yields ``wait(seq, failure)``, which blocks
    until a sample whose ``seq_of(payload)`` is ``seq`` or later arrives, for as long as
    ``alive`` runs.

    Only the newest sample is kept (a one-slot ring, polled): with a callback on every sample,
    a process starved on a loaded host reads a backlog and sees a step long after the plant
    passed it (as the fuzzer's callbacks did, tests/system/fuzz_bus.py)."""
    import zenoh

    with contextlib.ExitStack() as scope:
        session = session_while(alive, endpoint, scope, zenoh_config)
        sub = session.declare_subscriber(key, zenoh.handlers.RingChannel(1))
        latest = [-1]

        def wait(seq: int, failure: str) -> None:
            def reached() -> bool:
                sample = sub.try_recv()
                if sample is not None:
                    latest[0] = max(latest[0], seq_of(sample.payload.to_bytes()))
                return latest[0] >= seq

            wait_while(alive, reached, failure, every_s=0.005)

        yield wait
        sub.undeclare()


def _a465_state_seq(run: str):
    key = keys.state(run, "a465")
    return key, lambda payload: StateMsg.decode(payload, key=key).seq


@contextlib.contextmanager
def watching_steps(port: int, run: str, plant: subprocess.Popen):
    """On the bus before the agents start (the plant steps only once they are all there),
    so that a quick run cannot be over before the test looks; yields ``wait(k)``, which
    blocks until the plant published state k of a465, as long as ``plant`` runs."""
    key, seq_of = _a465_state_seq(run)
    with _watching(local_endpoint(port), key, seq_of, None, plant) as wait:
        yield lambda k: wait(k, f"no state {k} of a465")


def wait_for_steps(port: int, run: str, k: int, plant: subprocess.Popen) -> None:
    """Block until the plant published state k of a465 (the run is under way), as long as
    ``plant`` runs."""
    with watching_steps(port, run, plant) as wait:
        wait(k)


def wait_for_truth(
    endpoint: str, run: str, seq: int, alive: subprocess.Popen, zenoh_config: str | None = None
) -> None:
    """Block until the plant on ``endpoint`` published the truth of step ``seq`` or later: the
    way to know that a launched run is under way (a fixed sleep was not, on a loaded host), as
    long as ``alive`` (the plant, or its launcher) runs. ``zenoh_config``: a role's
    credentials, for a run under --access-control."""
    key = keys.truth(run)

    def seq_of(payload: bytes) -> int:
        return TruthMsg.decode(payload, key=key, robots=ROBOTS).seq

    with _watching(endpoint, key, seq_of, zenoh_config, alive) as wait:
        wait(seq, f"no truth of step {seq}")


def flag_values(argv: list[str], *flags: str) -> dict[str, str]:
    """The value after each of ``flags`` in ``argv``."""
    return {flag: argv[argv.index(flag) + 1] for flag in flags}


class SampleCounter:
    """A subscriber callback that counts its samples (Zenoh calls it from its own threads)."""

    def __init__(self):
        self.n, self.lock = 0, threading.Lock()

    def __call__(self, sample) -> None:
        with self.lock:
            self.n += 1

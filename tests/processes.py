"""The tests' way to start the project's commands as child processes (real processes, real
Zenoh): one place for the interpreter, the environment and the hand-started roles' flags.

Every test that starts roles by hand uses its own run id and its own free port, so tests
can run in parallel (pytest -n) without hearing each other.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import pytest

from bus_schema import StateMsg, TruthMsg, keys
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


def cli(*argv: str, timeout: float | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    """``python -m coop.cli ARGV`` to its end, output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "coop.cli", *argv],
        env=ENV if env is None else env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def run_lockstep(scenario: str, out: Path, timeout: float = 240) -> Path:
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


def coop(*argv: str, **kw) -> subprocess.Popen:
    """``python -m coop.cli ARGV`` as a child process that runs on (pipes for its output)."""
    return subprocess.Popen(
        [sys.executable, "-m", "coop.cli", *argv],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def finish(p: subprocess.Popen, timeout: float = 60) -> tuple[int, str]:
    """Wait for ``p`` [s]; (exit code, stdout + stderr). A child still running is killed and
    the test fails with the end of its stderr."""
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        pytest.fail(f"{p.args[3]} did not finish in {timeout} s: {err[-2000:]}")
    return p.returncode, out + err


def role_args(run: str, port: int, role: str, *extra: str) -> list[str]:
    """The argv of one hand-started role of the short scenario on ``127.0.0.1:port``: the
    plant listens, the others connect; a dashboard records into a temporary folder."""
    ep = local_endpoint(port)
    flag = ["--listen", ep] if role == "plant" else ["--connect", ep]
    if role == "dashboard" and "--out" not in extra:
        # its recording.rrd goes to a temporary folder, not into the checkout's runs/
        flag += ["--out", tempfile.mkdtemp(prefix="coop-dashboard-")]
    return [role, "--run", run, "--scenario", "short", *flag, "--startup-timeout", "20", *extra]


def _wait_for_seq(endpoint: str, key: str, seq_of, seq: int, zenoh_config, timeout: float, failure: str):
    """Block until a sample on ``key`` whose ``seq_of(payload)`` is ``seq`` or later arrives."""
    seen = threading.Event()
    with open_session(make_config(zenoh_config, connect=[endpoint])) as session:

        def on_sample(sample) -> None:
            if seq_of(sample.payload.to_bytes()) >= seq:
                seen.set()

        sub = session.declare_subscriber(key, on_sample)
        assert seen.wait(timeout), failure
        del sub


def wait_for_steps(port: int, run: str, k: int, timeout: float = 30.0) -> None:
    """Block until the plant published state k of a465 (the run is under way)."""
    key = keys.state(run, "a465")

    def seq_of(payload: bytes) -> int:
        return StateMsg.decode(payload, key=key).seq

    _wait_for_seq(local_endpoint(port), key, seq_of, k, None, timeout, "the run did not start")


def wait_for_truth(
    endpoint: str, run: str, seq: int, zenoh_config: str | None = None, timeout: float = 60.0
) -> None:
    """Block until the plant on ``endpoint`` published the truth of step ``seq`` or later: the
    way to know that a launched run is under way (a fixed sleep was not, on a loaded host).
    ``zenoh_config``: a role's credentials, for a run under --access-control."""
    key = keys.truth(run)

    def seq_of(payload: bytes) -> int:
        return TruthMsg.decode(payload, key=key, robots=ROBOTS).seq

    failure = f"no truth of step {seq} within {timeout:g} s"
    _wait_for_seq(endpoint, key, seq_of, seq, zenoh_config, timeout, failure)


def children_of(pid: int) -> list[int]:
    """The pids of ``pid``'s children (a launcher's roles)."""
    try:
        return [int(c) for c in open(f"/proc/{pid}/task/{pid}/children").read().split()]
    except OSError:
        return []


def cmdline(pid: int) -> list[str]:
    """``pid``'s argv, e.g. [python, -m, coop.cli, ROLE, ...]; [] once it is gone."""
    try:
        return open(f"/proc/{pid}/cmdline", "rb").read().decode().split("\0")
    except OSError:
        return []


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

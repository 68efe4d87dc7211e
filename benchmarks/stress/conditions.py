"""The conditions a real host brings, each a context manager that sets it up around one
command and takes it down at the end whatever happens (issue 31, item 2).

A condition gives the command it wraps a :class:`Setup`: extra environment variables and a
prefix of the command line (``taskset -c 0``); the command's children inherit both. What it starts beside the
command (CPU hogs, another run) is its own process, killed by its id on the way out.

- ``idle``: nothing added (the fast case; on a shared host "idle" is the others' load).
- ``hogs``: two CPU-bound processes at normal priority, one pinned to each of cores 0 and 1
  (the slow case). Each also stops by itself as soon as its parent is gone, so a harness
  that is killed leaves no hog behind.
- ``one-core``: the command on core 0 only (``taskset -c 0``).
- ``beside-run``: ``coop run --scenario paper --no-dashboard --rt-priority 20`` in a loop
  beside the command (its plant and agents at SCHED_FIFO 20; as root it is granted); the
  command starts once the first of them is stepping (its plant's first truth).
- ``bus-delay``: ``COOP_NET_DELAY_MS=1-3``, a delay uniform in 1-3 ms on every put of every
  role that builds its faults from the flags (coop/runtime/netfault.py, as ``--net-delay-ms``;
  the kernel has no netem).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from benchmarks import procfs, roles

REPO = Path(__file__).resolve().parents[2]
NAMES = ("idle", "hogs", "one-core", "beside-run", "bus-delay")
#: The bus-delay condition's range [ms] (issue 31: 1-3 ms of added latency).
BUS_DELAY_MS = "1-3"
#: A hog spins while its parent lives (``os.getppid`` changes when it is orphaned).
_HOG = "import os, sys\nparent = int(sys.argv[1])\nwhile os.getppid() == parent:\n    sum(range(100000))\n"


@dataclass
class Setup:
    """What a condition does to the command it wraps (and what it saw, for the results).

    Attributes:
        env: environment variables added to the command's.
        prefix: put before the command line (e.g. ``taskset -c 0``).
        notes: what the condition ran beside the command (e.g. the other runs' statuses).
    """

    env: dict = field(default_factory=dict)
    prefix: list = field(default_factory=list)
    notes: dict = field(default_factory=dict)

    def command(self, argv: list[str]) -> list[str]:
        return [*self.prefix, *argv]


def _kill_marked(marker: str) -> list[int]:
    """Kill, by their ids, the processes whose command line holds ``marker`` (a unique
    temporary path: the roles of one run that a killed launcher left behind)."""
    killed = []
    for pid in procfs.pids():
        if any(marker in arg for arg in procfs.cmdline(pid)):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
    return killed


@contextlib.contextmanager
def hogs(setup: Setup) -> Iterator[Setup]:
    procs = []
    try:
        for cpu in range(2):
            core = str(cpu % (os.cpu_count() or 1))
            procs.append(
                subprocess.Popen(["taskset", "-c", core, sys.executable, "-c", _HOG, str(os.getpid())])
            )
        setup.notes["hog_pids"] = [p.pid for p in procs]
        yield setup
    finally:
        for p in procs:
            p.kill()
            p.wait()


def _first_truth_s(started: threading.Event, current: list[subprocess.Popen]) -> float | None:
    """Wait until the first other run's plant publishes its first truth, so that the condition
    holds from the command's first test (a fixed 5 s once stood for it); how long that took
    [s], or None if that run ended first (its status is in the notes then)."""
    t0 = time.monotonic()
    started.wait()
    try:
        roles.wait_for_first_truth(roles.role_pid("plant", current[0].pid))
    except roles.RunEnded:
        return None
    return round(time.monotonic() - t0, 2)


@contextlib.contextmanager
def beside_run(setup: Setup) -> Iterator[Setup]:
    """``coop run --scenario paper`` again and again in a thread until the command ends."""
    stop = threading.Event()
    runs: list[dict] = []
    current: list[subprocess.Popen] = []
    started = threading.Event()
    marker = tempfile.mkdtemp(prefix="coop-stress-beside-")

    def loop() -> None:
        k = 0
        while not stop.is_set():
            out = Path(marker) / f"run{k}"
            cmd = [sys.executable, "-m", "coop.cli", "run", "--scenario", "paper", "--no-dashboard"]
            cmd += ["--rt-priority", "20", "--no-progress", "--out", str(out)]
            start = time.monotonic()
            proc = subprocess.Popen(
                cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
            )
            current[:] = [proc]
            started.set()
            _, err = proc.communicate()
            runs.append({"status": proc.returncode, "wall_s": round(time.monotonic() - start, 1)})
            if proc.returncode not in (0, -signal.SIGTERM) and not stop.is_set():
                runs[-1]["error"] = err.strip()[-300:]
            subprocess.run(["rm", "-rf", str(out)], check=False)
            k += 1

    thread = threading.Thread(target=loop, name="beside-run", daemon=True)
    setup.notes["beside_runs"] = runs
    thread.start()
    try:
        setup.notes["first_truth_s"] = _first_truth_s(started, current)
        yield setup
    finally:
        stop.set()
        for proc in current:
            procfs.stop(proc, 30.0, proc.wait)  # a launcher forwards SIGTERM to its roles
        thread.join(60.0)
        setup.notes["left_behind_killed"] = _kill_marked(marker)
        subprocess.run(["rm", "-rf", marker], check=False)


@contextlib.contextmanager
def condition(name: str) -> Iterator[Setup]:
    """The condition ``name`` (one of :data:`NAMES`) around the block."""
    setup = Setup()
    if name == "idle":
        yield setup
    elif name == "hogs":
        with hogs(setup):
            yield setup
    elif name == "one-core":
        setup.prefix = ["taskset", "-c", "0"]
        yield setup
    elif name == "beside-run":
        with beside_run(setup):
            yield setup
    elif name == "bus-delay":
        setup.env["COOP_NET_DELAY_MS"] = BUS_DELAY_MS
        yield setup
    else:
        raise ValueError(f"unknown condition {name!r}: use one of {', '.join(NAMES)}")


@contextlib.contextmanager
def terminated_as_interrupt() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt inside the block, so every ``finally`` runs; and SIGINT
    is Python's own again. A harness started in the background (``cmd &`` in a script) has
    SIGINT ignored, and every process it starts would inherit that: the suite's Ctrl-C tests
    then failed on a launcher and roles that ignored the signal (2026-12-24)."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)


def loadavg() -> float:
    """The host's 1-minute load average (the others' work too: the host is shared)."""
    return os.getloadavg()[0]

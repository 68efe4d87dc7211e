"""benchmarks/freezer.py: the one SIGSTOP-then-SIGCONT of bench_stall.py and the tests' freezes,
on a real child process (``sleep``), its state read from /proc."""

from __future__ import annotations

import os
import subprocess
import threading

import pytest

from benchmarks import freezer, procfs
from coop.runtime.rt_priority import DEFAULT_PRIORITY
from tests.processes import FREEZER_PRIORITY, REALTIME_TEST_PRIORITY, freeze


def test_the_freezer_runs_above_every_role_it_stops() -> None:
    assert FREEZER_PRIORITY == freezer.FREEZER_PRIORITY
    assert FREEZER_PRIORITY > REALTIME_TEST_PRIORITY > DEFAULT_PRIORITY


def test_a_freeze_stops_the_process_for_as_long_as_asked_then_resumes_it() -> None:
    child = subprocess.Popen(["sleep", "60"])
    try:
        seen: list[str] = []
        lasted: list[float] = []
        worker = threading.Thread(target=lambda: lasted.append(freeze(child, 0.3)))
        worker.start()
        while worker.is_alive() and "T" not in seen:  # a condition, not a sleep
            seen.append(procfs.state(child.pid))
        worker.join()
        assert "T" in seen, seen[-5:]
        # time.sleep lasts at least what it was given (the clock is monotonic); the upper side
        # is the host's, and the stress harness's business (BENCHMARKS.md).
        assert lasted[0] >= 0.3
        assert procfs.state(child.pid) != "T"
    finally:
        child.kill()
        child.wait()


def test_a_freeze_of_a_process_that_is_gone_says_so() -> None:
    child = subprocess.Popen(["true"])
    child.wait()
    with pytest.raises(ProcessLookupError):
        freezer.freeze(child.pid, 0.01)


def test_the_raised_process_is_at_the_freezer_priority_then_as_it_was() -> None:
    before = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    with freezer.this_process_raised() as raised:
        during = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    after = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    if raised == 0:
        pytest.skip("this host refuses SCHED_FIFO: nothing was raised")
    assert raised == len(os.listdir("/proc/self/task"))  # every thread, none left out
    assert during == (os.SCHED_FIFO, FREEZER_PRIORITY)
    assert after == before

"""Stopping a process for a while, as a shared host that deschedules it does: SIGSTOP, then
SIGCONT, from a thread at SCHED_FIFO :data:`FREEZER_PRIORITY`.

One place for the pattern, which bench_stall.py (a stall every few seconds) and the tests'
single freezes (tests/processes.py) both use, so that the two cannot drift apart.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Iterator

#: SCHED_FIFO priority of the thread that stops and resumes a role: above the 20 that `coop run`
#: gives its roles by default and the 40 the tests give theirs (tests.processes.
#: REALTIME_TEST_PRIORITY), so that no other real-time run beside it lengthens a stop. At normal
#: priority, beside a paper run at SCHED_FIFO 20, 100 ms stalls lasted 185 ms on average
#: (2026-12-24, bench_stall.py at 0e158c7).
FREEZER_PRIORITY = 50


def raise_this_thread() -> bool:
    """Put the calling thread at SCHED_FIFO :data:`FREEZER_PRIORITY`; False where the host
    refuses it (no privilege, no SCHED_FIFO), and the thread then stays as scheduled."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(FREEZER_PRIORITY))  # 0: this thread
    except (AttributeError, PermissionError, OSError):
        return False
    return True


@contextlib.contextmanager
def this_process_raised() -> Iterator[int]:
    """Every thread of this process at SCHED_FIFO :data:`FREEZER_PRIORITY` for the block, then
    each back to its own scheduling; yields how many threads were raised (0 where the host
    refuses). For a process that must act on a role at a moment the bus tells it (kill an agent
    at state k): its Zenoh threads, which hear that state, are among them. Threads started in
    the block inherit the priority and keep it."""
    saved = {}
    for entry in os.listdir("/proc/self/task"):
        tid = int(entry)
        try:
            before = (os.sched_getscheduler(tid), os.sched_getparam(tid))
            os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(FREEZER_PRIORITY))
        except (AttributeError, PermissionError, OSError):  # refused, or the thread has ended
            continue
        saved[tid] = before
    try:
        yield len(saved)
    finally:
        for tid, (policy, param) in saved.items():
            with contextlib.suppress(OSError):
                os.sched_setscheduler(tid, policy, param)


def stop_for(pid: int, seconds: float) -> float:
    """SIGSTOP ``pid``, SIGCONT it ``seconds`` later, in the calling thread; the stop's length
    as measured [s], from the SIGSTOP to the SIGCONT. ProcessLookupError if ``pid`` is gone."""
    os.kill(pid, signal.SIGSTOP)
    start = time.monotonic()
    try:
        time.sleep(seconds)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGCONT)
    return time.monotonic() - start


def freeze(pid: int, seconds: float) -> float:
    """:func:`stop_for` from a thread of its own at :data:`FREEZER_PRIORITY`, waited for; the
    stop's length [s]. A normal thread's sleep, beside another run's SCHED_FIFO roles, can last
    far longer than asked."""
    outcome: list = []

    def run() -> None:
        raise_this_thread()
        try:
            outcome.append(stop_for(pid, seconds))
        except BaseException as exc:  # handed to the caller below
            outcome.append(exc)

    thread = threading.Thread(target=run, name="freezer")
    thread.start()
    thread.join()
    if isinstance(outcome[0], BaseException):
        raise outcome[0]
    return outcome[0]

"""Processes as /proc shows them, and how one is ended: the one place that parses
/proc/PID/stat, walks a process's children and stops a process tree.

For the tools and tests that act on processes they did not start themselves (a launcher's
roles): benchmarks/roles.py, the stress harness's conditions and tests/processes.py. Linux
only, as the project is.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

T = TypeVar("T")


def alive(pid: int) -> bool:
    """Whether ``pid`` exists (a zombie counts: it is not reaped yet)."""
    return Path(f"/proc/{pid}").exists()


def stat_fields(pid: int, tid: int | None = None) -> tuple[str, list[str]]:
    """The command name and the fields after it in /proc/PID/stat (of thread ``tid`` if given):
    ``fields[0]`` is the state letter, ``fields[1]`` the parent's pid, ``fields[11:13]`` the
    user and system CPU time [clock ticks] (proc(5), less its first two fields). The name sits
    in parentheses and may hold spaces and ")" itself, so it ends at the last ")".
    OSError if the process is gone."""
    path = f"/proc/{pid}/stat" if tid is None else f"/proc/{pid}/task/{tid}/stat"
    stat = Path(path).read_text()
    return stat[stat.index("(") + 1 : stat.rindex(")")], stat[stat.rindex(")") + 2 :].split()


def state(pid: int) -> str:
    """The process's state letter (R running, S sleeping, T stopped, Z zombie, ...)."""
    return stat_fields(pid)[1][0]


def children_of(pid: int) -> list[int]:
    """The pids of ``pid``'s children, those of every thread of it (a child started from a
    thread other than the main one is listed under that thread); [] once it is gone."""
    children: list[int] = []
    with contextlib.suppress(OSError):
        for tid in os.listdir(f"/proc/{pid}/task"):
            with contextlib.suppress(OSError):
                children += [int(c) for c in Path(f"/proc/{pid}/task/{tid}/children").read_text().split()]
    return children


def descendants(pid: int) -> dict[int, list[str]]:
    """Every process below ``pid`` now (children, theirs, ...), each with its argv: the roles a
    test started in sessions of their own are outside its process group, and once their parent
    dies they are init's children, out of reach of a walk from ``pid``."""
    found: dict[int, list[str]] = {}
    todo = children_of(pid)
    while todo:
        child = todo.pop()
        if child not in found:
            found[child] = cmdline(child)
            todo += children_of(child)
    return found


def kill_left(processes: dict[int, list[str]]) -> list[int]:
    """SIGKILL those of ``processes`` (from :func:`descendants`) still running the same argv
    (not a new process that got a freed pid); their pids."""
    killed = []
    for pid, argv in processes.items():
        if argv and cmdline(pid) == argv:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
    return killed


def cmdline(pid: int) -> list[str]:
    """``pid``'s argv, e.g. [python, -m, coop.cli, ROLE, ...]; [] once it is gone."""
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return []


def pids() -> list[int]:
    """Every process's pid now, this one's left out."""
    return [int(p) for p in os.listdir("/proc") if p.isdigit() and int(p) != os.getpid()]


def stop(p: subprocess.Popen, grace_s: float, wait: Callable[[float | None], T]) -> T:
    """SIGTERM ``p`` (a launcher forwards it to its roles), then, if it has not ended after
    ``grace_s`` [s], SIGKILL its children and it: a launcher killed outright leaves its roles
    running. ``wait(timeout)`` waits for it and its result is returned: ``p.wait``, or, for a
    caller that reads ``p``'s pipes, ``lambda t: p.communicate(timeout=t)``."""
    if p.poll() is None:
        p.send_signal(signal.SIGTERM)
    try:
        return wait(grace_s)
    except subprocess.TimeoutExpired:
        for child in children_of(p.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(child, signal.SIGKILL)
        p.kill()
        return wait(None)

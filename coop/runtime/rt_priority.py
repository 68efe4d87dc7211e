"""Real-time scheduling of the plant and agent processes (``--rt-priority N``).

A control loop on a shared machine is only as punctual as the scheduler lets it be: on 2 cores
with other work running, a normal-priority agent was descheduled for up to 250 ms (BENCHMARKS.md).
Robot controllers run under a real-time policy for that reason (libfranka asks for SCHED_FIFO on
a PREEMPT_RT kernel). Here the plant and the agents put their threads under SCHED_FIFO at
priority N (1-99) before they open their Zenoh session, so that the session's threads, created
after, inherit it. The kernel's RT throttling (/proc/sys/kernel/sched_rt_runtime_us, 95 % by
default) still leaves the rest of the machine some CPU if a loop ever spins.

In ``--mode realtime`` it keeps the deadlines, and it is the default there
(:data:`DEFAULT_PRIORITY`). In lockstep it changes no number (the truth is bit-identical
whatever the scheduling); it only makes the run faster, since every wake-up of the step's chain
comes at once (BENCHMARKS.md, "2026-12-24: lockstep at normal scheduling"). A simulation that
takes the real-time scheduler of a shared host starves everything else on it (issue 32: a
second run's launcher beside it failed 1 in 10 times), so lockstep runs at normal scheduling
unless ``--rt-priority N`` asks for it.

Without the right (root, or CAP_SYS_NICE, or an rtprio limit), the role runs with normal
scheduling. In real time, or when ``--rt-priority`` was given, it says so in one line: lateness is
then counted in deadline misses, not raised (lockstep by default asks for nothing to refuse;
metrics.json's "plant_rt_priority" tells which it was).
"""

from __future__ import annotations

import os
import sys

from coop.errors import ConfigError

#: SCHED_FIFO priority of the plant and the agents in real time, unless --rt-priority.
DEFAULT_PRIORITY = 20


def default_priority(mode: str) -> int:
    """The priority of ``mode`` when --rt-priority is not given: :data:`DEFAULT_PRIORITY` in
    real time, 0 (normal scheduling) in lockstep."""
    return DEFAULT_PRIORITY if mode == "realtime" else 0


def requested(rt_priority: int | None, mode: str = "lockstep") -> int:
    """The priority asked for (0: normal scheduling): ``rt_priority``, or by default
    :func:`default_priority` of ``mode``; ConfigError if out of range."""
    if rt_priority is None:
        return default_priority(mode)
    if rt_priority != 0 and not 1 <= rt_priority <= 99:
        raise ConfigError(
            "--rt-priority",
            rt_priority,
            "give a SCHED_FIFO priority from 1 to 99, or 0 for normal scheduling",
        )
    return rt_priority


def refusal_matters(mode: str, rt_priority: int | None) -> bool:
    """Whether a refused priority is worth a line: in real time (deadlines), or when the
    user asked for one (lockstep's default asks for none)."""
    return mode == "realtime" or rt_priority is not None


def apply(prio: int, role: str, quiet: bool = False) -> int:
    """Put this process under SCHED_FIFO priority ``prio`` (0: leave it); returns the priority
    in force (0: none). ``quiet``: a refusal prints nothing (:func:`refusal_matters`)."""
    if prio == 0 or not hasattr(os, "sched_setscheduler"):
        return 0
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(prio))
    except OSError as e:
        if quiet:
            return 0
        print(
            f"coop {role}: running with normal scheduling, SCHED_FIFO {prio} was refused "
            f"({e.strerror}): run as root, or grant CAP_SYS_NICE or an rtprio limit",
            file=sys.stderr,
        )
        return 0
    return prio


def take(mode: str, rt_priority: int | None, role: str) -> int:
    """What a role calls before its session: :func:`apply` of :func:`requested`, quiet where
    a refusal does not matter (:func:`refusal_matters`); returns the priority in force."""
    quiet = not refusal_matters(mode, rt_priority)
    return apply(requested(rt_priority, mode), role, quiet=quiet)


def current() -> int:
    """SCHED_FIFO priority of this thread, 0 under any other policy."""
    if not hasattr(os, "sched_getscheduler") or os.sched_getscheduler(0) != os.SCHED_FIFO:
        return 0
    return os.sched_getparam(0).sched_priority

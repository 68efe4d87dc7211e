"""Keep the CPUs out of deep idle states while a run lasts (``--cpu-dma-latency US``).

A control loop sleeps between its steps, and on a machine whose CPUs halt when idle, every
wake-up finds a cold CPU: on this 2-core virtual machine, the agent's step took 64 µs run
back to back and 210-270 µs after a 0.5 ms sleep (BENCHMARKS.md, "Waking up"). Linux's PM QoS
interface lets a process ask for a bound on the CPUs' wake-up latency: while the file
``/dev/cpu_dma_latency`` is held open with a value of 0 written to it, the idle governor keeps
every CPU in its shallowest state (polling), and the same step took 80 µs after the same
sleep. Real-time tools do this as a matter of course (cyclictest holds 0 by default; the
PREEMPT_RT and ROS 2 real-time guides recommend it), at the cost of the power the idle CPUs
would have saved, only while the process lives.

The request lasts as long as the file stays open, that is until the process exits. Without
the right to open it (root only, by default), the role says so in one line and goes on.

It is real time's default (:data:`DEFAULT_US`). A lockstep run asks for nothing unless
``--cpu-dma-latency US`` is given: it keeps no deadline, and a simulation that holds every
CPU of a shared host awake takes power and, with SCHED_FIFO, the host itself (issue 32).
"""

from __future__ import annotations

import os
import struct
import sys

from coop.errors import ConfigError

PATH = "/dev/cpu_dma_latency"
#: Real time's default request [µs]: 0, the shallowest idle state.
DEFAULT_US = 0
#: The options' value for "not given": the mode's default (:func:`resolve`). No request
#: can be negative, so it never stands for one.
MODE_DEFAULT = -1

_held: list[int] = []  # open descriptors: the request lasts while they stay open


def parse(value: str) -> int | None:
    """``--cpu-dma-latency``'s value: a whole number of µs >= 0, or ``none`` (None)."""
    if value == "none":
        return None
    try:
        us = int(value)
    except ValueError:
        us = -1
    if us < 0:
        raise ConfigError("--cpu-dma-latency", value, "give a whole number of µs >= 0, or none")
    return us


def default_us(mode: str) -> int | None:
    """The request of ``mode`` when --cpu-dma-latency is not given [µs]: :data:`DEFAULT_US`
    in real time, None (left to the OS) in lockstep."""
    return DEFAULT_US if mode == "realtime" else None


def resolve(us: int | None, mode: str) -> int | None:
    """``us``, or :func:`default_us` of ``mode`` if it is :data:`MODE_DEFAULT` (not given)."""
    return default_us(mode) if us == MODE_DEFAULT else us


def hold(us: int | None, role: str) -> int | None:
    """Ask for a CPU wake-up latency of at most ``us`` µs until this process exits.

    Returns the request in force, or None (none asked, or refused: then one line says why).
    """
    if us is None:
        return None
    try:
        fd = os.open(PATH, os.O_WRONLY)
    except OSError as e:
        print(
            f"coop {role}: CPU idle states left to the OS, {PATH} could not be opened "
            f"({e.strerror}): run as root to keep the CPUs awake",
            file=sys.stderr,
        )
        return None
    os.write(fd, struct.pack("i", us))
    _held.append(fd)
    return us

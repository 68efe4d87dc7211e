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
"""

from __future__ import annotations

import os
import struct
import sys

from coop.errors import ConfigError

PATH = "/dev/cpu_dma_latency"
#: Default request [µs]: 0, the shallowest idle state.
DEFAULT_US = 0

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

"""A launched `coop run`'s roles, seen from outside it: which process runs a role, and when the
plant's loop has started (its first truth on the bus).

For the tools that act on a run another process launched: bench_stall.py (it stalls one
role) and the stress harness's beside-run condition (it starts the suite once the other run
is stepping).
"""

from __future__ import annotations

import contextlib
import re
import threading
import time

from benchmarks.procfs import alive, children_of, cmdline
from bus_schema import keys
from coop.runtime.session import make_config, open_session


class RunEnded(RuntimeError):
    """The run ended before what was waited for; the message says what."""


def role_pid(role: str, parent: int) -> int:
    """The pid of the launcher's child that runs ``role`` ("plant", or an agent's robot name),
    looked for as long as the launcher ``parent`` lives (a fixed 60 s was overrun on a host
    beside another run, 2026-12-24); RunEnded if it ends first."""
    pattern = re.compile(r"coop\.cli plant " if role == "plant" else rf"coop\.cli agent .*--robot {role}\b")
    while alive(parent):
        for pid in children_of(parent):
            if pattern.search(" ".join(cmdline(pid))):
                return pid
        time.sleep(0.05)
    raise RunEnded(f"the launcher ended before it started a {role} process")


def wait_for_first_truth(plant_pid: int) -> None:
    """Block until the plant of ``plant_pid`` publishes its first truth: its loop is running
    (its --run and --listen are read off its command line); tried for as long as it lives,
    RunEnded if it ends first."""
    from coop.errors import CoopError

    argv = cmdline(plant_pid)
    if "--run" not in argv or "--listen" not in argv:
        raise RunEnded("the plant ended before it listened")
    run, endpoint = argv[argv.index("--run") + 1], argv[argv.index("--listen") + 1]
    seen = threading.Event()
    with contextlib.ExitStack() as scope:
        while True:
            try:
                # open_session is a context manager: the connection is tried on entering it.
                session = scope.enter_context(
                    open_session(make_config(None, connect=[endpoint], connect_timeout_s=1.0))
                )
                break
            except CoopError:
                if not alive(plant_pid):
                    raise RunEnded("the plant ended before it listened") from None
        sub = session.declare_subscriber(keys.truth(run), lambda sample: seen.set())
        while not seen.wait(0.1):
            if not alive(plant_pid):
                raise RunEnded("the plant ended before its first truth")
        del sub

"""What the plant, agent and dashboard processes share: signals, liveliness, the run's end.

Zenoh is imported inside the methods that need it: this module is imported by every role,
and ``coop run --transport inproc`` must not load zenoh (a heavy dependency) at all.
"""

from __future__ import annotations

import signal
import threading
import time

from bus_schema import BusSchemaError, keys


def sigterm_as_interrupt() -> None:
    """Make SIGTERM end a role like Ctrl-C, so that it still closes its Zenoh session."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, handler)


class Liveliness:
    """Which roles of a run are alive, from a liveliness subscriber with history.

    ``on_change(role, alive)`` is called on Zenoh's thread for every change; ``roles`` is
    the set of roles alive now, ``seen`` the set of roles ever seen.
    """

    def __init__(self, session, run: str, key_expr: str | None = None, on_change=None):
        import zenoh  # on use: see the module docstring

        self._put = zenoh.SampleKind.PUT
        self.run = run
        self.roles: set[str] = set()
        self.seen: set[str] = set()
        self.changed = threading.Condition()
        self.on_change = on_change
        self.sub = session.liveliness().declare_subscriber(
            key_expr or keys.alive_all(run), self._callback, history=True
        )

    def _callback(self, sample) -> None:
        try:
            role = keys.role_from_alive_key(self.run, str(sample.key_expr))
        except BusSchemaError:
            return  # a token of another shape under our prefix: not one of ours
        alive = sample.kind == self._put
        with self.changed:
            if alive:
                self.roles.add(role)
                self.seen.add(role)
            else:
                self.roles.discard(role)
            self.changed.notify_all()
        if self.on_change is not None:
            self.on_change(role, alive)

    def wait_for(self, predicate, timeout_s: float) -> bool:
        """Block until ``predicate(roles, seen)`` holds, at most ``timeout_s`` [s]."""
        with self.changed:
            return self.changed.wait_for(lambda: predicate(self.roles, self.seen), timeout_s)


class RunMember:
    """What a role that follows the plant's run shares: its end, and the plant's liveliness.

    ``done`` is set once, by :meth:`finish`, with the exit ``status`` and a ``message``, and
    ``finished_unix_s``, the wall time [s since the epoch] at which the role learned the end
    (the plant's end message or its departure): what a role promises to see at once, whatever
    its exit then costs.
    Subclasses subscribe :meth:`on_plant` to the plant's liveliness token (with history):
    the plant's token disappearing after it was seen ends the run with status 1.
    """

    def __init__(self, run: str):
        self.run = run
        self.done = threading.Event()
        self.status, self.message = 1, ""
        self.plant_seen = False
        self.finished_unix_s: float | None = None

    def finish(self, status: int, message: str) -> None:
        if not self.done.is_set():
            self.status, self.message = status, message
            self.finished_unix_s = time.time()
            self.done.set()

    def on_plant(self, sample) -> None:
        import zenoh  # on use: see the module docstring

        if sample.kind == zenoh.SampleKind.PUT:
            self.plant_seen = True
        elif self.plant_seen:
            self.finish(1, "the plant went away (its liveliness token disappeared) before the end of the run")

    def wait(self, startup_timeout_s: float) -> int:
        """Block until the run ends, or no plant appeared in ``startup_timeout_s``; the status."""
        deadline = time.monotonic() + startup_timeout_s
        while not self.done.wait(0.1):  # short waits keep Ctrl-C responsive
            if time.monotonic() > deadline:
                self.check_startup(startup_timeout_s)
        return self.status

    def check_startup(self, startup_timeout_s: float) -> None:
        """End the run with status 1 if no plant appeared within ``startup_timeout_s``."""
        if not self.plant_seen:
            self.finish(1, f"no plant on run {self.run} after {startup_timeout_s:g} s")

"""Real time's clock: step k starts at start + k T, and its torques are due by start + k T + deadline.

It also says when to look for the torques while the plant waits. Each poll of the torque
channels is a wake-up, and on 2 shared cores wake-ups are what a step costs: so the first
sleep of a wait goes to just before the torques usually arrive, then short polls follow.
"Usually" is a running mean of how long after its states a torque comes in, learnt only from
torques found after an empty poll (they arrived within the last poll interval). A torque found
at the first look may have waited for an unknown time, so it only lowers the estimate: learning
from it made the estimate ratchet up to the deadline.

A plant that wakes up more than a period late (its host stalled it, or it was stopped) has
not lived through that time. With ``pause`` (the default of ``coop run``) its simulated world
pauses: the clock is re-anchored so that the late period starts now, and the slip is counted
(:attr:`PeriodClock.slips`, :attr:`PeriodClock.slip_s`). Without it (``--plant-slip
catch-up``, a strict wall clock) the missed periods run back to back on held torques, as if
the robots had lived through the stall with frozen controllers; the slips are counted all the
same.

Times are ``time.perf_counter`` seconds; the clock and the sleep are the caller's, so that
the tests can script them.
"""

from __future__ import annotations

import time
from collections.abc import Callable

#: Sleep between two polls of the torque channels while waiting [s].
POLL_S = 50e-6
#: A torque already there at the first look lowers the typical wait by this fraction.
EARLY_DECAY = 0.005
#: Weight of one torque found after an empty poll in the running mean of the wait.
LEARN_RATE = 0.05


class PeriodClock:
    """The start and deadline of every period, and the polls of a wait.

    Args:
        T: control period [s].
        deadline_s: time after the start of step k by which torque k must be in [s].
        clock: the time now [s].
        sleep: sleeps for a duration [s].
        pause: a period that starts more than T late re-anchors the clock (the simulated
            world pauses) instead of being caught up.

    Attributes:
        start: clock at step 0's start [s], None before it; moved later by every pause.
        start_late_s: for each step so far, how late its start was, after start + k T [s].
        expected_s: typical wait for a torque after the states went out [s].
        slips: stalls: periods that started more than T late (with catch-up, the late
            periods that follow one are the same stall).
        slip_s: how late those periods started, in all [s] (with ``pause``: the wall time
            the simulated world stood still).
    """

    def __init__(
        self,
        T: float,
        deadline_s: float,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
        pause: bool = True,
    ):
        self.T, self.deadline_s, self.pause = T, deadline_s, pause
        self._clock, self._sleep = clock, sleep
        self.start: float | None = None
        self.start_late_s: list[float] = []
        self.expected_s = 0.0
        self.slips = 0
        self.slip_s = 0.0
        self.polls = 0  # sleeps while waiting for torques, in all (each one a wake-up)
        self._since = 0.0  # clock when the current wait began [s]
        self._sleeps = 0  # sleeps so far in the current wait

    def period_start(self, k: int) -> float:
        """Sleep until step k's start, start + k T, unless it is past; the clock then [s].

        The lateness it records comes from the sleep's wake-up, or from the previous period's
        overrun: the plant's own work after a late torque's deadline can spill into this period.
        A start more than T late is a slip; with ``pause`` the clock moves on by it, so this
        period starts now, on time, and the next ones follow from here.
        """
        now = self._clock()
        if self.start is None:
            self.start = now
        due = self.start + k * self.T
        if due > now:
            self._sleep(due - now)
            now = self._clock()
        late = now - due
        # Caught up, the periods after a stall start late too: one stall, one slip.
        caught_up = not (self.start_late_s and self.start_late_s[-1] > self.T)
        if late > self.T and (self.pause or caught_up):
            self.slips += 1
            self.slip_s += late
            if self.pause:
                self.start += late
        self.start_late_s.append(late)  # as it happened, paused or not
        return now

    def deadline(self, k: int) -> float:
        """start + k T + deadline: when torque k must be in [s]."""
        assert self.start is not None, "period_start(0) comes first"
        return self.start + k * self.T + self.deadline_s

    def begin_wait(self, now: float) -> None:
        """The states of a step went out at ``now`` [s]; the wait for its torques begins."""
        self._since, self._sleeps = now, 0

    def poll(self, now: float, until: float) -> None:
        """Nothing missing came in yet at ``now``: sleep until the next look, at most to ``until``."""
        first = self.expected_s - (now - self._since) - POLL_S
        self._sleep(min(max(first, POLL_S), until - now))
        self._sleeps += 1
        self.polls += 1

    def found(self, arrived: float) -> None:
        """A torque of the step waited for was found at ``arrived`` [s]: learn the typical wait.

        A wait longer than the deadline teaches nothing: it spanned a stall of the plant
        itself (the torque was found when the plant woke), and learning from it made every
        wait of the next half second sleep to the deadline."""
        waited = arrived - self._since
        if waited > self.deadline_s:
            return
        if self._sleeps >= 2:
            self.expected_s += LEARN_RATE * (waited - self.expected_s)
        else:
            self.expected_s *= 1.0 - EARLY_DECAY

"""plant.period_clock.PeriodClock with a scripted clock: period starts, deadlines, the polls of
a wait and the learnt typical wait, against closed forms (exact to 1e-12 s)."""

from __future__ import annotations

import pytest

from plant.period_clock import EARLY_DECAY, LEARN_RATE, POLL_S, PeriodClock


class FakeTime:
    """Stands in for time.perf_counter and time.sleep: a sleep moves the clock on exactly."""

    def __init__(self, now: float = 100.0):
        self.now, self.slept = now, []

    def clock(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.now += s


def make(T=1e-3, deadline=0.9e-3, pause=True):
    t = FakeTime()
    return t, PeriodClock(T, deadline, clock=t.clock, sleep=t.sleep, pause=pause)


def test_periods_start_at_start_plus_kT_and_record_their_lateness():
    t, c = make()
    assert c.period_start(0) == 100.0 and c.start == 100.0 and t.slept == []
    t.now += 0.2e-3  # the plant's step took 0.2 ms: sleep the rest of the period
    assert c.period_start(1) == pytest.approx(100.001, abs=1e-12)
    assert t.slept == [pytest.approx(0.8e-3, abs=1e-12)]
    t.now += 1.3e-3  # an overrun: step 2 is already 0.3 ms late, no sleep
    assert c.period_start(2) == pytest.approx(100.0023, abs=1e-12) and len(t.slept) == 1
    assert c.start_late_s == [0.0, pytest.approx(0.0, abs=1e-12), pytest.approx(0.3e-3, abs=1e-12)]
    assert c.deadline(2) == pytest.approx(100.0 + 2e-3 + 0.9e-3, abs=1e-12)


def test_a_start_more_than_a_period_late_pauses_the_world_and_is_counted():
    t, c = make()
    c.period_start(0)
    t.now += 0.999e-3  # 1 us early for step 1: sleeps, no slip
    c.period_start(1)
    assert c.slips == 0
    t.now += 101e-3  # the plant was stopped for about 100 ms during step 1
    assert c.period_start(2) == pytest.approx(100.102, abs=1e-12)
    assert c.slips == 1 and c.slip_s == pytest.approx(100e-3, abs=1e-12)
    assert c.start == pytest.approx(100.1, abs=1e-12)  # re-anchored: step 2 starts now
    assert c.start_late_s[-1] == pytest.approx(100e-3, abs=1e-12)  # recorded as it happened
    assert c.deadline(2) == pytest.approx(100.102 + 0.9e-3, abs=1e-12)
    t.now += 0.3e-3
    assert c.period_start(3) == pytest.approx(100.103, abs=1e-12)  # the next ones follow on
    assert c.slips == 1


def test_a_start_late_by_up_to_a_period_is_no_slip():
    t, c = make()
    c.period_start(0)
    t.now += 2e-3  # step 1 exactly T late: caught up, not paused
    c.period_start(1)
    assert c.slips == 0 and c.start == 100.0


def test_catch_up_keeps_the_strict_wall_clock_and_counts_the_slip():
    t, c = make(pause=False)
    c.period_start(0)
    t.now += 101e-3
    assert c.period_start(1) == pytest.approx(100.101, abs=1e-12)
    assert c.start == 100.0 and c.slips == 1 and c.slip_s == pytest.approx(100e-3, abs=1e-12)
    assert c.period_start(2) == pytest.approx(100.101, abs=1e-12)  # back to back, no sleep
    assert c.slips == 1  # 99 ms late still, but the same stall
    t.now += 0.5e-3
    c.period_start(200)  # caught up: on time again
    t.now += 50e-3
    c.period_start(201)
    assert c.slips == 2 and c.slip_s == pytest.approx(100e-3 + 49e-3, abs=1e-9)  # 100.25 - 100.201


def waiting(expected_s: float = 0.4e-3):
    """A clock at step 0 whose typical wait is ``expected_s``, its wait for torques begun."""
    t, c = make()
    c.period_start(0)
    c.expected_s = expected_s
    c.begin_wait(t.now)
    return t, c, c.deadline(0)


def test_the_first_sleep_goes_to_just_before_the_typical_wait_then_short_polls():
    t, c, until = waiting()
    c.poll(t.now, until)
    assert t.slept[-1] == pytest.approx(0.4e-3 - POLL_S, abs=1e-12)
    c.poll(t.now, until)  # past the typical wait: the shortest poll
    assert t.slept[-1] == pytest.approx(POLL_S, abs=1e-12)
    t.now = until - 10e-6
    c.poll(t.now, until)  # never beyond the deadline
    assert t.slept[-1] == pytest.approx(10e-6, abs=1e-12)


def test_the_typical_wait_is_learnt_only_from_torques_found_after_an_empty_poll():
    t, c = make()
    c.period_start(0)
    c.expected_s = 0.4e-3
    c.begin_wait(t.now)
    c.found(t.now + 0.8e-3)  # there at the first look: it may have waited, only lower
    assert c.expected_s == pytest.approx(0.4e-3 * (1 - EARLY_DECAY), rel=1e-12)
    c.begin_wait(t.now)
    c.poll(t.now, c.deadline(0))
    c.found(t.now)  # after one sleep: still the first look after the long sleep
    assert c.expected_s == pytest.approx(0.4e-3 * (1 - EARLY_DECAY) ** 2, rel=1e-12)
    before = c.expected_s
    c.begin_wait(t.now)
    start = t.now
    c.poll(t.now, start + 1)
    c.poll(t.now, start + 1)  # an empty poll, then found 0.8 ms after the states: learn from it
    c.found(start + 0.8e-3)
    assert c.expected_s == pytest.approx(before + LEARN_RATE * (0.8e-3 - before), rel=1e-12)
    assert c.expected_s > before  # a later torque raises the typical wait


def test_a_new_clock_expects_nothing_so_its_first_wait_polls_at_once():
    """Before any torque was seen, the first sleep is the shortest poll, not one to the
    deadline: a wrong start value (1 s, say) would hold every early torque until its
    deadline for thousands of steps."""
    t, c = make()
    c.period_start(0)
    c.begin_wait(t.now)
    c.poll(t.now, c.deadline(0))
    assert c.expected_s == 0.0 and t.slept == [pytest.approx(POLL_S, abs=1e-12)]


def test_a_pause_right_after_a_pause_pauses_again():
    """Two stalls in a row: each re-anchors the clock (no catch-up from the first)."""
    t, c = make()
    c.period_start(0)
    t.now += 5e-3
    c.period_start(1)
    t.now += 3e-3
    assert c.period_start(2) == pytest.approx(100.008, abs=1e-12)
    assert c.slips == 2 and c.slip_s == pytest.approx(4e-3 + 2e-3, abs=1e-12)
    assert c.deadline(2) == pytest.approx(100.008 + 0.9e-3, abs=1e-12)


def test_a_wait_that_spanned_a_stall_of_the_plant_teaches_nothing():
    """The plant stopped for 100 ms in its wait finds the torque when it wakes: that 100 ms is
    not how long torques take, and learning it (0.05 x 100 ms = +5 ms) made the next waits
    sleep to the deadline."""
    t, c, until = waiting()
    c.poll(t.now, until)
    c.poll(t.now, until)  # two empty polls: the next find would be learnt from
    c.found(t.now + 0.1)  # found after the stall
    assert c.expected_s == 0.4e-3
    c.found(100.0007)  # 0.7 ms after the states, within the deadline: learnt as before
    assert c.expected_s == pytest.approx(0.4e-3 + LEARN_RATE * (0.7e-3 - 0.4e-3), abs=1e-12)


def test_the_edges_are_strict_and_exact_in_binary():
    """T = 2^-10 s and times in whole multiples of it (exact in float64): a start exactly T late
    is no slip, and without pause a period after one exactly T late counts as caught up."""
    T = 2.0**-10
    t, c = make(T=T, deadline=T / 2, pause=False)
    c.period_start(0)
    t.now = 100.0 + 2 * T  # step 1 exactly one period late
    c.period_start(1)
    assert c.start_late_s[-1] == T and c.slips == 0
    t.now = 100.0 + 3.5 * T  # step 2 1.5 periods late, after a start that was no slip
    c.period_start(2)
    assert c.slips == 1 and c.slip_s == 1.5 * T and c.start == 100.0  # no pause: not re-anchored


def test_a_torque_found_exactly_at_the_deadline_still_teaches():
    deadline = 2.0**-11
    t, c = make(deadline=deadline)
    c.begin_wait(100.0)
    for _ in range(2):
        c.poll(t.now, 100.0 + deadline)
    c.found(100.0 + deadline)
    assert c.expected_s == pytest.approx(LEARN_RATE * deadline, abs=1e-15)


def test_polls_count_every_sleep_of_every_wait_and_the_default_is_to_pause():
    t = FakeTime()
    c = PeriodClock(1e-3, 0.9e-3, clock=t.clock, sleep=t.sleep)
    assert c.polls == 0 and c.pause is True
    for k in range(3):
        c.begin_wait(t.now)
        c.poll(t.now, t.now + 0.9e-3)
        c.poll(t.now, t.now + 0.9e-3)
        assert c.polls == 2 * (k + 1)

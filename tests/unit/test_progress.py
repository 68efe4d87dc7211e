"""coop/launch/progress.py: the progress into a file or a pipe, and its real-time factor.

The wall clock is a parameter of Progress: here a list of instants the test walks through, so
that every figure is exact (no wall time is measured). The stream is an io.StringIO, which is
no terminal, as a log file is not. A whole run piped into a file is
tests/integration/test_experiment.py's.
"""

from __future__ import annotations

import io
import re

import pytest

from coop.launch.progress import (
    LINE_EVERY_S,
    LINE_SHARE,
    RTF_MIN_SHARE,
    RTF_MIN_WALL_S,
    Progress,
    RunsProgress,
)
from coop.scenario import load_scenario
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))  # 6 s at T = 1 ms: a call every 250 steps is shown


class Clock:
    """Wall time [s] set by the test."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _drive(rtf: float, start_wall_s: float = 0.0) -> tuple[str, Progress]:
    """Feed a Progress every step of SHORT at a steady real-time factor ``rtf``, the first
    update ``start_wall_s`` after the clock's origin; the text it wrote."""
    clock, out = Clock(), io.StringIO()
    progress = Progress(SHORT, stream=out, clock=clock)
    clock.now += start_wall_s
    t0 = clock.now
    for k in range(SHORT.n_steps):
        t = k * SHORT.control_period_s
        clock.now = t0 + t / rtf
        progress(k, t)
    progress.close()
    return out.getvalue(), progress


@pytest.mark.parametrize("rtf", [0.3, 1.7, 40.0])
def test_into_a_file_lines_without_carriage_returns_and_a_bounded_count(rtf):
    text, progress = _drive(rtf)
    assert "\r" not in text
    lines = text.splitlines()
    wall_s = SHORT.duration_s / rtf
    # one per tenth of the run, plus one per LINE_EVERY_S of wall time between them
    bound = round(1 / LINE_SHARE) + int(wall_s / LINE_EVERY_S)
    assert 1 <= len(lines) == progress.lines <= bound, lines
    assert all(re.fullmatch(r"  \d+\.\d/6 s sim \(\d+ %\), \w+(, RTF \d+\.\d\d)?", line) for line in lines), (
        lines
    )
    if rtf == 1.7:  # 3.5 s of wall time: the tenths only, the last at 5.8 s of the 6 (the loop's last call)
        assert len(lines) == 9


def test_the_first_rtf_shown_is_the_runs_and_waits_until_it_means_something():
    """The run's start-up (here 7 s before the first step) is not in it, and it is shown only
    after RTF_MIN_WALL_S and RTF_MIN_SHARE of the run: at a steady 2.0 it reads 2.00."""
    text, _ = _drive(2.0, start_wall_s=7.0)
    shown = [(float(t), m) for t, m in re.findall(r"  (\d+\.\d)/6 s sim \(\d+ %\), \w+(, RTF [\d.]+)?", text)]
    first = next(i for i, (_, m) in enumerate(shown) if m)
    assert shown[first][1] == ", RTF 2.00"
    t_first = shown[first][0]
    assert t_first >= max(RTF_MIN_SHARE * SHORT.duration_s, 2.0 * RTF_MIN_WALL_S) - 1e-9
    assert all(not m for _, m in shown[:first])  # none before


def test_before_it_means_something_no_rtf_and_no_division_by_a_tiny_wall_time():
    clock, out = Clock(), io.StringIO()
    progress = Progress(SHORT, stream=out, clock=clock)
    progress(0, 0.0)
    clock.now += 1e-6  # the first steps of a run: 0.25 s of sim time in a microsecond of wall time
    assert progress.rtf(0.25, clock.now) is None
    clock.now += RTF_MIN_WALL_S
    assert progress.rtf(0.25, clock.now) is None  # a second, but under 5 % of the run (0.3 s)
    assert progress.rtf(0.5, clock.now) == pytest.approx(0.5 / (RTF_MIN_WALL_S + 1e-6), rel=1e-12)


def test_a_silent_stretch_gets_a_line_every_few_seconds_of_wall_time():
    """A run that crawls (here 1 % of the run in 12 s) still says it is alive."""
    clock, out = Clock(), io.StringIO()
    progress = Progress(SHORT, stream=out, clock=clock)
    for i in range(30):  # 30 updates 0.4 s of wall time apart, 2 ms of sim time each
        clock.now = 100.0 + 0.4 * i
        progress(0, 0.002 * i)  # k = 0: no update is skipped
    assert LINE_EVERY_S == 5.0
    assert out.getvalue().count("\n") == 2  # at 5.2 and 10.4 s of wall time


def test_disabled_writes_nothing():
    out = io.StringIO()
    progress = Progress(SHORT, enabled=False, stream=out)
    for k in range(0, SHORT.n_steps, 250):
        progress(k, k * SHORT.control_period_s)
    progress.close()
    progress.close()  # twice: harmless
    assert out.getvalue() == ""


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize(
    ("runs", "every_s", "expected"), [(12, 1.0, 10), (200, 0.1, 10), (3, 1.0, 3), (12, 6.0, 12)]
)
def test_a_studys_runs_into_a_file_are_lines_at_each_tenth_or_after_a_quiet_while(runs, every_s, expected):
    """RunsProgress: one line a tenth of the runs (and the last), or the first run done after
    LINE_EVERY_S without a line; no carriage return. ``every_s``: wall time between runs [s].
    The counts: 12 runs a second apart: the tenths (1.2 runs each) give a line at runs 2, 3, 4,
    5, 6, 8, 9, 10, 11, 12 (10); 200 runs: every 20th (10); 3 runs: each one is a third (3);
    12 runs 6 s apart: every run comes after more than LINE_EVERY_S (12)."""
    clock, out = Clock(), io.StringIO()
    with RunsProgress(runs, "delay", stream=out, clock=clock) as done:
        for k in range(runs):
            clock.now += every_s
            done(f"r{k}")
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == expected, lines
    assert lines[-1] == f"  delay: {runs}/{runs} runs (100 %) in {runs * every_s:.0f} s, last r{runs - 1}"
    assert all(re.fullmatch(r"  delay: \d+/\d+ runs \(\d+ %\) in \d+ s, last r\d+", line) for line in lines)


def test_a_studys_runs_on_a_terminal_are_a_bar_and_disabled_they_are_nothing():
    tty = _Tty()
    with RunsProgress(4, "delay", stream=tty) as done:
        for _ in range(4):
            done("x")
    assert "\r" in tty.getvalue() and "4/4" in tty.getvalue()
    quiet = io.StringIO()
    with RunsProgress(4, "delay", enabled=False, stream=quiet) as done:
        done("x")
        done.write("a line")
    assert quiet.getvalue() == ""

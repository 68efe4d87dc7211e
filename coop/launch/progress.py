"""What ``coop run`` shows while and after it runs: the progress and the summary.

On a terminal the progress is a tqdm bar over sim time, redrawn in place. Into a file or a pipe
(a log, a CI job) a redrawn bar is one endless "line" of carriage-return frames (18 KB for the
paper, issue 32), so there it is a plain line every :data:`LINE_SHARE` of the run, or after
:data:`LINE_EVERY_S` of wall time without one, whichever comes first: at most
1 / LINE_SHARE + wall / LINE_EVERY_S lines.

The real-time factor is sim time over wall time from the first update on (the clock starts
with the simulation's, not with the process: start-up is not in it), and it is shown only once
it means something: after :data:`RTF_MIN_WALL_S` of wall time and :data:`RTF_MIN_SHARE` of the
run. Taken over the first few steps it read 30 568 (issue 32).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from tqdm import tqdm

if TYPE_CHECKING:
    from collections.abc import Callable

    from coop.scenario import Scenario

#: Not a terminal: a line after this much wall time without one [s] ...
LINE_EVERY_S = 5.0
#: ... or each time this share of the run's sim time has passed.
LINE_SHARE = 0.1
#: The real-time factor is shown once this much wall time [s] and this share of the run have passed.
RTF_MIN_WALL_S = 1.0
RTF_MIN_SHARE = 0.05


class Progress:
    """Sim time, the real-time factor and the current phase, as a bar or as lines (see above).

    Args:
        scenario: the run's scenario (duration, phases, control period).
        enabled: False: show nothing.
        stream: where to write (default sys.stderr); a bar only if it is a terminal.
        clock: wall clock [s] (default time.perf_counter).
        stop_after_s: the run stops after this much sim time (``--duration``) [s]; None: the
            scenario's duration.
    """

    def __init__(
        self,
        scenario: Scenario,
        enabled: bool = True,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.perf_counter,
        stop_after_s: float | None = None,
    ):
        self.scenario, self.enabled, self.clock = scenario, enabled, clock
        self.stream = stream if stream is not None else sys.stderr
        end_s = scenario.duration_s if stop_after_s is None else min(stop_after_s, scenario.duration_s)
        self.total_s = round(end_s, 3)
        self.every = max(1, round(0.25 / scenario.control_period_s))
        is_tty = getattr(self.stream, "isatty", lambda: False)
        self.bar = (
            tqdm(
                total=self.total_s,
                unit="s",
                file=self.stream,
                bar_format="{l_bar}{bar}| {n:.1f}/{total:g} s sim [{elapsed}<{remaining}{postfix}]",
            )
            if enabled and is_tty()
            else None
        )
        self.origin: tuple[float, float] | None = None  # (wall [s], sim time [s]) of the first update
        self.next_share = LINE_SHARE  # the next share of the run that gets a line
        self.last_line_wall: float | None = None
        self.lines = 0
        self.closed = False

    def rtf(self, t: float, wall: float) -> float | None:
        """Sim time over wall time since the first update, or None while it means nothing yet."""
        if self.origin is None:
            return None
        wall0, t0 = self.origin
        if wall - wall0 < RTF_MIN_WALL_S or t - t0 < RTF_MIN_SHARE * self.total_s:
            return None
        return (t - t0) / (wall - wall0)

    def __call__(self, k: int, t: float) -> None:
        if k % self.every or not self.enabled:
            return
        wall = self.clock()
        if self.origin is None:
            self.origin = (wall, t)
            self.last_line_wall = wall
        rtf = self.rtf(t, wall)
        phase = self.scenario.phase_at(t).name
        if self.bar is not None:
            self.bar.n = round(t, 3)
            self.bar.set_postfix_str(f"RTF {rtf:.2f}, {phase}" if rtf else phase, refresh=False)
            self.bar.refresh()
            return
        share = t / self.total_s if self.total_s > 0 else 1.0
        last = self.last_line_wall if self.last_line_wall is not None else wall
        due = wall - last >= LINE_EVERY_S
        if share + 1e-9 >= self.next_share or due:
            while self.next_share <= share + 1e-9:
                self.next_share += LINE_SHARE
            self.last_line_wall = wall
            self.lines += 1
            rtf_text = f", RTF {rtf:.2f}" if rtf else ""
            print(
                f"  {t:.1f}/{self.total_s:g} s sim ({100 * share:.0f} %), {phase}{rtf_text}",
                file=self.stream,
                flush=True,
            )

    def close(self) -> None:
        """End the bar (at the run's end); closing twice is harmless."""
        if self.closed:
            return
        self.closed = True
        if self.bar is not None:
            self.bar.n = self.total_s
            self.bar.close()


class RunsProgress:
    """A study's runs done, as :class:`Progress` shows a run: on a terminal a tqdm bar over the
    runs; into a file or a pipe a plain line each :data:`LINE_SHARE` of the runs, or at the
    first run done after :data:`LINE_EVERY_S` of wall time without one, and always at the
    last. A context manager; call it once a run is done, with its label.

    Args:
        total: the study's number of runs.
        desc: the bar's or the lines' name (the study's folder).
        enabled: False: show nothing.
        stream: where to write (default sys.stderr).
        clock: wall clock [s] (default time.perf_counter).
    """

    def __init__(
        self,
        total: int,
        desc: str,
        enabled: bool = True,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ):
        self.total, self.desc, self.enabled, self.clock = total, desc, enabled, clock
        self.stream = stream if stream is not None else sys.stderr
        is_tty = getattr(self.stream, "isatty", lambda: False)
        self.bar = (
            tqdm(total=total, unit="run", desc=desc, file=self.stream) if enabled and is_tty() else None
        )
        self.done, self.lines, self.next_share = 0, 0, LINE_SHARE
        self.start = self.last_line_wall = clock()

    def __enter__(self) -> RunsProgress:
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.close()

    def write(self, text: str) -> None:
        """A line of its own (above the bar on a terminal)."""
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def __call__(self, label: str = "") -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update()
            return
        if not self.enabled:
            return
        wall, share = self.clock(), self.done / self.total if self.total else 1.0
        if (
            share + 1e-9 >= self.next_share
            or wall - self.last_line_wall >= LINE_EVERY_S
            or self.done == self.total
        ):
            while self.next_share <= share + 1e-9:
                self.next_share += LINE_SHARE
            self.last_line_wall, self.lines = wall, self.lines + 1
            last = f", last {label}" if label else ""
            runs = f"{self.done}/{self.total} runs ({100 * share:.0f} %)"
            print(
                f"  {self.desc}: {runs} in {wall - self.start:.0f} s{last}",
                file=self.stream,
                flush=True,
            )


def _fmt(value, spec: str) -> str:
    # A run that lost the object has NaN errors, written as null in metrics.json.
    return "n/a" if value is None else format(value, spec)


def print_summary(metrics: dict, out: Path) -> None:
    print(f"run directory: {out}")
    print(
        f"  {_fmt(metrics['sim_time_s'], '.1f')} s simulated in {_fmt(metrics['wall_s'], '.1f')} s "
        f"(real-time factor {_fmt(metrics['real_time_factor'], '.2f')}); object held: "
        f"{metrics['object_held']}, slip {_fmt(metrics['object_slip_mm'], '.2f')} mm"
    )
    for name, r in metrics["robots"].items():
        print(
            f"  {name}: force RMS error {_fmt(r['force_rms_err_N'], '.3f')} N "
            f"(max {_fmt(r['force_max_err_N'], '.3f')}), "
            f"tracking RMS {_fmt(r['track_rms_mm'], '.3f')} mm (max {_fmt(r['track_max_mm'], '.3f')}), "
            f"velocity RMS error {_fmt(r['velocity_rms_err_rad_s'], '.4f')} rad/s"
        )

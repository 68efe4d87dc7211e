"""What ``coop run`` shows while and after it runs: the progress bar and the summary."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

from tqdm import tqdm

if TYPE_CHECKING:
    from coop.scenario import Scenario


class Progress:
    """A tqdm bar over sim time, with the real-time factor and the current phase."""

    def __init__(self, scenario: Scenario, enabled: bool = True):
        self.scenario = scenario
        self.bar = tqdm(
            total=round(scenario.duration_s, 3),
            unit="s",
            disable=not enabled,
            bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} s sim [{elapsed}<{remaining}{postfix}]",
        )
        self.start = time.perf_counter()
        self.every = max(1, round(0.25 / scenario.control_period_s))

    def __call__(self, k: int, t: float) -> None:
        if k % self.every:
            return
        wall = time.perf_counter() - self.start
        self.bar.n = round(t, 3)
        self.bar.set_postfix_str(
            f"RTF {t / wall if wall > 0 else 0:.2f}, {self.scenario.phase_at(t).name}", refresh=False
        )
        self.bar.refresh()

    def close(self) -> None:
        self.bar.n = round(self.scenario.duration_s, 3)
        self.bar.close()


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

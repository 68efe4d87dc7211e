"""Desired pushing force lambda_d(t) [N], the feed-forward term J_phi^T lambda_d of eq. (11).

Piecewise in time, 0 outside every segment. Segment k covers start_s <= t < end_s, except
the last segment (in time) which also includes its end_s, so the paper's profile

    lambda_d(t) = 3.0 (t - 15)                        15 <= t < 25
                = 30 + 10 sin(6 pi (t - 25) / 40)     25 <= t <= 65
                = 30 - 3.0 (t - 65)                   65 <  t <= 75

is written as three segments, each one of

    kind "ramp":  lambda = value_N + slope_N_per_s (t - start_s)
    kind "sine":  lambda = value_N + amplitude_N sin(rate_rad_s (t - start_s)).

(At t = 65 s the paper's sine and our ramp agree: 30 + 10 sin(6 pi) = 30.)
lambda_d is a magnitude along each robot's push direction (the constraint normal); the
tangential desired forces f_dy, f_dz are those of coop.scenario.tangential_force (0 unless the scenario
sets force.tangential). Time t [s] is the scenario time.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from coop.errors import ConfigError
from coop.scenario.spec import FORCE_KINDS, ForceSegment, Scenario


class DesiredForce:
    """lambda_d(t) [N] from a sequence of ForceSegment (any order, non-overlapping)."""

    def __init__(self, segments: Sequence[ForceSegment]):
        self.segments = tuple(sorted(segments, key=lambda s: s.start_s))
        # the scenario loader checks these too; a DesiredForce may also be built by hand
        for k, s in enumerate(self.segments):
            if s.kind not in FORCE_KINDS:
                raise ConfigError(f"force.segments[{k}].kind", s.kind, f"use one of {', '.join(FORCE_KINDS)}")
            if not s.end_s > s.start_s:
                raise ConfigError(f"force.segments[{k}].end_s", s.end_s, f"must be > start_s = {s.start_s:g}")
            if k and s.start_s < self.segments[k - 1].end_s:
                raise ConfigError(f"force.segments[{k}].start_s", s.start_s, "segments may not overlap")

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> DesiredForce:
        return cls(scenario.force_segments)

    @staticmethod
    def _formula(s: ForceSegment, t: np.ndarray) -> np.ndarray:
        if s.kind == "ramp":
            return s.value_N + s.slope_N_per_s * (t - s.start_s)
        return s.value_N + s.amplitude_N * np.sin(s.rate_rad_s * (t - s.start_s))

    def values(self, t: ArrayLike) -> np.ndarray:
        """lambda_d [N] at every time of t (any shape), as a float array of the same shape."""
        t = np.asarray(t, dtype=float)
        out = np.zeros_like(t)
        last = len(self.segments) - 1
        for k, s in enumerate(self.segments):
            inside = (t >= s.start_s) & ((t <= s.end_s) if k == last else (t < s.end_s))
            out[inside] = self._formula(s, t[inside])
        return out

    def __call__(self, t: float) -> float:
        """lambda_d(t) [N] at one time t [s]."""
        last = len(self.segments) - 1
        for k, s in enumerate(self.segments):
            if s.start_s <= t < s.end_s or (k == last and t == s.end_s):
                return float(self._formula(s, np.asarray(t, dtype=float)))
        return 0.0

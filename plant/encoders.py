"""Joint encoders: how the plant's true joint positions become the measurements an agent gets.

Ideal by default. With ``encoder_counts_per_deg`` = c > 0, each reading is rounded to the
encoder's resolution 1/c deg (the A255 controller reads 200 counts per degree on joints 1-3);
with ``noise_std_rad`` > 0, seeded Gaussian noise is added before rounding (electrical noise on
the count, so the reading stays on the encoder's grid).
"""

from __future__ import annotations

import numpy as np


class Encoders:
    """Measurement model q_measured = round((q + noise) / resolution) * resolution [rad]."""

    def __init__(self, counts_per_deg: float = 0.0, noise_std_rad: float = 0.0, seed: int = 0):
        self.resolution_rad = np.deg2rad(1.0 / counts_per_deg) if counts_per_deg > 0 else 0.0
        self.noise_std_rad = float(noise_std_rad)
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_scenario(cls, scenario) -> Encoders:
        s = scenario.sensing
        return cls(s.encoder_counts_per_deg, s.noise_std_rad, s.seed)

    def measure(self, q_true: np.ndarray) -> np.ndarray:
        """One reading of the joint positions [rad]."""
        q = np.array(q_true, dtype=float)
        if self.noise_std_rad > 0:
            q = q + self.rng.normal(0.0, self.noise_std_rad, size=q.shape)
        if self.resolution_rad > 0:
            q = np.round(q / self.resolution_rad) * self.resolution_rad
        return q

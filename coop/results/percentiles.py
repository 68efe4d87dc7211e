"""The p50 / p99 / max summary of a set of durations, as metrics.json and dashboard.json hold it
("latency_us", "period_start_late_us", "dashboard_lag_s", "flush_s")."""

from __future__ import annotations

import numpy as np

KEYS = ("p50", "p99", "max")


def percentiles(values, scale: float = 1.0) -> dict[str, float] | None:
    """p50, p99 and max of ``values`` times ``scale`` (1e6: seconds to µs); None if empty."""
    x = np.asarray(values, dtype=float) * scale
    if not x.size:
        return None
    return {"p50": float(np.percentile(x, 50)), "p99": float(np.percentile(x, 99)), "max": float(x.max())}

"""coop/results/percentiles.py: the p50 / p99 / max summary against closed forms.

For 1, 2, ..., 100, numpy's linear interpolation gives p50 = 50.5 and p99 = 1 + 0.99 * 99 =
99.01 (exact to rounding, 1e-12); max is 100.
"""

from __future__ import annotations

import pytest

from coop.results.percentiles import KEYS, percentiles
from plant.zenoh_exchange import _percentiles_us


def test_closed_form_and_scale():
    got = percentiles(range(1, 101))
    assert got == {
        "p50": pytest.approx(50.5, abs=1e-12),
        "p99": pytest.approx(99.01, abs=1e-12),
        "max": 100.0,
    }
    us = percentiles([1e-6, 3e-6], 1e6)
    assert us == {"p50": pytest.approx(2.0), "p99": pytest.approx(2.98), "max": pytest.approx(3.0)}


def test_empty_is_none_and_the_metrics_keys_stay():
    assert percentiles([]) is None
    assert _percentiles_us([]) == dict.fromkeys(KEYS)  # metrics.json keeps its keys, each None

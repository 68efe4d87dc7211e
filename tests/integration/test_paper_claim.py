"""The paper's claim in CI (issue 12, section 3): with the A255's encoders, 200 counts/deg,
a backward difference of the quantized positions is far worse than the observer, while the
observer does as well as the true velocity (the oracle).

In process, the short scenario (6 s: approach, lift, one circle, put-down) with
``sensing.encoder_counts_per_deg = 200``, once per velocity source; about 7 s each on 2
shared cores. The same comparison over the paper's 90 s is studies/velocity/table.md (the
paper run there: observer 0.0018 against difference 0.0565 rad/s, force RMS 0.254 against
the oracle's 0.244 N).

Measured on the short scenario (per robot a465 / a255), after main's physics change of
b144906 (elliptic cones, impratio 100, no noslip):

| velocity | force RMS err [N] | vel. est. RMS err [rad/s] |
|---|---|---|
| observer | 0.4061 / 0.4058 | 0.00185 / 0.00189 |
| difference | 1.5618 / 1.4980 | 0.05758 / 0.05372 |
| oracle | 0.4008 / 0.4007 | 0 |
"""

from __future__ import annotations

import pytest

from coop.launch.inproc import run_inproc
from coop.scenario import load_scenario
from coop.scenario.io import with_overrides
from coop.scenarios import bundled

ROBOTS = ("a465", "a255")
QUANTIZED = {"sensing.encoder_counts_per_deg": 200.0}


@pytest.fixture(scope="module")
def quantized(tmp_path_factory):
    """robot -> metrics of each velocity source, short scenario at 200 counts/deg."""
    short = load_scenario(bundled("short"))
    out = {}
    for velocity in ("observer", "difference", "oracle"):
        m = run_inproc(
            with_overrides(short, velocity=velocity, **QUANTIZED), tmp_path_factory.mktemp(velocity)
        )
        assert m["object_held"] is True and m["faults"] == [], (velocity, m)
        out[velocity] = m["robots"]
    return out


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_observer_keeps_the_oracle_force_error_at_200_counts_per_deg(quantized, robot):
    obs = quantized["observer"][robot]["force_rms_err_N"]
    oracle = quantized["oracle"][robot]["force_rms_err_N"]
    assert obs <= 1.1 * oracle, (obs, oracle)  # the claim; measured ratio 1.013 / 1.013
    assert obs < 0.51, obs  # measured 0.406 / 0.406 N: 1.25x


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_difference_velocity_error_is_ten_times_the_observer_at_200_counts_per_deg(quantized, robot):
    obs = quantized["observer"][robot]["velocity_rms_err_rad_s"]
    diff = quantized["difference"][robot]["velocity_rms_err_rad_s"]
    assert diff >= 10 * obs, (diff, obs)  # the claim; measured ratio 31.1 / 28.4
    assert obs < 0.0024, obs  # measured 0.00185 / 0.00189 rad/s: 1.25x
    # The quantization is applied: the difference of ideal positions errs 0.0001 rad/s
    # (studies/velocity/table.md), of 200 counts/deg ones 0.0576 / 0.0537 (bound 0.8x).
    assert diff > 0.043, diff

"""Desired pushing force lambda_d(t): the paper's piecewise profile, boundaries, continuity."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from coop.errors import ConfigError
from coop.scenario import ForceSegment, load_scenario
from coop.scenario.desired_force import DesiredForce
from coop.scenarios import bundled


def paper_lambda(t: float) -> float:
    """Section 4 of the paper, written exactly as printed."""
    if 15 <= t < 25:
        return 3.0 * (t - 15)
    if 25 <= t <= 65:
        return 30 + 10 * math.sin(6 * math.pi * (t - 25) / 40)
    if 65 < t <= 75:
        return 30 - 3.0 * (t - 65)
    return 0.0


@pytest.fixture(scope="module")
def paper():
    return DesiredForce.from_scenario(load_scenario(bundled("paper")))


@pytest.fixture(scope="module")
def short():
    return DesiredForce.from_scenario(load_scenario(bundled("short")))


def test_matches_the_paper_formula_everywhere(paper):
    edges = np.array([15.0, 25.0, 65.0, 75.0])
    t = np.concatenate(
        [
            np.linspace(-1.0, 91.0, 20001),
            [0.0, 90.0],
            edges,
            np.nextafter(edges, -np.inf),
            np.nextafter(edges, np.inf),
        ]
    )
    want = np.array([paper_lambda(x) for x in t])
    np.testing.assert_allclose(paper.values(t), want, rtol=0, atol=1e-12)
    np.testing.assert_allclose([paper(x) for x in t], want, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["paper", "short"])
def test_continuous_at_every_segment_boundary(name, request):
    force = request.getfixturevalue(name)
    for s in force.segments:
        for tb in (s.start_s, s.end_s):
            assert abs(force(np.nextafter(tb, -np.inf)) - force(tb)) < 1e-9
            assert abs(force(np.nextafter(tb, np.inf)) - force(tb)) < 1e-9


def test_paper_key_values(paper):
    assert paper(15.0) == 0.0 and paper(20.0) == pytest.approx(15.0, abs=1e-12)
    assert paper(25.0) == pytest.approx(30.0, abs=1e-12)
    assert paper(25.0 + 40.0 / 12) == pytest.approx(40.0, abs=1e-12)  # first crest of the sine
    assert paper(65.0) == pytest.approx(30.0, abs=1e-12) and paper(75.0) == pytest.approx(0.0, abs=1e-12)
    assert paper(14.999) == 0.0 and paper(75.001) == 0.0 and paper(90.0) == 0.0


def test_short_profile_peaks_at_15_plus_5(short):
    t = np.linspace(0.0, 6.0, 60001)
    v = short.values(t)
    assert v.max() == pytest.approx(20.0, abs=1e-6) and v.min() == 0.0
    assert short(3.0) == pytest.approx(15.0, abs=1e-12) and short(4.0) == pytest.approx(15.0, abs=1e-12)


def test_segment_covers_start_but_not_end_except_the_last():
    f = DesiredForce(
        [
            ForceSegment("ramp", 2.0, 3.0, 5.0, slope_N_per_s=1.0),
            ForceSegment("ramp", 0.0, 1.0, 1.0, slope_N_per_s=1.0),
        ]
    )  # any order
    assert f(0.0) == 1.0 and f(np.nextafter(1.0, 0.0)) == pytest.approx(2.0)
    assert f(1.0) == 0.0  # end of a segment that is not the last: excluded
    assert f(2.0) == 5.0 and f(3.0) == 6.0  # the last segment includes its end
    assert f(np.nextafter(3.0, 4.0)) == 0.0
    np.testing.assert_array_equal(f.values([0.0, 1.0, 2.0, 3.0, 3.5]), [1.0, 0.0, 5.0, 6.0, 0.0])


def test_sine_segment_formula():
    f = DesiredForce([ForceSegment("sine", 1.0, 4.0, 2.0, amplitude_N=3.0, rate_rad_s=0.7)])
    for t in np.linspace(1.0, 4.0, 31):
        assert f(t) == pytest.approx(2.0 + 3.0 * math.sin(0.7 * (t - 1.0)), abs=1e-12)


def test_no_segments_means_zero():
    f = DesiredForce([])
    assert f(3.0) == 0.0 and f.values(np.ones((2, 2))).shape == (2, 2)


PAPER_FORCE = DesiredForce.from_scenario(load_scenario(bundled("paper")))


@given(st.lists(st.floats(-5.0, 95.0), min_size=1, max_size=50))
def test_values_equals_call_for_any_times(ts):
    np.testing.assert_array_equal(PAPER_FORCE.values(ts), [PAPER_FORCE(t) for t in ts])


def test_overlapping_or_unknown_segments_are_config_errors():
    with pytest.raises(ConfigError, match="overlap"):
        DesiredForce([ForceSegment("ramp", 0.0, 2.0, 0.0), ForceSegment("ramp", 1.0, 3.0, 0.0)])
    with pytest.raises(ConfigError, match="kind"):
        DesiredForce([ForceSegment("step", 0.0, 2.0, 0.0)])

"""Quintic Hermite segment: boundary states, derivatives, the rest-to-rest closed form."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from coop.scenario.quintic import QuinticSegment, quintic_coefficients, quintic_hermite

vec = st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=300, deadline=None)
@given(t0=st.floats(-10.0, 10.0), T=st.floats(0.05, 20.0), p0=vec, v0=vec, a0=vec, p1=vec, v1=vec, a1=vec)
def test_boundary_states_are_exact(t0, T, p0, v0, a0, p1, v1, a1):
    seg = QuinticSegment(t0, t0 + T, p0, v0, a0, p1, v1, a1)
    # 1e-12 relative to what is summed: the coefficients (up to 20 * |a| T^2 / 2) over T^j
    size = 1.0 + np.abs(seg.coefficients).sum()
    for t, want in ((t0, (p0, v0, a0)), (t0 + T, (p1, v1, a1))):
        for j, (got, w) in enumerate(zip(seg(t), want)):
            np.testing.assert_allclose(got, w, rtol=0, atol=1e-12 * size / T**j)


def test_boundary_states_exact_1e_12_on_a_typical_segment():
    p0, v0, a0 = np.array([0.7, 0.0, 0.635]), np.zeros(3), np.zeros(3)
    p1, v1, a1 = np.array([0.7, 0.0, 0.635]), np.array([0.0, 0.0597, 0.0]), np.array([0.0, 0.0, -0.375])
    seg = QuinticSegment(19.0, 20.0, p0, v0, a0, p1, v1, a1)
    for got, want in zip(seg(19.0) + seg(20.0), (p0, v0, a0, p1, v1, a1)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(p0=vec, v0=vec, a0=vec, p1=vec, v1=vec, a1=vec)
def test_derivatives_match_central_differences(p0, v0, a0, p1, v1, a1):
    # h = 1e-5 s: truncation h^2/6 * (jerk or snap) <= ~1e-8 for |jerk|, |snap| <= ~1e3 here,
    # rounding 1e-16 * |p| / h <= ~1e-10; tolerance 1e-6 (relative to the derivative's scale).
    h, T = 1e-5, 2.0
    seg = QuinticSegment(1.0, 1.0 + T, p0, v0, a0, p1, v1, a1)
    t = np.linspace(1.0 + 2 * h, 1.0 + T - 2 * h, 101)
    p_plus, v_plus, _ = seg.sample(t + h)
    p_minus, v_minus, _ = seg.sample(t - h)
    _, v, a = seg.sample(t)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * h), v, rtol=0, atol=1e-6 * (1 + np.abs(v).max()))
    np.testing.assert_allclose((v_plus - v_minus) / (2 * h), a, rtol=0, atol=1e-6 * (1 + np.abs(a).max()))


def test_rest_to_rest_is_the_minimum_jerk_polynomial():
    p0, p1 = np.array([0.42, 0.0, 0.5]), np.array([0.543, 0.0, 0.605])
    seg = QuinticSegment.rest_to_rest(1.0, 15.0, p0, p1)
    t = np.linspace(1.0, 15.0, 1001)
    tau = ((t - 1.0) / 14.0)[:, None]
    p, v, a = seg.sample(t)
    np.testing.assert_allclose(
        p, p0 + (p1 - p0) * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        v, (p1 - p0) * (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / 14.0, rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(
        a, (p1 - p0) * (60 * tau - 180 * tau**2 + 120 * tau**3) / 14.0**2, rtol=0, atol=1e-12
    )


def test_coefficients_of_rest_to_rest():
    c = quintic_coefficients(3.0, [1.0], [0.0], [0.0], [3.0], [0.0], [0.0])
    np.testing.assert_allclose(c[:, 0], [1.0, 0.0, 0.0, 20.0, -30.0, 12.0], atol=1e-15)


def test_time_is_clamped_outside_the_segment():
    seg = QuinticSegment(0.0, 1.0, [0.0], [1.0], [2.0], [1.0], [3.0], [4.0])
    for got, want in zip(seg(-5.0), seg(0.0)):
        np.testing.assert_array_equal(got, want)
    for got, want in zip(seg(7.0), seg(1.0)):
        np.testing.assert_array_equal(got, want)


def test_scalar_call_equals_sample_and_one_shot_function():
    args = ([0.1, 0.2], [1.0, -1.0], [0.0, 3.0], [2.0, 0.0], [0.5, 0.5], [-1.0, 1.0])
    seg = QuinticSegment(0.5, 2.5, *args)
    P, V, A = seg.sample([1.3])
    for got, want in zip(seg(1.3), (P[0], V[0], A[0])):
        np.testing.assert_array_equal(got, want)
    for got, want in zip(quintic_hermite(1.3, 0.5, *args[:3], 2.5, *args[3:]), seg(1.3)):
        np.testing.assert_array_equal(got, want)
    assert seg(1.3)[0].shape == (2,)


@pytest.mark.parametrize("t1", [1.0, 0.5])
def test_empty_or_reversed_interval_is_refused(t1):
    with pytest.raises(ValueError):
        QuinticSegment(1.0, t1, [0.0], [0.0], [0.0], [1.0], [0.0], [0.0])

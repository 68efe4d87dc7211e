"""The velocity observer (13)-(14) (agents/observer.py) and the other velocity sources
(agents/velocity.py).

Error dynamics of the observer when its input qddot_r_hat is the true qddot. With
z = q - q_hat and the observer

    d/dt q_hat      = qdot_o_hat + (Lambda + k_d) z                     (13)
    d/dt qdot_o_hat = qddot_r_hat + k_d Lambda z                        (14)

one gets  z' = qdot - qdot_o_hat - (Lambda + k_d) z, and with qddot_r_hat = qddot

    z'' = qddot - (qddot + k_d Lambda z) - (Lambda + k_d) z'
        = -(Lambda + k_d) z' - k_d Lambda z,

a linear system with poles -Lambda and -k_d (21 and 12 rad/s with the a465's gains): z -> 0,
and qdot_hat = qdot_o_hat + (Lambda + k_d) z = qdot - z' -> qdot. From z(0) = z0 and
qdot_o_hat(0) = qdot(0) - e0 the homogeneous part is z(t) = c1 e^{-Lambda t} + c2 e^{-k_d t} with,
for the initial rate z'(0) = -(Lambda + k_d) z0 (equal qdot_o_hat in the two observers compared),
    c1 = Lambda z0 / (Lambda - k_d),   c2 = -k_d z0 / (Lambda - k_d).

The implementation is forward Euler at period T. Its homogeneous error system
[z; e]_{k+1} = [[1 - T (Lambda + k_d), T], [-T k_d Lambda, 1]] [z; e]_k has the eigenvalues
exactly 1 - T Lambda and 1 - T k_d, and the same c1, c2 fit its first two samples, so
z_k = c1 (1 - T Lambda)^k + c2 (1 - T k_d)^k exactly. Sampling the smooth q(t) adds a forced
residual of order T: z ~ T q'''/(k_d Lambda) and qdot_hat - qdot ~ T qddot / 2 (the estimate
is that of the mid-step, (q_{k+1} - q_k)/T), both -> 0 with T.
"""

import numpy as np
import pytest

from agents.observer import Observer
from agents.velocity import DifferenceVelocity, ObserverVelocity, OracleVelocity, make_velocity_source
from coop.errors import ConfigError

LAMBDA, K_D = 21.0, 12.0  # the a465's gains (paper section 4)
T = 0.001  # the paper's control period [s]
Q0 = np.array([0.0, 0.4, 1.4])
#: A smooth joint trajectory q(t) = Q0 + A sin(w t + ph), per joint [rad, rad/s].
A = np.array([0.2, 0.15, 0.25])
W = np.array([0.8, 1.0, 0.6])
PH = np.array([0.1, 1.0, -0.5])
Z0 = np.array([0.02, -0.01, 0.015])  # initial observation error [rad]


class Sinusoids:
    """q(t) = Q0 + a sin(w t + ph) and its exact derivatives."""

    def __init__(self, a=A, w=W, ph=PH):
        self.a, self.w, self.ph = np.asarray(a, float), np.asarray(w, float), np.asarray(ph, float)

    def q(self, t):
        return Q0 + self.a * np.sin(self.w * t + self.ph)

    def qdot(self, t):
        return self.a * self.w * np.cos(self.w * t + self.ph)

    def qddot(self, t):
        return -self.a * self.w**2 * np.sin(self.w * t + self.ph)


def run(period, z0, duration=4.0, traj=Sinusoids()):
    """Feed the observer the exact q(t_k) and qddot(t_k); returns t, z, qdot_hat - qdot."""
    obs = Observer(traj.q(0.0) - z0, LAMBDA, K_D, period)
    n = round(duration / period)
    ts = np.arange(n + 1) * period
    zs, verr = np.empty((n + 1, 3)), np.empty((n + 1, 3))
    for k, t in enumerate(ts):
        z, qdot_hat = obs.outputs(traj.q(t))
        zs[k], verr[k] = z, qdot_hat - traj.qdot(t)
        obs.update(z, qdot_hat, traj.qddot(t))
    return ts, zs, verr


@pytest.fixture(scope="module")
def paper_period():
    return run(T, Z0), run(T, np.zeros(3))


def test_z_decays_below_1e6_after_2s(paper_period):
    """Forced residual bound: T max|q'''| / (k_d Lambda) = 1e-3 * 0.15 / 252 = 6e-7 rad < 1e-6."""
    (ts, zs, verr), _ = paper_period
    late = ts >= 2.0
    assert np.abs(zs[0]).max() == pytest.approx(np.abs(Z0).max())
    assert np.abs(zs[late]).max() < 1e-6
    # qdot_hat -> qdot up to the half-step lag T |qddot| / 2 <= 1e-3 * 0.16 / 2 = 8e-5 rad/s
    assert np.abs(verr[late]).max() < 1.1 * T * np.max(A * W**2) / 2


def test_transient_matches_closed_form(paper_period):
    """The difference of two observers, started with and without z0, is the homogeneous error
    response: exactly c1 (1 - T Lambda)^k + c2 (1 - T k_d)^k (tol 1e-12 rad, rounding) and, within
    Euler's O(T Lambda) error, the continuous c1 e^{-Lambda t} + c2 e^{-k_d t}: tol 2 % of |z0|
    (about 0.6 % is expected, max_t of T Lambda^2 t e^{-Lambda t} / 2 times c1)."""
    (ts, zs, _), (_, zs_ref, _) = paper_period
    dz = zs - zs_ref
    c1, c2 = LAMBDA * Z0 / (LAMBDA - K_D), -K_D * Z0 / (LAMBDA - K_D)
    k = np.arange(len(ts))[:, None]
    discrete = c1 * (1 - T * LAMBDA) ** k + c2 * (1 - T * K_D) ** k
    np.testing.assert_allclose(dz, discrete, rtol=0, atol=1e-12)
    continuous = c1 * np.exp(-LAMBDA * ts[:, None]) + c2 * np.exp(-K_D * ts[:, None])
    assert np.abs(dz - continuous).max() < 0.02 * np.abs(Z0).max()


def test_decay_rate_is_the_slow_pole(paper_period):
    """Over 1..2 s the slow pole -k_d dominates: the log-slope of |dz| is k_d within 1 %
    (Euler's per-step factor 1 - T k_d gives -ln(1 - T k_d)/T = 12.07 rad/s, +0.6 %)."""
    (ts, zs, _), (_, zs_ref, _) = paper_period
    dz = zs - zs_ref
    i1, i2 = np.searchsorted(ts, [1.0, 2.0])
    rate = -np.log(np.abs(dz[i2]) / np.abs(dz[i1])) / (ts[i2] - ts[i1])
    np.testing.assert_allclose(rate, K_D, rtol=0.01)


def test_residual_is_first_order_in_the_period():
    """The forced residual z ~ T q'''/(k_d Lambda): ten times smaller at T/10 (ratio 10 +- 10 %),
    and at T within 20 % of T max|q'''| / (k_d Lambda) (a faster trajectory, 4 s)."""
    fast = (0.3, 1.0)  # amplitude [rad], frequency [rad/s] of joint 0: |q'''| = 0.3 rad/s^3
    traj = Sinusoids(a=[fast[0], 0.0, 0.0], w=[fast[1], 1.0, 1.0])
    res = {}
    for period in (T, T / 10):
        ts, zs, _ = run(period, np.zeros(3), duration=4.0, traj=traj)
        res[period] = np.abs(zs[ts >= 2.0, 0]).max()
    bound = T * fast[0] * fast[1] ** 3 / (K_D * LAMBDA)
    assert 0.8 * bound < res[T] < 1.2 * bound
    assert 9.0 < res[T] / res[T / 10] < 11.0


def test_observer_velocity_source_applies_eq8():
    src = ObserverVelocity(Q0, LAMBDA, K_D, T)
    q = Q0 + np.array([1e-3, -2e-3, 0.5e-3])
    e = src.estimate(q)
    np.testing.assert_array_equal(e.q_hat, Q0)
    np.testing.assert_allclose(e.z, q - Q0, atol=1e-15)
    np.testing.assert_allclose(e.qdot_hat, (LAMBDA + K_D) * e.z, atol=1e-15)  # qdot_o_hat(0) = 0
    np.testing.assert_allclose(e.qdot_o, e.qdot_hat - LAMBDA * e.z, atol=1e-15)  # (8)
    src.update(np.ones(3))
    np.testing.assert_allclose(src.observer.q_hat, Q0 + T * e.qdot_hat, atol=1e-15)
    np.testing.assert_allclose(src.observer.qdot_o_hat, T * (1.0 + K_D * LAMBDA * e.z), atol=1e-15)


def test_difference_is_exact_on_a_ramp():
    v = np.array([0.3, -1.2, 2.5])  # [rad/s]
    src = DifferenceVelocity(Q0, T)
    for k in range(1, 200):
        e = src.estimate(Q0 + v * k * T)
        np.testing.assert_allclose(e.qdot_hat, v, rtol=1e-9)
        np.testing.assert_array_equal(e.qdot_o, e.qdot_hat)
        assert not e.z.any()
        np.testing.assert_array_equal(e.q_hat, Q0 + v * k * T)


def test_difference_filter_has_unit_dc_gain():
    """First-order low-pass, a = exp(-2 pi f_c T): on a ramp from rest v_k = (1 - a^k) v (tol
    1e-9 relative), so the DC gain is 1."""
    v, fc = np.array([0.3, -1.2, 2.5]), 20.0
    src = DifferenceVelocity(Q0, T, filter_cutoff_hz=fc)
    a = np.exp(-2 * np.pi * fc * T)
    assert src.alpha == pytest.approx(a, rel=1e-15)
    for k in range(1, 1001):
        e = src.estimate(Q0 + v * k * T)
        np.testing.assert_allclose(e.qdot_hat, (1 - a**k) * v, rtol=1e-9)
    np.testing.assert_allclose(e.qdot_hat, v, rtol=1e-9)  # after 1 s = 126 time constants


def test_oracle_refuses_without_true_velocity():
    src = OracleVelocity()
    with pytest.raises(ConfigError) as caught:
        src.estimate(Q0)
    assert (caught.value.field, caught.value.value) == ("velocity", "oracle")
    assert caught.value.fix == (
        "the oracle needs the true velocity, which only the in-process transport has: use --transport inproc"
    )
    e = src.estimate(Q0, qdot_true=np.array([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(e.qdot_hat, [1.0, 2.0, 3.0])
    assert not e.z.any()


def test_oracle_estimate_is_the_true_state_as_floats():
    """q_hat = q, qdot_hat = qdot_o = the true qdot, z = 0: float arrays, qdot_o its own copy
    (the law may not change the estimate through it), whatever the input types."""
    q, qdot = [1, 0, -1], [2, -3, 4]  # integers: the estimate is still float
    e = OracleVelocity().estimate(q, qdot_true=qdot)
    for x, want in ((e.q_hat, q), (e.qdot_hat, qdot), (e.qdot_o, qdot), (e.z, [0, 0, 0])):
        assert x.dtype == np.float64 and np.array_equal(x, want)
    assert e.qdot_o is not e.qdot_hat


def test_unknown_velocity_variant_is_a_config_error():
    with pytest.raises(ConfigError):
        make_velocity_source("magic", Q0, LAMBDA, K_D, T)


@pytest.mark.parametrize("periods", [2, 3, 7])
def test_observer_integrates_over_skipped_periods(periods):
    """update(..., periods=k) is one forward-Euler step of length k T (a real-time agent that
    skipped to the newest state): exactly the step of an observer whose period is k T, and
    k T qdot_hat away from the old q_hat (tol 1e-15 rad: one rounding)."""
    q0 = Q0 + 0.01
    skipping, long_period = Observer(q0, LAMBDA, K_D, T), Observer(q0, LAMBDA, K_D, periods * T)
    q, qddot = Q0 + np.array([0.003, -0.002, 0.004]), np.array([0.5, -1.0, 2.0])
    for obs, k in ((skipping, periods), (long_period, 1)):
        z, qdot_hat = obs.outputs(q)
        obs.update(z, qdot_hat, qddot, k)
    np.testing.assert_array_equal(skipping.q_hat, long_period.q_hat)
    np.testing.assert_array_equal(skipping.qdot_o_hat, long_period.qdot_o_hat)
    z, qdot_hat = Observer(q0, LAMBDA, K_D, T).outputs(q)
    np.testing.assert_allclose(skipping.q_hat, q0 + periods * T * qdot_hat, rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        skipping.qdot_o_hat, periods * T * (qddot + K_D * LAMBDA * z), rtol=0, atol=1e-15
    )


@pytest.mark.parametrize("periods", [2, 5])
def test_difference_over_skipped_periods(periods):
    """The backward difference over k skipped periods divides by k T: exact on a ramp."""
    v = np.array([0.3, -0.2, 0.1])
    d = DifferenceVelocity(Q0, T)
    e = d.estimate(Q0 + periods * T * v, periods=periods)
    np.testing.assert_allclose(e.qdot_hat, v, rtol=1e-9)


def test_observer_state_is_float_and_its_own_copy():
    """An integer q0 (e.g. encoder counts read as ints) still gives a float state, and the
    observer keeps its own copy of q0."""
    q0 = np.array([0, 1, 2])
    obs = Observer(q0, LAMBDA, K_D, T)
    assert obs.q_hat.dtype == np.float64 and obs.qdot_o_hat.dtype == np.float64
    q0[0] = 5
    assert obs.q_hat[0] == 0.0


def test_a_gap_in_the_measurements_is_carried_along_the_desired_path():
    """A real-time agent whose host stalled it gets its next state 100 periods later. The arm
    tracked the desired path meanwhile (here exactly: q = q_d at every step). Carried over the
    gap along the desired path (agents/observer.py), the estimate's error after the gap is what
    it was before it (measured 1.39e-5 rad both); without the carry it is the path's motion
    over the gap (measured 0.0112 rad), and (Lambda + k_d) times that in velocity."""
    from agents.controller import ControllerObserver
    from coop.scenario import load_scenario
    from coop.scenarios import bundled

    sc = load_scenario(bundled("short"))
    T = sc.control_period_s

    def run(carry: bool) -> float:
        c = ControllerObserver(sc, "a465")
        parts = c.time_parts
        for k in range(3200):  # from rest into contact and the circles: a moving path
            c.step(k * T, parts(k * T).desired.q_d)
        z_before = np.abs(c.velocity.observer.q_hat - parts(3200 * T).desired.q_d).max()
        if not carry:
            c.velocity.skip = lambda dq, dqd: None  # the state stays where the gap began
        k = 3299  # 100 periods after 3199
        out = c.step(k * T, parts(k * T).desired.q_d, periods=100)
        return float(np.abs(out.z).max()), float(z_before)

    z_carried, z_before = run(carry=True)
    z_stale, _ = run(carry=False)
    assert z_carried <= 2 * z_before + 1e-9, (z_carried, z_before)
    assert z_stale > 100 * max(z_carried, 1e-7), (z_stale, z_carried)


def test_skip_moves_both_states_by_the_desired_paths_change():
    obs = Observer(Q0, LAMBDA, K_D, T)
    z, qdot_hat = obs.outputs(Q0 + 0.01)
    obs.update(z, qdot_hat, np.array([0.5, -1.0, 2.0]))
    q_hat, qdot_o = obs.q_hat.copy(), obs.qdot_o_hat.copy()
    dq, dqdot = np.array([0.01, -0.02, 0.03]), np.array([0.4, 0.5, -0.6])
    obs.skip(dq, dqdot)
    np.testing.assert_array_equal(obs.q_hat, q_hat + dq)
    np.testing.assert_array_equal(obs.qdot_o_hat, qdot_o + dqdot)


def test_a_slow_difference_filter_still_filters():
    """f_c = 0.5 Hz (below 1 Hz) is a filter like any other: a = exp(-2 pi f_c T); f_c = 0 is
    the raw difference (a = 0)."""
    assert DifferenceVelocity(Q0, T, filter_cutoff_hz=0.5).alpha == pytest.approx(
        np.exp(-2 * np.pi * 0.5 * T), rel=1e-15
    )
    assert DifferenceVelocity(Q0, T, filter_cutoff_hz=0.0).alpha == 0.0


def test_the_difference_estimate_is_float_arrays_of_n_whatever_the_input_types():
    """Integer readings (encoder counts read as ints) give float estimates of n entries, z
    included (the law and the recorder take (n,) float64)."""
    src = DifferenceVelocity([0, 1, 2], T, filter_cutoff_hz=20.0)
    e = src.estimate([1, 1, 2])
    for x in e:
        assert x.dtype == np.float64 and x.shape == (3,)
    np.testing.assert_array_equal(e.q_hat, [1.0, 1.0, 2.0])
    a = np.exp(-2 * np.pi * 20.0 * T)
    np.testing.assert_allclose(e.qdot_hat, [(1 - a) / T, 0.0, 0.0], rtol=1e-12)
    assert not e.z.any()

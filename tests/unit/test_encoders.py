"""plant/encoders.py: ideal, quantized and noisy joint readings."""

import numpy as np
import pytest

from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled
from plant.encoders import Encoders

COUNTS_PER_DEG = 200.0  # the A255 controller's resolution on joints 1-3
RESOLUTION_DEG = 0.005  # = 1 / 200 deg


def _random_q(seed, n=1000):
    return np.random.default_rng(seed).uniform(-3.0, 3.0, size=(n, 3))


def test_ideal_is_passthrough():
    enc = Encoders()
    for q in _random_q(0, 100):
        out = enc.measure(q)
        np.testing.assert_array_equal(out, q)
        assert out is not q  # a copy: the plant's state cannot be changed through a reading


def test_quantization_grid_and_error_bound():
    """Readings are whole multiples of 0.005 deg (to 1e-9 count, rounding), and within half a
    count of the truth (plus 1e-12 rad of rounding)."""
    enc = Encoders(counts_per_deg=COUNTS_PER_DEG)
    assert enc.resolution_rad == pytest.approx(np.deg2rad(RESOLUTION_DEG), rel=1e-15)
    q = _random_q(1)
    out = np.array([enc.measure(x) for x in q])
    counts = np.rad2deg(out) / RESOLUTION_DEG
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    assert np.abs(out - q).max() <= enc.resolution_rad / 2 + 1e-12
    # the error really uses the grid (uniform over +-half a count, so its max nears the bound)
    assert np.abs(out - q).max() > 0.9 * enc.resolution_rad / 2
    # a value on the grid reads unchanged
    on_grid = np.deg2rad(np.array([12, -3000, 7]) * RESOLUTION_DEG)
    np.testing.assert_allclose(enc.measure(on_grid), on_grid, rtol=0, atol=1e-15)


def test_seeded_noise_is_reproducible_and_seeds_differ():
    q = np.array([0.1, 0.2, 0.3])
    a, b, c = (Encoders(noise_std_rad=1e-3, seed=s) for s in (5, 5, 6))
    ra = np.array([a.measure(q) for _ in range(200)])
    rb = np.array([b.measure(q) for _ in range(200)])
    rc = np.array([c.measure(q) for _ in range(200)])
    np.testing.assert_array_equal(ra, rb)
    assert not np.array_equal(ra, rc)
    # it is noise of the stated std: sample std of 600 draws within 15 % of 1e-3
    assert np.std(ra - q) == pytest.approx(1e-3, rel=0.15)
    assert abs(np.mean(ra - q)) < 3e-4


def test_noise_then_quantization_stays_on_the_grid():
    enc = Encoders(counts_per_deg=COUNTS_PER_DEG, noise_std_rad=2e-4, seed=1)
    out = np.array([enc.measure(np.array([0.5, -0.25, 1.0])) for _ in range(100)])
    counts = np.rad2deg(out) / RESOLUTION_DEG
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)
    assert len(np.unique(out[:, 0])) > 5  # the noise spans several counts


def test_from_scenario():
    sc = with_overrides(
        load_scenario(bundled("short")),
        sensing__encoder_counts_per_deg=COUNTS_PER_DEG,
        sensing__noise_std_rad=1e-4,
        sensing__seed=9,
    )
    enc = Encoders.from_scenario(sc)
    assert enc.resolution_rad == pytest.approx(np.deg2rad(RESOLUTION_DEG))
    assert enc.noise_std_rad == 1e-4
    ref = Encoders(COUNTS_PER_DEG, 1e-4, 9)
    q = np.array([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(enc.measure(q), ref.measure(q))


def test_noise_is_the_seeded_normal_sample_added_per_joint():
    """q + N(0, std) drawn from default_rng(seed), one draw per joint, in joint order."""
    std, seed = 1e-3, 7
    enc = Encoders(noise_std_rad=std, seed=seed)
    q = np.array([0.1, -0.2, 0.3])
    rng = np.random.default_rng(seed)
    for _ in range(3):
        np.testing.assert_array_equal(enc.measure(q), q + rng.normal(0.0, std, size=3))
    assert np.array_equal(Encoders(noise_std_rad=0.0).measure(q), q)
    # the default seed is 0, the bundled scenarios' sensing seed
    rng0 = np.random.default_rng(0)
    np.testing.assert_array_equal(Encoders(noise_std_rad=std).measure(q), q + rng0.normal(0.0, std, size=3))


def test_coarse_encoder_below_one_count_per_degree():
    """0.5 counts/deg is a 2 deg grid (a resolution, however coarse, is never ideal)."""
    enc = Encoders(counts_per_deg=0.5)
    assert enc.resolution_rad == pytest.approx(np.deg2rad(2.0), rel=1e-15)
    assert enc.measure(np.deg2rad(np.array([2.9, -3.1, 0.4]))) == pytest.approx(np.deg2rad([2.0, -4.0, 0.0]))


def test_integer_readings_become_floats_and_a_copy():
    q_true = np.array([1, 0, -1])
    q = Encoders().measure(q_true)
    assert q.dtype == np.float64 and np.array_equal(q, [1.0, 0.0, -1.0])
    q[0] = 5.0
    assert q_true[0] == 1  # the plant's truth is never written through the reading

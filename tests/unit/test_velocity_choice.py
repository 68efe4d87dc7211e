"""agents.velocity.make_velocity_source: each name of VARIANTS builds its source with the
arguments given (the difference's q0, period and cut-off), and any other name is one sentence
naming the field ``velocity`` and the choices.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.velocity import (
    VARIANTS,
    DifferenceVelocity,
    ObserverVelocity,
    OracleVelocity,
    make_velocity_source,
)
from coop.errors import ConfigError

Q0 = np.array([0.1, -0.4, 0.7])
T = 0.002


def test_each_variant_builds_its_source_with_the_arguments_given():
    sources = {v: make_velocity_source(v, Q0, 25.0, 12.0, T, 30.0) for v in VARIANTS}
    assert isinstance(sources["observer"], ObserverVelocity) and isinstance(sources["oracle"], OracleVelocity)
    d = sources["difference"]
    assert isinstance(d, DifferenceVelocity)
    assert d.period_s == T and d.alpha == math.exp(-2 * math.pi * 30.0 * T)
    np.testing.assert_array_equal(d.q_prev, Q0)
    q = Q0 + 1e-3
    np.testing.assert_allclose(d.estimate(q).qdot_hat, (1 - d.alpha) * 1e-3 / T, rtol=1e-12)


def test_an_unknown_variant_is_one_sentence_naming_the_field_and_the_choices():
    with pytest.raises(ConfigError) as info:
        make_velocity_source("kalman", Q0, 25.0, 12.0, T)
    error = info.value
    assert (error.field, error.value) == ("velocity", "kalman")
    assert str(error) == "velocity = 'kalman' is invalid: choose one of observer, difference, oracle"

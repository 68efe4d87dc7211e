"""COOP_NET_DELAY_MS: a delay on every bus kind without flags (coop/runtime/netfault.py), the
stress harness's "bus-delay" condition; the flags win."""

from __future__ import annotations

import pytest

from coop.errors import ConfigError
from coop.runtime.netfault import DELAY_ENV, NET_KINDS, NetOptions, env_delay, net_argv


def test_a_range_is_a_delay_and_its_jitter_on_every_kind():
    f = env_delay("1-3", seed=7)
    assert f is not None
    assert (f.delay_s, f.jitter_s, f.kinds, f.seed) == (
        pytest.approx(0.002),
        pytest.approx(0.001),
        NET_KINDS,
        7,
    )
    assert net_argv(f)[:4] == ["--net-loss", "0.0", "--net-delay-ms", "2.0"]


def test_one_number_is_a_fixed_delay_and_unset_or_zero_is_off():
    f = env_delay(" 2.5 ")
    assert f is not None and (f.delay_s, f.jitter_s) == (pytest.approx(0.0025), 0.0)
    assert env_delay("") is None
    assert env_delay("0") is None


@pytest.mark.parametrize("value", ["fast", "3-1", "-1", "1-", "2-2000", "nan"])
def test_a_bad_value_names_the_variable_and_the_fix(value):
    with pytest.raises(ConfigError, match=f"{DELAY_ENV} = .* is invalid: give MS or LO-HI"):
        env_delay(value)


def test_no_flag_takes_the_variable_and_any_flag_wins(monkeypatch):
    monkeypatch.setenv(DELAY_ENV, "1-3")
    f = NetOptions().faults("lockstep")
    assert f is not None and f.kinds == NET_KINDS and f.delay_s == pytest.approx(0.002)
    flags = NetOptions(delay_ms=5.0, keys="torque").faults("lockstep")
    assert flags is not None and (flags.kinds, flags.delay_s) == (("torque",), pytest.approx(0.005))
    assert NetOptions(keys="state").faults("lockstep") is None  # a flag, and no fault asked for
    monkeypatch.delenv(DELAY_ENV)
    assert NetOptions().faults("lockstep") is None

"""coop/cli/args.py and coop/scenario/overrides.py: scenario overrides from the command line
(no simulation)."""

from __future__ import annotations

import argparse

import pytest

from coop.cli.args import add_scenario_arguments, scenario_options
from coop.errors import ConfigError
from coop.scenario.overrides import ScenarioOptions, load_with_overrides, parse_set


def args(*argv: str) -> ScenarioOptions:
    """The scenario flags, parsed as the CLI parses them."""
    p = argparse.ArgumentParser()
    add_scenario_arguments(p)
    return scenario_options(p.parse_args(list(argv)))


@pytest.mark.parametrize(
    "item, expected",
    [
        ("robots[0].gains.k_d=10", ("robots[0].gains.k_d", 10)),
        ("robots[1].gains.K_R = [40, 20.5, 40]", ("robots[1].gains.K_R", [40, 20.5, 40])),
        ("velocity=difference", ("velocity", "difference")),  # a bare word is a string
        ('velocity="oracle"', ("velocity", "oracle")),
        ("sensing.noise_std_rad=1e-4", ("sensing.noise_std_rad", 1e-4)),
    ],
)
def test_set_values_are_toml(item, expected):
    assert parse_set(item) == expected


@pytest.mark.parametrize("item", ["no-equals-sign", "=3", "  =x"])
def test_set_without_a_field_is_a_config_error(item):
    with pytest.raises(ConfigError) as err:
        parse_set(item)
    assert err.value.field == "--set"


def test_set_reaches_the_scenario_and_is_validated():
    s = load_with_overrides(args("--scenario", "short", "--set", "robots[1].gains.K_R=[20, 10, 20]"))
    assert s.robots[1].gains.K_R == (20.0, 10.0, 20.0)
    with pytest.raises(ConfigError) as err:
        load_with_overrides(args("--scenario", "short", "--set", "robots[1].gains.K_R=-1"))
    assert err.value.field == "robots[1].gains.K_R"


def test_a_new_control_period_keeps_the_physics_timestep():
    base = load_with_overrides(args("--scenario", "short"))
    for T in (0.002, 0.004, 0.005):
        s = load_with_overrides(args("--scenario", "short", "--control-period", str(T)))
        assert s.physics_timestep_s == pytest.approx(base.physics_timestep_s, rel=1e-12)
    s = load_with_overrides(
        args("--scenario", "short", "--control-period", "0.004", "--physics-substeps", "2")
    )
    assert s.physics_timestep_s == pytest.approx(0.002)  # an explicit --physics-substeps wins


def test_a_closed_stdout_ends_quietly(tmp_path):
    """`coop access ... | head -1`: the reader goes away; no traceback, exit 141 (SIGPIPE's)."""
    import subprocess
    import sys

    p = subprocess.Popen(
        [sys.executable, "-m", "coop.cli", "access", "--scenario", "short", "--out", str(tmp_path / "acc")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    p.stdout.close()  # before the command writes a line
    err = p.stderr.read().decode()
    assert p.wait(60) == 141 and "Traceback" not in err, err

"""coop/scenario/spec.py: the optional fields of the delay and mismatch studies, their defaults and
their one-sentence errors (torque_delay_periods; robots[i].model_error)."""

import tomllib

import pytest
import tomli_w

from coop.errors import ConfigError
from coop.scenario import ModelError, load_scenario, scenario_from_dict, scenario_to_dict, with_overrides
from coop.scenarios import bundled

SHORT = load_scenario(bundled("short"))


def test_defaults_when_absent_from_the_file():
    raw = tomllib.loads(bundled("short").read_text())
    assert "torque_delay_periods" not in raw and all("model_error" not in r for r in raw["robots"])
    assert SHORT.torque_delay_periods == 0
    assert all(r.model_error == ModelError(1.0, 1.0) for r in SHORT.robots)


def test_round_trip_and_partial_table():
    s = with_overrides(SHORT, torque_delay_periods=3, **{"robots[0].model_error.mass_scale": 0.9})
    assert s.torque_delay_periods == 3 and s.robots[0].model_error == ModelError(0.9, 1.0)
    assert scenario_from_dict(tomllib.loads(tomli_w.dumps(scenario_to_dict(s)))) == s
    d = scenario_to_dict(SHORT)
    d["robots"][1]["model_error"] = {"damping_scale": 0.0}  # the other key defaults to 1.0
    assert scenario_from_dict(d).robots[1].model_error == ModelError(1.0, 0.0)


@pytest.mark.parametrize(
    "field, value",
    [
        ("torque_delay_periods", -1),
        ("torque_delay_periods", 1.5),
        ("torque_delay_periods", True),
        ("robots[0].model_error.mass_scale", 0.0),
        ("robots[0].model_error.mass_scale", -0.5),
        ("robots[1].model_error.damping_scale", -0.1),
        ("robots[1].model_error.damping_scale", "x"),
    ],
)
def test_bad_values_name_the_field(field, value):
    with pytest.raises(ConfigError) as err:
        with_overrides(SHORT, **{field: value})
    assert err.value.field == field


def test_unknown_model_error_key_is_rejected():
    d = scenario_to_dict(SHORT)
    d["robots"][0]["model_error"] = {"mass_scal": 0.9}
    with pytest.raises(ConfigError) as err:
        scenario_from_dict(d)
    assert err.value.field == "robots[0].model_error.mass_scal"

"""The plant's wait for a dashboard ready to record (``coop plant --await-dashboard S``).

``FakeLiveliness`` stands in for :class:`coop.runtime.liveliness.Liveliness` (a Zenoh
liveliness subscriber): it holds a set of roles and answers ``wait_for`` from it at once.
The real token exchange is covered by tests/integration/test_dashboard_rerun.py, whose run
is launched by ``coop run`` (plant, agents and dashboard as processes).
"""

from __future__ import annotations

import math

import pytest

from bus_schema import keys
from coop.errors import ConfigError
from coop.options import PlantOptions
from coop.scenario import load_scenario
from coop.scenarios import bundled
from plant.process import await_dashboard


class FakeLiveliness:
    def __init__(self, roles):
        self.roles, self.seen = set(roles), set(roles)
        self.timeouts: list[float] = []

    def wait_for(self, predicate, timeout_s: float) -> bool:
        self.timeouts.append(timeout_s)
        return predicate(self.roles, self.seen)


def test_waits_for_the_dashboards_token_and_reports_it():
    live = FakeLiveliness({keys.PLANT_ROLE, keys.agent_role("a465"), keys.DASHBOARD_ROLE})
    assert await_dashboard(live, 10.0) is True
    assert live.timeouts == [10.0]


def test_no_dashboard_in_time_starts_the_run_with_one_line(capsys):
    live = FakeLiveliness({keys.PLANT_ROLE, keys.agent_role("a465")})
    assert await_dashboard(live, 0.5) is False
    err = capsys.readouterr().err
    assert "no dashboard ready after 0.5 s" in err and err.count("\n") == 1


def test_zero_does_not_wait():
    live = FakeLiveliness(set())
    assert await_dashboard(live, 0.0) is False
    assert live.timeouts == []


@pytest.mark.parametrize("bad", [-1.0, math.nan])
def test_a_negative_or_nan_wait_is_a_config_error_naming_the_flag(bad):
    options = PlantOptions(run="run-01", await_dashboard=bad)
    with pytest.raises(ConfigError, match="--await-dashboard"):
        options.validate(load_scenario(bundled("short")))

"""The scenario a command line asks for: a bundled name or a TOML file, plus its overrides.

The ``coop`` command turns its scenario flags into one :class:`ScenarioOptions` (see
:mod:`coop.cli.args`); every role loads its scenario from it with :func:`load_with_overrides`,
so a value changed on the command line is checked exactly like the file's.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from coop.errors import ConfigError
from coop.scenario.controller_choice import with_absolute_paths
from coop.scenario.files import load_scenario
from coop.scenario.io import with_overrides
from coop.scenario.spec import Scenario
from coop.scenarios import resolve_scenario_path

#: ScenarioOptions field (the flag's argparse dest) -> scenario field it overrides.
OVERRIDES = {
    "velocity": "velocity",
    "control_period": "control_period_s",
    "physics_substeps": "physics_substeps",
    "quantize": "sensing__encoder_counts_per_deg",
    "noise": "sensing__noise_std_rad",
    "seed": "sensing__seed",
    "filter_cutoff": "difference__filter_cutoff_hz",
}


@dataclass(frozen=True)
class ScenarioOptions:
    """``--scenario`` and the flags that change it (None: the scenario's own value).

    Attributes:
        scenario: name of a bundled scenario or path of a TOML file.
        velocity: joint velocity source of the law.
        control_period: control period T [s].
        physics_substeps: physics steps per control period.
        quantize: encoder resolution [counts/deg].
        noise: encoder noise std [rad].
        seed: seed of the encoder noise.
        filter_cutoff: difference variant's filter cut-off [Hz].
        set: ``FIELD=VALUE`` items of ``--set``, in order.
    """

    scenario: str = "paper"
    velocity: str | None = None
    control_period: float | None = None
    physics_substeps: int | None = None
    quantize: float | None = None
    noise: float | None = None
    seed: int | None = None
    filter_cutoff: float | None = None
    set: tuple[str, ...] = ()


def load_with_overrides(options: ScenarioOptions) -> Scenario:
    """The scenario named by ``options.scenario``, with the command line's overrides applied
    (a relative controller file of ``--set`` is relative to the current directory)."""
    scenario = load_scenario(resolve_scenario_path(options.scenario))
    changes = dict(parse_set(item) for item in options.set)
    changes.update(
        {
            field: getattr(options, flag)
            for flag, field in OVERRIDES.items()
            if getattr(options, flag) is not None
        }
    )
    if options.control_period is not None and options.physics_substeps is None:
        # A new control period keeps the physics timestep: the contact model is tuned for it.
        changes["physics_substeps"] = max(1, round(options.control_period / scenario.physics_timestep_s))
    if not changes:
        return scenario
    # a controller file given on the command line is relative to where the command runs
    return with_absolute_paths(with_overrides(scenario, **changes), Path.cwd())


def parse_set(item: str) -> tuple[str, object]:
    """``FIELD=VALUE`` of ``--set``: VALUE is a TOML value (``3``, ``0.5``, ``[40.0, 20.0, 40.0]``,
    ``"difference"``; a bare word is taken as a string)."""
    field, eq, text = item.partition("=")
    if not eq or not field.strip():
        raise ConfigError("--set", item, "write FIELD=VALUE, e.g. --set robots[0].gains.k_d=10")
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    return field.strip(), value

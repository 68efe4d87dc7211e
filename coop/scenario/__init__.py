"""The scenario: every number of one experiment as checked, frozen dataclasses.

- :mod:`coop.scenario.spec`: the dataclasses (:class:`Scenario` and its parts);
- :mod:`coop.scenario.files`: a scenario file (TOML), or a base and its changes -> Scenario;
- :mod:`coop.scenario.io`: the parsed TOML -> checked Scenario and back, :func:`with_overrides`
  (the checks of each leaf: :mod:`coop.scenario.checks`);
- :mod:`coop.scenario.overrides`: the command line's choice of scenario and its overrides;
- what the agents, the plant and the dashboard compute from a scenario alone: the fingertip
  path (:mod:`~coop.scenario.task_path`, quintic blends in :mod:`~coop.scenario.quintic`), the
  desired and tangential forces (:mod:`~coop.scenario.desired_force`,
  :mod:`~coop.scenario.tangential_force`) and the object's faces
  (:mod:`~coop.scenario.object_geometry`).

The names users look for are re-exported here.
"""

from coop.scenario.files import load_scenario
from coop.scenario.io import scenario_from_dict, scenario_to_dict, with_overrides
from coop.scenario.spec import (
    FORCE_KINDS,
    KNOWN_MODELS,
    OBJECT_SHAPES,
    TANGENTIAL_FORCES,
    VELOCITY_VARIANTS,
    Difference,
    ForceSegment,
    Gains,
    ModelError,
    ObjectSpec,
    PathSpec,
    Phase,
    RobotSpec,
    Scenario,
    Sensing,
    Vec3,
)

__all__ = [
    "VELOCITY_VARIANTS",
    "KNOWN_MODELS",
    "OBJECT_SHAPES",
    "FORCE_KINDS",
    "TANGENTIAL_FORCES",
    "Vec3",
    "Sensing",
    "Difference",
    "Phase",
    "ForceSegment",
    "ObjectSpec",
    "PathSpec",
    "Gains",
    "ModelError",
    "RobotSpec",
    "Scenario",
    "load_scenario",
    "scenario_from_dict",
    "scenario_to_dict",
    "with_overrides",
]

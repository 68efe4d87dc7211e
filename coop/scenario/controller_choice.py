"""``robots[i].controller``: the form of a robot's choice of controller, and its file paths.

A choice is a built-in name (``"paper"``, the default), ``"package.module:Class"`` or
``"path/to/file.py:Class"``. The scenario checks only the form; whether the name, module, file
and class exist, and what the class does, is the agents' start-up check
(:mod:`agents.controller_loader`), since only the agents may import a controller.

A relative file path is relative to the folder of the scenario file that writes it (a ``base``
file's paths to its own folder, a ``[changes]`` entry's to the including file's), and a
``--set`` value's to the current directory. The loader makes every one absolute
(:func:`with_absolute_paths`), so the resolved scenario.toml of a run directory, which every
role of ``coop run`` reads, names the same file whatever folder it is read from.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from coop.errors import ConfigError
from coop.scenario.spec import Scenario

_FORMS = "a built-in name such as \"paper\", 'package.module:Class' or 'path/to/file.py:Class'"


def check_spec(v: Any, field: str) -> str:
    """The choice ``v`` of ``field`` if it has one of the three forms (module docstring)."""
    if not isinstance(v, str) or not v.strip():
        raise ConfigError(field, v, f"write {_FORMS}")
    where, colon, cls = v.rpartition(":")
    if colon and (not where or not cls.isidentifier()):
        raise ConfigError(field, v, f"write the class name after the colon: {_FORMS}")
    if not colon and not v.replace("_", "a").isalnum():
        raise ConfigError(field, v, f"write {_FORMS} (a module or file needs ':Class')")
    return v


def file_part(spec: str) -> str | None:
    """The file of a 'path/to/file.py:Class' choice, or None for the other forms."""
    where, colon, _ = spec.rpartition(":")
    return where if colon and where.endswith(".py") else None


def absolute(spec: str, folder: Path) -> str:
    """``spec`` with its file path, if any and relative, made absolute against ``folder``."""
    file = file_part(spec)
    if file is None or Path(file).is_absolute():
        return spec
    return f"{(Path(folder) / file).resolve()}:{spec.rpartition(':')[2]}"


def with_absolute_paths(scenario: Scenario, folder: Path) -> Scenario:
    """``scenario`` with every robot's relative controller file made absolute against ``folder``
    (a path changes form only: it was checked, and stays valid)."""
    robots = tuple(dataclasses.replace(r, controller=absolute(r.controller, folder)) for r in scenario.robots)
    if all(a.controller == b.controller for a, b in zip(robots, scenario.robots)):
        return scenario
    return dataclasses.replace(scenario, robots=robots)

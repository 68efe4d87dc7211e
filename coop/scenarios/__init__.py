"""The bundled scenarios, shipped inside the package: ``paper``, ``short``, ``three``, ...

Each ``<name>.toml`` next to this file is package data (pyproject's
``[tool.setuptools.package-data]``), found through :mod:`importlib.resources`, so that
``--scenario short`` means the same file in a checkout, an editable install and an installed
wheel. ``--scenario`` also takes a path to any TOML file.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from coop.errors import ConfigError


def scenarios_dir() -> Path:
    """The folder of the bundled scenario files, wherever ``coop`` is imported from.

    pip installs a wheel unpacked, so this is a real folder of the installation.
    """
    return Path(str(resources.files(__name__)))


def available() -> list[str]:
    """Names of the bundled scenarios, e.g. ``["four_short", "paper", "short", ...]``."""
    return sorted(p.stem for p in scenarios_dir().glob("*.toml"))


def bundled(name: str) -> Path:
    """Path of the bundled scenario ``name`` (``"paper"``, ``"short"``, ...)."""
    path = scenarios_dir() / f"{name}.toml"
    if not path.is_file():
        raise ConfigError("--scenario", name, f"give a TOML file or one of {available()}")
    return path


def resolve_scenario_path(value: str | Path) -> Path:
    """A scenario given as a path to a TOML file, or as the name of a bundled one."""
    path = Path(value)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ConfigError("--scenario", str(value), "give an existing TOML file")
        return path
    return bundled(str(value))

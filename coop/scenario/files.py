"""Reading a scenario file: a TOML file of its own, or a base scenario and what differs from it.

:func:`load_scenario` is what every command and role calls with a path; the dict it reads is
checked by :func:`coop.scenario.io.scenario_from_dict`, and a file with a ``base`` goes through
:func:`coop.scenario.io.with_overrides`, so both kinds of file are checked alike.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from coop.errors import ConfigError
from coop.scenario.controller_choice import with_absolute_paths
from coop.scenario.io import scenario_from_dict, with_overrides
from coop.scenario.spec import Scenario
from coop.scenarios import available, resolve_scenario_path

#: The keys of a scenario file that names a base: the base, the new name and the changes.
_DERIVED = ("base", "name", "changes")


def load_scenario(path: str | Path, _seen: tuple[Path, ...] = ()) -> Scenario:
    """Read and validate a scenario TOML file.

    A file may instead name another scenario as its ``base`` (a bundled name, or a path
    relative to the file) and list what differs under ``[changes]``, each field written as
    ``--set`` writes it::

        base = "paper"
        name = "heavy"
        [changes]
        "object.mass_kg" = 2.0
        "robots[0].gains.beta" = 5.0

    The result is the base with those values changed, checked like any scenario. A robot's
    controller file (``robots[i].controller = "file.py:Class"``) is relative to the folder of
    the file that writes it, and absolute once loaded (:mod:`coop.scenario.controller_choice`).
    """
    d = _read_toml(path)
    folder = Path(path).resolve().parent
    if "base" not in d:
        return with_absolute_paths(scenario_from_dict(d), folder)
    extra = sorted(set(d) - set(_DERIVED))
    if extra:
        raise ConfigError(
            extra[0],
            d[extra[0]],
            f"{Path(path).name} names a base, so it holds only base, name and [changes]: "
            f'write it under [changes] as "{extra[0]}" = VALUE',
        )
    here = Path(path).resolve()
    if here in _seen:
        raise ConfigError(
            "base",
            d["base"],
            f"{here.name} is its own base through {[p.name for p in _seen]}: break the loop",
        )
    changes = d.get("changes", {})
    if not isinstance(changes, dict):
        raise ConfigError("changes", changes, 'write [changes] as a table of "FIELD" = VALUE')
    base = load_scenario(_base_path(d["base"], here), (*_seen, here))  # its own paths: absolute
    derived = with_overrides(base, **{**changes, **({"name": d["name"]} if "name" in d else {})})
    return with_absolute_paths(derived, folder)  # what is still relative came from [changes]


def _base_path(base: Any, including: Path) -> Path:
    """A base given as a path relative to the including file, or as a bundled scenario's name."""
    if not isinstance(base, str) or not base:
        raise ConfigError("base", base, 'name a bundled scenario ("paper") or a TOML file')
    beside = including.parent / base
    if beside.is_file():
        return beside
    try:
        return resolve_scenario_path(base)
    except ConfigError:
        raise ConfigError(
            "base",
            base,
            f"name a bundled scenario (one of {available()}) or a TOML file beside {including.name}",
        ) from None


def _read_toml(path: str | Path) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as e:
        raise ConfigError("scenario", str(path), f"give a readable TOML file ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("scenario", str(path), f"fix the TOML syntax ({e})") from None

"""What a role runs, as named values: the fields that every role compares with the plant's
before a run starts (:mod:`coop.runtime.agreement`, :class:`bus_schema.DigestMsg`).

A role's fields, in the order a first difference is looked for:

1. ``version``: the installed coop-control's version (:mod:`importlib.metadata`);
2. every value of the resolved scenario it uses, by its TOML field, overrides included
   (``scenario_to_dict(full=True)``: optional fields too, at their defaults), e.g.
   ``duration_s``, ``phases[1].start_s``, ``object.mass_kg``; each robot's under its name,
   ``robots.<R>.gains.K_R``, and ``fingers`` (l, how many fingers hold the object);
3. ``models.<M>``: the SHA-256 (first 16 hex digits) of each model file it loads, by content.

The plant and the dashboard use every robot (and ``robots``, their names in order); an agent
knows only its own robot (:func:`agents.process.own_part`), so its fields hold that robot's
table alone and the plant compares it with its own fields for that robot. The scenario's
``name`` is not a field: the same values under another name run the same experiment.

A value's text is its canonical JSON (floats by ``repr``, exact), so two hosts that load the
same file, or the same values from a copy of it or through ``--set``, give the same texts.
A text longer than :data:`MAX_TEXT_CHARS` is sent as ``sha256:`` and its first 16 hex digits.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from importlib import metadata
from typing import Any

from coop import models
from coop.scenario.io import scenario_to_dict
from coop.scenario.spec import Scenario

#: The distribution whose version every role compares.
DISTRIBUTION = "coop-control"
#: Longest value text sent as it is [characters]; a longer one is sent as its hash.
MAX_TEXT_CHARS = 200
#: Hex digits of a hash shown in a field (64 bits: enough to tell two files apart).
HASH_DIGITS = 16


@cache
def version() -> str:
    """The installed coop-control's version, or ``"not installed"`` (a bare checkout)."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "not installed"


@cache
def model_sha256(name: str) -> str:
    """SHA-256 (first HASH_DIGITS hex digits) of model ``name``'s MJCF file, by content."""
    return hashlib.sha256(models.model_path(name).read_bytes()).hexdigest()[:HASH_DIGITS]


def _text(value: Any) -> str:
    text = json.dumps(value, ensure_ascii=True, separators=(",", ":"), sort_keys=True)
    if len(text) > MAX_TEXT_CHARS:
        return "sha256:" + hashlib.sha256(text.encode()).hexdigest()[:HASH_DIGITS]
    return text


def _flatten(prefix: str, value: Any, out: list[tuple[str, str]]) -> None:
    """Tables by ``.``, arrays of tables by ``[i]``, as the TOML fields are written."""
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for i, v in enumerate(value):
            _flatten(f"{prefix}[{i}]", v, out)
    else:
        out.append((prefix, _text(value)))


def role_fields(scenario: Scenario, robots: tuple[str, ...] | None = None) -> tuple[tuple[str, str], ...]:
    """The fields of what a role runs: every robot (``robots`` None: the plant, the
    dashboard) or only those named (an agent: its own), see the module docstring."""
    d = scenario_to_dict(scenario, full=True)
    d.pop("name")
    tables = {r["name"]: r for r in d.pop("robots")}
    chosen = scenario.robot_names if robots is None else tuple(robots)
    out: list[tuple[str, str]] = [("version", version())]
    _flatten("", d, out)
    out.append(("fingers", _text(scenario.finger_count)))
    if robots is None:
        out.append(("robots", _text(list(chosen))))
    for r in chosen:
        table = {k: v for k, v in tables[r].items() if k != "name"}
        _flatten(f"robots.{r}", table, out)
    for model in dict.fromkeys(scenario.robot(r).model for r in chosen):
        out.append((f"models.{model}", model_sha256(model)))
    return tuple(out)

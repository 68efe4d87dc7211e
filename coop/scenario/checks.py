"""The checks every leaf of a scenario file goes through, by its annotated type and its name.

A wrong value raises :class:`coop.errors.ConfigError` naming the dotted field (e.g.
``robots[1].gains.K_R``) and the fix; :mod:`coop.scenario.io` builds the scenario with them.
"""

from __future__ import annotations

import math
from dataclasses import fields, is_dataclass
from typing import Any, get_type_hints

from coop.errors import ConfigError
from coop.scenario import controller_choice
from coop.scenario.spec import (
    KNOWN_MODELS,
    OBJECT_SHAPES,
    VELOCITY_VARIANTS,
    ControllerOptions,
    JointVec,
    Range,
    Vec3,
)

#: Field name -> (lower bound, strict): a number below (or at, if strict) it is rejected.
LOWER = {
    "duration_s": (0, True),
    "control_period_s": (0, True),
    "physics_substeps": (1, False),
    "seed": (0, False),
    "encoder_counts_per_deg": (0, False),
    "noise_std_rad": (0, False),
    "filter_cutoff_hz": (0, False),
    "start_s": (0, False),
    "mass_kg": (0, True),
    "half_size_m": (0, True),
    "friction": (0, False),
    "circle_radius_m": (0, False),
    "half_height_m": (0, True),
    "Lambda": (0, True),
    "K_R": (0, True),
    "k_d": (0, True),
    "beta": (0, True),
    "mass_scale": (0, True),
    "damping_scale": (0, False),
    "put_down_clearance_m": (0, False),
    "torque_loss_ratio": (0, False),
    # [robustness]: the intervals' ends
    "object_mass_kg": (0, True),
    "object_friction": (0, False),
    "model_mass_scale": (0, True),
    "model_damping_scale": (0, False),
    "torque_delay_periods": (0, False),
}
#: Field name -> the values a string may take.
CHOICES = {"velocity": VELOCITY_VARIANTS, "model": KNOWN_MODELS, "shape": tuple(OBJECT_SHAPES)}


def table(d: Any, field: str, keys: tuple[str, ...]) -> dict:
    if not isinstance(d, dict):
        raise ConfigError(field or "scenario", d, "write a TOML table")
    for k in d:
        if k not in keys:
            raise ConfigError(
                f"{field}.{k}".lstrip("."), d[k], f"unknown key; allowed keys are {', '.join(keys)}"
            )
    for k in keys:
        if k not in d:
            raise ConfigError(f"{field}.{k}".lstrip("."), None, "this key is required; add it")
    return d


def num(v: Any, field: str, lo: float | None = None, strict: bool = False) -> float:
    # bool is an int in Python, but `true` for a number is a typo, not a value
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(field, v, "write a finite number")
    if lo is not None and (v <= lo if strict else v < lo):
        raise ConfigError(field, v, f"write a number {'>' if strict else '>='} {lo:g}")
    return float(v)


def value(t: Any, key: str, v: Any, field: str) -> Any:
    """Check one leaf v against its annotated type t and the bounds of its key."""
    lo, strict = LOWER.get(key, (None, False))
    if is_dataclass(t):
        return build(t, v, field)  # type: ignore[arg-type]
    if t is str and key == "controller":
        return controller_choice.check_spec(v, field)
    if t is bool and not isinstance(v, bool):
        raise ConfigError(field, v, "write true or false")
    if t is int and (isinstance(v, bool) or not isinstance(v, int) or v < (lo or 0)):
        raise ConfigError(field, v, f"write an integer >= {lo or 0} (no decimal point)")
    if t is str and (not isinstance(v, str) or not v):
        raise ConfigError(field, v, "write a non-empty string")
    if t == ControllerOptions:  # free-form: what it means is the controller's business
        if not isinstance(v, dict):
            raise ConfigError(field, v, "write a TOML table of the controller's options")
        return dict(v)
    if t is str and key in CHOICES and v not in CHOICES[key]:
        raise ConfigError(field, v, f"use one of {', '.join(CHOICES[key])}")
    if t is float:
        return num(v, field, lo, strict)
    if t == Range:
        if not isinstance(v, (list, tuple)) or len(v) != 2:
            raise ConfigError(field, v, "write an interval as [low, high]")
        lo_hi = tuple(num(x, f"{field}[{i}]", lo, strict) for i, x in enumerate(v))
        if lo_hi[0] > lo_hi[1]:
            raise ConfigError(field, list(v), "write [low, high] with low <= high")
        if key == "torque_loss_ratio" and lo_hi[1] >= 1.0:
            raise ConfigError(field, list(v), "a share of lost torques must stay below 1")
        return lo_hi
    if t == JointVec:  # one per joint: its length is checked against the model (io._robots)
        if not isinstance(v, (list, tuple)) or not v:
            raise ConfigError(field, v, "write a list of numbers, one per joint")
        return tuple(num(x, f"{field}[{i}]", lo, strict) for i, x in enumerate(v))
    if t == Vec3:  # a position, a direction, a friction triple
        if not isinstance(v, (list, tuple)) or len(v) != 3:
            raise ConfigError(field, v, "write a list of exactly 3 numbers")
        return tuple(num(x, f"{field}[{i}]", lo, strict) for i, x in enumerate(v))
    return v


def build(cls: type, d: Any, field: str, keys: tuple[str, ...] | None = None) -> Any:
    """cls(**d) with every key required (or just `keys`, the rest default) and checked."""
    keys = field_names(cls) if keys is None else keys
    table(d, field, keys)
    hints = get_type_hints(cls)
    return cls(**{k: value(hints[k], k, d[k], f"{field}.{k}") for k in keys})


def field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


def array(v: Any, field: str, allow_empty: bool = False) -> list:
    if not isinstance(v, (list, tuple)) or not (v or allow_empty):
        raise ConfigError(field, v, "write a non-empty array of tables ([[...]])")
    return list(v)


def unique(item: Any, previous: list, field: str) -> Any:
    if item.name in (q.name for q in previous):
        raise ConfigError(f"{field}.name", item.name, "names must be unique")
    return item

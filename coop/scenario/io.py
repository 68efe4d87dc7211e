"""A scenario as plain data: the parsed TOML (a dict) -> checked :class:`coop.scenario.Scenario`, and back.

Every leaf is checked by its annotated type and by its name (:mod:`coop.scenario.checks`);
every wrong value raises :class:`coop.errors.ConfigError` naming the dotted field (e.g.
``robots[1].gains.K_R``) and the fix, so the CLI prints one sentence. :func:`with_overrides`
changes values after loading and re-validates everything (``dataclasses.replace`` would skip
every check).
"""

from __future__ import annotations

import math
import re
from dataclasses import fields, is_dataclass
from typing import Any, get_type_hints

import numpy as np

from coop import models
from coop.errors import ConfigError
from coop.scenario import checks, object_geometry
from coop.scenario.spec import (
    DEFAULT_CONTROLLER,
    FORCE_KINDS,
    OBJECT_SHAPES,
    TANGENTIAL_FORCES,
    ForceSegment,
    ModelError,
    ObjectSpec,
    PathSpec,
    Phase,
    RobotSpec,
    Robustness,
    Scenario,
    Vec3,
)

# --- reading: every leaf is checked by its annotated type, and by these tables by name ---

_TOP = (
    "name",
    "duration_s",
    "control_period_s",
    "physics_substeps",
    "velocity",
    "sensing",
    "difference",
    "phases",
    "force",
    "object",
    "path",
    "robots",
    "torque_delay_periods",
    "torque_loss_ratio",
    "robustness",
)
#: Optional top-level keys and their values if absent.
_TOP_DEFAULTS: dict[str, Any] = {"torque_delay_periods": 0, "torque_loss_ratio": 0.0}


def _phases(v: Any, duration: float) -> tuple[Phase, ...]:
    out: list[Phase] = []
    for i, p in enumerate(checks.array(v, "phases")):
        f, p = f"phases[{i}]", checks.build(Phase, p, f"phases[{i}]")
        if i == 0 and p.start_s != 0.0:
            raise ConfigError(f"{f}.start_s", p.start_s, "the first phase must start at 0")
        if out and p.start_s <= out[-1].start_s:
            raise ConfigError(
                f"{f}.start_s", p.start_s, f"must be > {out[-1].start_s:g}, the previous start_s"
            )
        if p.start_s >= duration:
            raise ConfigError(f"{f}.start_s", p.start_s, f"must be < duration_s = {duration:g}")
        out.append(checks.unique(p, out, f))
    return tuple(out)


_TANGENTIAL_DEFAULT = TANGENTIAL_FORCES[0]  # "zero", the paper


def _tangential(v: Any) -> str:
    """force.tangential, optional: one of TANGENTIAL_FORCES (checked here only)."""
    if not (isinstance(v, str) and v in TANGENTIAL_FORCES):
        raise ConfigError(
            "force.tangential",
            v,
            f"use one of {', '.join(TANGENTIAL_FORCES)} "
            f"(the desired tangential force of each finger; {_TANGENTIAL_DEFAULT} if absent)",
        )
    return v


def _force(v: Any, duration: float) -> tuple[ForceSegment, ...]:
    out: list[ForceSegment] = []
    if isinstance(v, dict) and "tangential" not in v:  # optional, checked by _tangential
        v = {**v, "tangential": _TANGENTIAL_DEFAULT}
    for i, s in enumerate(
        checks.array(checks.table(v, "force", ("segments", "tangential"))["segments"], "force.segments", True)
    ):
        f = f"force.segments[{i}]"
        if not isinstance(s, dict) or s.get("kind") not in FORCE_KINDS:
            raise ConfigError(
                f"{f}.kind",
                s.get("kind") if isinstance(s, dict) else s,
                f"use one of {', '.join(FORCE_KINDS)}",
            )
        s = checks.build(ForceSegment, s, f, ("kind", "start_s", "end_s", "value_N") + FORCE_KINDS[s["kind"]])
        if not s.start_s < s.end_s <= duration:
            raise ConfigError(f"{f}.end_s", s.end_s, f"must be > start_s = {s.start_s:g} and <= duration_s")
        if out and s.start_s < out[-1].end_s:
            raise ConfigError(
                f"{f}.start_s",
                s.start_s,
                f"must be >= {out[-1].end_s:g}, the previous end_s "
                "(segments may not overlap and must be listed in time order)",
            )
        out.append(s)
    return tuple(out)


_PATH_DEFAULTS: dict[str, float] = {
    "put_down_clearance_m": 0.0
}  # optional path keys and their values if absent


def _path(v: Any, duration: float) -> PathSpec:
    if isinstance(v, dict):
        v = {**_PATH_DEFAULTS, **v}
    p = checks.build(PathSpec, v, "path")
    chain = [k for k in checks.field_names(PathSpec) if k.endswith(("_start_s", "_end_s"))]  # in time order
    rule = f"path times must be non-decreasing: 0 <= {' <= '.join(chain)} <= duration_s"
    for a, b in zip(["0"] + chain, chain + ["duration_s"]):
        va = 0.0 if a == "0" else getattr(p, a)
        vb = duration if b == "duration_s" else getattr(p, b)
        if vb < va:
            bad = a if b == "duration_s" else b
            raise ConfigError(
                f"path.{bad}", getattr(p, bad), f"{b} = {vb:g} must be >= {a} = {va:g} ({rule})"
            )
    return p


def _object(v: Any) -> ObjectSpec:
    if not isinstance(v, dict):
        raise ConfigError("object", v, "write a TOML table")
    shape = v.get("shape", "box")
    if shape not in OBJECT_SHAPES:
        raise ConfigError("object.shape", shape, f"use one of {', '.join(OBJECT_SHAPES)}")
    keys = ("mass_kg", "center_on_stand_m", "friction") + OBJECT_SHAPES[shape]
    checks.table(v, "object", keys + (("shape",) if "shape" in v else ()))
    hints = get_type_hints(ObjectSpec)
    out = {
        k: checks.value(Vec3 if k == "half_size_m" else hints[k], k, v[k], f"object.{k}")
        for k in keys
        if k != "prism_vertices_xy_m"
    }
    if shape == "prism":
        field, xy = "object.prism_vertices_xy_m", v["prism_vertices_xy_m"]
        if (
            not isinstance(xy, list)
            or len(xy) < 3
            or not all(isinstance(p, list) and len(p) == 2 for p in xy)
        ):
            raise ConfigError(field, xy, "write a list of at least 3 [x, y] pairs")
        out["prism_vertices_xy_m"] = tuple(
            tuple(checks.num(c, f"{field}[{i}][{j}]") for j, c in enumerate(p)) for i, p in enumerate(xy)
        )
        if not object_geometry.polygon_is_convex_ccw(np.array(out["prism_vertices_xy_m"])):
            raise ConfigError(
                field, xy, "list the vertices of a convex polygon, counter-clockwise seen from +z"
            )
    return ObjectSpec(shape=shape, **out)


def _contacts(robots: tuple[RobotSpec, ...], obj: ObjectSpec) -> None:
    for i, r in enumerate(robots):
        if object_geometry.contact_face(obj, r.contact_offset_m, r.push_direction_in_world) is None:
            raise ConfigError(
                f"robots[{i}].contact_offset_m",
                list(r.contact_offset_m),
                "put the contact point on a face of the object, with push_direction_in_world "
                f"that face's inward normal (within {object_geometry.CONTACT_TOLERANCE_M:g} m)",
            )


#: Optional keys of a robot and their values if absent (model_error: each of its keys).
_ROBOT_DEFAULTS: dict[str, Any] = {
    "controller": DEFAULT_CONTROLLER,
    "controller_options": {},
    "force_sensor": False,
}


def _robots(v: Any) -> tuple[RobotSpec, ...]:
    out: list[RobotSpec] = []
    for i, r in enumerate(checks.array(v, "robots")):
        if isinstance(r, dict):  # [robots.model_error] and each of its keys are optional
            r = {
                **_ROBOT_DEFAULTS,
                **r,
                "model_error": {**_plain(ModelError()), **r.get("model_error", {})}
                if isinstance(r.get("model_error", {}), dict)
                else r["model_error"],
            }
        f, r = f"robots[{i}]", checks.build(RobotSpec, r, f"robots[{i}]")
        n = models.joint_count(r.model)
        for field, vec in (("ik_seed_rad", r.ik_seed_rad), ("gains.K_R", r.gains.K_R)):
            if len(vec) != n:
                raise ConfigError(
                    f"{f}.{field}", list(vec), f"write {n} numbers, one per joint of model {r.model!r}"
                )
        if abs(math.hypot(*r.push_direction_in_world) - 1.0) > 1e-6:
            raise ConfigError(
                f"{f}.push_direction_in_world",
                list(r.push_direction_in_world),
                "write a unit vector (norm 1 within 1e-6)",
            )
        out.append(checks.unique(r, out, f))
    return tuple(out)


def scenario_from_dict(d: dict) -> Scenario:
    """Build and validate a Scenario from the parsed TOML (a plain dict)."""
    if isinstance(d, dict):
        d = {**_TOP_DEFAULTS, **d}
        # [robustness] and each of its keys are optional
        given = d.get("robustness", {})
        d["robustness"] = {**_plain(Robustness()), **given} if isinstance(given, dict) else given
    checks.table(d, "", _TOP)
    hints = get_type_hints(Scenario)
    top = {
        k: checks.value(hints[k], k, d[k], k)
        for k in _TOP
        if k in hints and k not in ("phases", "path", "robots", "object")
    }
    period, duration = top["control_period_s"], top["duration_s"]
    if abs(duration / period - round(duration / period)) > 1e-6 or period > duration:
        raise ConfigError(
            "control_period_s", period, f"duration_s = {duration:g} must be a whole number of periods"
        )
    if top["torque_loss_ratio"] >= 1.0:
        raise ConfigError("torque_loss_ratio", top["torque_loss_ratio"], "write a share >= 0 and < 1")
    if top["difference"].filter_cutoff_hz >= 0.5 / period:  # a sampled filter cannot cut above Nyquist
        raise ConfigError(
            "difference.filter_cutoff_hz",
            top["difference"].filter_cutoff_hz,
            f"write 0 or a value < {0.5 / period:g} Hz (the Nyquist frequency)",
        )
    obj, robots = _object(d["object"]), _robots(d["robots"])
    _contacts(robots, obj)
    segments = _force(d["force"], duration)  # checks that [force] is a table first
    tangential = _tangential(d["force"].get("tangential", _TANGENTIAL_DEFAULT))
    return Scenario(
        **top,
        object=obj,
        phases=_phases(d["phases"], duration),
        force_segments=segments,
        force_tangential=tangential,
        path=_path(d["path"], duration),
        robots=robots,
    )


def _plain(x: Any) -> Any:
    if is_dataclass(x):
        return {f.name: _plain(getattr(x, f.name)) for f in fields(x)}
    if isinstance(x, dict):  # controller_options: a copy, as with_overrides writes into it
        return {k: _plain(v) for k, v in x.items()}
    return [_plain(v) for v in x] if isinstance(x, (tuple, list)) else x


def scenario_to_dict(s: Scenario, full: bool = False) -> dict:
    """Plain dict in the TOML layout (tomli_w.dumps-able); scenario_from_dict inverts it.

    The optional fields (torque_delay_periods, robots[i].model_error, robots[i].force_sensor,
    force.tangential, path.put_down_clearance_m) are left out where they have their default value, as a
    hand-written file has, unless ``full``."""
    d = _plain(s)
    d.pop("fingers")  # not a file field: see Scenario.fingers
    if not full:
        for k, v in _TOP_DEFAULTS.items():
            if d[k] == v:
                del d[k]
        for r in d["robots"]:
            if r["model_error"] == _plain(ModelError()):
                del r["model_error"]
            for key, default in _ROBOT_DEFAULTS.items():
                if r[key] == default:
                    del r[key]
        if d["robustness"] == _plain(Robustness()):
            del d["robustness"]
        for key, default in _PATH_DEFAULTS.items():
            if d["path"][key] == default:
                del d["path"][key]
    segs = d.pop("force_segments")
    for seg in segs:  # write only the keys of the segment's kind, as a hand-written file has
        for k in {k for ks in FORCE_KINDS.values() for k in ks} - set(FORCE_KINDS[seg["kind"]]):
            del seg[k]
    tangential = d.pop("force_tangential")
    d["force"] = {"segments": segs}
    if full or tangential != _TANGENTIAL_DEFAULT:  # optional: a hand-written file leaves the default out
        d["force"]["tangential"] = tangential
    obj = d["object"]  # only the keys of its shape, as a hand-written file has
    for k in {k for ks in OBJECT_SHAPES.values() for k in ks} - set(OBJECT_SHAPES[obj["shape"]]):
        del obj[k]
    if obj["shape"] == "box":  # the default, which the paper's files leave out
        del obj["shape"]
    return {k: d[k] for k in _TOP if k in d}  # an optional field left out above is absent


def with_overrides(scenario: Scenario, **changes: Any) -> Scenario:
    """A re-validated copy with some values changed, keyed by TOML field name.

    ``with_overrides(s, velocity="difference", control_period_s=0.002)``; nested fields
    use ``__`` or a dotted string: ``with_overrides(s, sensing__seed=3)`` or
    ``with_overrides(s, **{"robots[1].gains.k_d": 10.0})``.
    """
    d = scenario_to_dict(scenario, full=True)  # every optional field there, to be overridden
    for key, value in changes.items():
        *parents, last = [int(p) if p.isdigit() else p for p in re.split(r"\.|__|\[(\d+)\]", key) if p]
        node: Any = d
        try:
            for p in parents:
                node = node[p]
            if isinstance(node, list):
                node[last]  # type: ignore[index]  # an index must exist already; a new dict key is reported below
            node[last] = value
        except (KeyError, IndexError, TypeError):
            raise ConfigError(key, value, "no such field in the scenario") from None
    return scenario_from_dict(d)  # re-validates everything, and reports an unknown key

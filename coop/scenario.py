"""The scenario: every number of one experiment, read from a TOML file and checked.

Units are SI and carried in the field names (``_s``, ``_m``, ``_N``, ``_rad``...).
Positions and directions are in the WORLD frame (the paper's "palm frame": origin at the
base of the A465, x towards the other arm, z up) unless a name says ``in_base``.

Every wrong value raises :class:`coop.errors.ConfigError` naming the dotted field
(e.g. ``robots[1].gains.K_R``) and the fix, so the CLI prints one sentence.

Changing a value after loading (CLI flags ``--velocity``, ``--control-period``) goes
through :func:`with_overrides`, which re-validates; ``dataclasses.replace`` would work
on these frozen dataclasses too but skips every check, so do not use it for user input.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path
from typing import Any, get_type_hints

import numpy as np

from coop.errors import ConfigError

VELOCITY_VARIANTS = ("observer", "difference", "oracle")
KNOWN_MODELS = ("a465", "a255")  # one kinematic/dynamic model per name under coop/models
FORCE_KINDS = {"ramp": ("slope_N_per_s",), "sine": ("amplitude_N", "rate_rad_s")}
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Sensing:
    encoder_counts_per_deg: float  # encoder quantisation [counts/deg]; 0 = ideal
    noise_std_rad: float  # white noise added to each joint reading [rad]
    seed: int  # seed of that noise


@dataclass(frozen=True)
class Difference:
    filter_cutoff_hz: float  # 0 = pure backward difference, else first-order low-pass [Hz]


@dataclass(frozen=True)
class Phase:
    name: str
    start_s: float  # lasts until the next phase starts (the last one until duration_s)
    constrained: bool  # True: the arm pushes on the object, control law (11) with force part


@dataclass(frozen=True)
class ForceSegment:
    """ramp: lambda = value_N + slope_N_per_s (t - start_s); sine: value_N +
    amplitude_N sin(rate_rad_s (t - start_s)) [N]; see coop.desired_force."""

    kind: str
    start_s: float
    end_s: float
    value_N: float
    slope_N_per_s: float = 0.0
    amplitude_N: float = 0.0
    rate_rad_s: float = 0.0


@dataclass(frozen=True)
class ObjectSpec:
    mass_kg: float
    half_size_m: Vec3  # half extents along world x, y, z [m]
    center_on_stand_m: Vec3  # box centre resting on the stand = grasp centre (world) [m]
    friction: Vec3  # sliding [-], torsional [m], rolling [m] (MuJoCo convention)


@dataclass(frozen=True)
class PathSpec:
    """Times [s] and circle of the grasp-centre path; see coop.task_path."""

    approach_start_s: float
    lift_start_s: float
    lift_end_s: float
    circle_start_s: float
    circle_end_s: float
    put_down_start_s: float
    put_down_end_s: float
    return_end_s: float
    circle_radius_m: float
    circle_omega_rad_s: float
    circle_top_z_m: float


@dataclass(frozen=True)
class Gains:
    """Paper eqs. (5), (11), (13)-(14): Lambda_i = Lambda I [1/s], K_R = diag(K_R)
    [N m s/rad], k_d [1/s] observer gain, beta [1/s] constrained-position gain."""

    Lambda: float
    K_R: Vec3
    k_d: float
    beta: float


@dataclass(frozen=True)
class RobotSpec:
    name: str
    model: str
    base_pos_in_world_m: Vec3
    base_yaw_deg: float  # rotation of the base about world z [deg]
    push_direction_in_world: Vec3  # unit normal of its contact face, into the object
    contact_offset_m: Vec3  # contact point minus grasp centre (world) [m]
    initial_tip_pos_in_world_m: Vec3
    ik_seed_rad: Vec3  # starting joint guess for the inverse kinematics [rad]
    gains: Gains

    @property
    def R_world_base(self) -> np.ndarray:
        """3x3 rotation base -> world about z: v_world = R_world_base @ v_base."""
        c, s = math.cos(math.radians(self.base_yaw_deg)), math.sin(math.radians(self.base_yaw_deg))
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Scenario:
    name: str
    duration_s: float
    control_period_s: float
    physics_substeps: int  # physics timestep = control_period_s / physics_substeps
    velocity: str  # one of VELOCITY_VARIANTS
    sensing: Sensing
    difference: Difference
    phases: tuple[Phase, ...]
    force_segments: tuple[ForceSegment, ...]  # the TOML [[force.segments]]
    object: ObjectSpec
    path: PathSpec
    robots: tuple[RobotSpec, ...]

    @property
    def physics_timestep_s(self) -> float:
        return self.control_period_s / self.physics_substeps

    @property
    def n_steps(self) -> int:
        return round(self.duration_s / self.control_period_s)

    @property
    def robot_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.robots)

    def robot(self, name: str) -> RobotSpec:
        for r in self.robots:
            if r.name == name:
                return r
        raise ConfigError("robot", name, f"use one of {', '.join(self.robot_names)}")

    def phase_at(self, t: float) -> Phase:
        """The phase containing t [s]; t < 0 gives the first, t > duration the last."""
        return next((p for p in reversed(self.phases) if p.start_s <= t), self.phases[0])

    def constrained_at(self, t: float) -> bool:
        return self.phase_at(t).constrained


# --- reading: every leaf is checked by its annotated type, and by these tables by name ---

_LOWER = {  # field name -> (lower bound, strict): a number below (or at, if strict) it is rejected
    "duration_s": (0, True), "control_period_s": (0, True), "physics_substeps": (1, False), "seed": (0, False),
    "encoder_counts_per_deg": (0, False), "noise_std_rad": (0, False), "filter_cutoff_hz": (0, False),
    "start_s": (0, False), "mass_kg": (0, True), "half_size_m": (0, True), "friction": (0, False),
    "circle_radius_m": (0, False), "Lambda": (0, True), "K_R": (0, True), "k_d": (0, True), "beta": (0, True)}
_CHOICES = {"velocity": VELOCITY_VARIANTS, "model": KNOWN_MODELS}
_TOP = ("name", "duration_s", "control_period_s", "physics_substeps", "velocity", "sensing",
        "difference", "phases", "force", "object", "path", "robots")


def _table(d: Any, field: str, keys: tuple[str, ...]) -> dict:
    if not isinstance(d, dict):
        raise ConfigError(field or "scenario", d, "write a TOML table")
    for k in d:
        if k not in keys:
            raise ConfigError(f"{field}.{k}".lstrip("."), d[k], f"unknown key; allowed keys are {', '.join(keys)}")
    for k in keys:
        if k not in d:
            raise ConfigError(f"{field}.{k}".lstrip("."), None, "this key is required; add it")
    return d


def _num(v: Any, field: str, lo: float | None = None, strict: bool = False) -> float:
    # bool is an int in Python, but `true` for a number is a typo, not a value
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(field, v, "write a finite number")
    if lo is not None and (v <= lo if strict else v < lo):
        raise ConfigError(field, v, f"write a number {'>' if strict else '>='} {lo:g}")
    return float(v)


def _value(t: Any, key: str, v: Any, field: str) -> Any:
    """Check one leaf v against its annotated type t and the bounds of its key."""
    lo, strict = _LOWER.get(key, (None, False))
    if is_dataclass(t):
        return _build(t, v, field)
    if t is bool and not isinstance(v, bool):
        raise ConfigError(field, v, "write true or false")
    if t is int and (isinstance(v, bool) or not isinstance(v, int) or v < (lo or 0)):
        raise ConfigError(field, v, f"write an integer >= {lo or 0} (no decimal point)")
    if t is str and (not isinstance(v, str) or not v):
        raise ConfigError(field, v, "write a non-empty string")
    if t is str and key in _CHOICES and v not in _CHOICES[key]:
        raise ConfigError(field, v, f"use one of {', '.join(_CHOICES[key])}")
    if t is float:
        return _num(v, field, lo, strict)
    if t == Vec3:  # every vector here is 3-D: a position, a direction, 3 joints, 3 gains
        if not isinstance(v, (list, tuple)) or len(v) != 3:
            raise ConfigError(field, v, "write a list of exactly 3 numbers")
        return tuple(_num(x, f"{field}[{i}]", lo, strict) for i, x in enumerate(v))
    return v


def _build(cls: type, d: Any, field: str, keys: tuple[str, ...] | None = None) -> Any:
    """cls(**d) with every key required (or just `keys`, the rest default) and checked."""
    keys = _keys(cls) if keys is None else keys
    _table(d, field, keys)
    hints = get_type_hints(cls)
    return cls(**{k: _value(hints[k], k, d[k], f"{field}.{k}") for k in keys})


def _keys(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


def _array(v: Any, field: str, allow_empty: bool = False) -> list:
    if not isinstance(v, (list, tuple)) or not (v or allow_empty):
        raise ConfigError(field, v, "write a non-empty array of tables ([[...]])")
    return list(v)


def _unique(item: Any, previous: list, field: str) -> Any:
    if item.name in (q.name for q in previous):
        raise ConfigError(f"{field}.name", item.name, "names must be unique")
    return item


def _phases(v: Any, duration: float) -> tuple[Phase, ...]:
    out: list[Phase] = []
    for i, p in enumerate(_array(v, "phases")):
        f, p = f"phases[{i}]", _build(Phase, p, f"phases[{i}]")
        if i == 0 and p.start_s != 0.0:
            raise ConfigError(f"{f}.start_s", p.start_s, "the first phase must start at 0")
        if out and p.start_s <= out[-1].start_s:
            raise ConfigError(f"{f}.start_s", p.start_s, f"must be > {out[-1].start_s:g}, the previous start_s")
        if p.start_s >= duration:
            raise ConfigError(f"{f}.start_s", p.start_s, f"must be < duration_s = {duration:g}")
        out.append(_unique(p, out, f))
    return tuple(out)


def _force(v: Any, duration: float) -> tuple[ForceSegment, ...]:
    out: list[ForceSegment] = []
    for i, s in enumerate(_array(_table(v, "force", ("segments",))["segments"], "force.segments", True)):
        f = f"force.segments[{i}]"
        if not isinstance(s, dict) or s.get("kind") not in FORCE_KINDS:
            raise ConfigError(f"{f}.kind", s.get("kind") if isinstance(s, dict) else s,
                              f"use one of {', '.join(FORCE_KINDS)}")
        s = _build(ForceSegment, s, f, ("kind", "start_s", "end_s", "value_N") + FORCE_KINDS[s["kind"]])
        if not s.start_s < s.end_s <= duration:
            raise ConfigError(f"{f}.end_s", s.end_s, f"must be > start_s = {s.start_s:g} and <= duration_s")
        if out and s.start_s < out[-1].end_s:
            raise ConfigError(f"{f}.start_s", s.start_s, f"must be >= {out[-1].end_s:g}, the previous end_s "
                              "(segments may not overlap and must be listed in time order)")
        out.append(s)
    return tuple(out)


def _path(v: Any, duration: float) -> PathSpec:
    p = _build(PathSpec, v, "path")
    chain = [k for k in _keys(PathSpec) if k.endswith(("_start_s", "_end_s"))]  # in time order
    rule = f"path times must be non-decreasing: 0 <= {' <= '.join(chain)} <= duration_s"
    for a, b in zip(["0"] + chain, chain + ["duration_s"]):
        va = 0.0 if a == "0" else getattr(p, a)
        vb = duration if b == "duration_s" else getattr(p, b)
        if vb < va:
            bad = a if b == "duration_s" else b
            raise ConfigError(f"path.{bad}", getattr(p, bad), f"{b} = {vb:g} must be >= {a} = {va:g} ({rule})")
    return p


def _robots(v: Any) -> tuple[RobotSpec, ...]:
    out: list[RobotSpec] = []
    for i, r in enumerate(_array(v, "robots")):
        f, r = f"robots[{i}]", _build(RobotSpec, r, f"robots[{i}]")
        if abs(math.hypot(*r.push_direction_in_world) - 1.0) > 1e-6:
            raise ConfigError(f"{f}.push_direction_in_world", list(r.push_direction_in_world),
                              "write a unit vector (norm 1 within 1e-6)")
        out.append(_unique(r, out, f))
    return tuple(out)


def scenario_from_dict(d: dict) -> Scenario:
    """Build and validate a Scenario from the parsed TOML (a plain dict)."""
    _table(d, "", _TOP)
    hints = get_type_hints(Scenario)
    top = {k: _value(hints[k], k, d[k], k) for k in _TOP if k in hints and k not in ("phases", "path", "robots")}
    period, duration = top["control_period_s"], top["duration_s"]
    if abs(duration / period - round(duration / period)) > 1e-6 or period > duration:
        raise ConfigError("control_period_s", period, f"duration_s = {duration:g} must be a whole number of periods")
    if top["difference"].filter_cutoff_hz >= 0.5 / period:  # a sampled filter cannot cut above Nyquist
        raise ConfigError("difference.filter_cutoff_hz", top["difference"].filter_cutoff_hz,
                          f"write 0 or a value < {0.5 / period:g} Hz (the Nyquist frequency)")
    return Scenario(**top, phases=_phases(d["phases"], duration), force_segments=_force(d["force"], duration),
                    path=_path(d["path"], duration), robots=_robots(d["robots"]))


def _plain(x: Any) -> Any:
    if is_dataclass(x):
        return {f.name: _plain(getattr(x, f.name)) for f in fields(x)}
    return [_plain(v) for v in x] if isinstance(x, (tuple, list)) else x


def scenario_to_dict(s: Scenario) -> dict:
    """Plain dict in the TOML layout (tomli_w.dumps-able); scenario_from_dict inverts it."""
    d = _plain(s)
    segs = d.pop("force_segments")
    for seg in segs:  # write only the keys of the segment's kind, as a hand-written file has
        for k in {k for ks in FORCE_KINDS.values() for k in ks} - set(FORCE_KINDS[seg["kind"]]):
            del seg[k]
    d["force"] = {"segments": segs}
    return {k: d[k] for k in _TOP}


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    try:
        with open(path, "rb") as fh:
            d = tomllib.load(fh)
    except OSError as e:
        raise ConfigError("scenario", str(path), f"give a readable TOML file ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("scenario", str(path), f"fix the TOML syntax ({e})") from None
    return scenario_from_dict(d)


def with_overrides(scenario: Scenario, **changes: Any) -> Scenario:
    """A re-validated copy with some values changed, keyed by TOML field name.

    ``with_overrides(s, velocity="difference", control_period_s=0.002)``; nested fields
    use ``__`` or a dotted string: ``with_overrides(s, sensing__seed=3)`` or
    ``with_overrides(s, **{"robots[1].gains.k_d": 10.0})``.
    """
    d = scenario_to_dict(scenario)
    for key, value in changes.items():
        *parents, last = [int(p) if p.isdigit() else p for p in re.split(r"\.|__|\[(\d+)\]", key) if p]
        node: Any = d
        try:
            for p in parents:
                node = node[p]
            if isinstance(node, list):
                node[last]  # an index must exist already; a new dict key is reported below
            node[last] = value
        except (KeyError, IndexError, TypeError):
            raise ConfigError(key, value, "no such field in the scenario") from None
    return scenario_from_dict(d)  # re-validates everything, and reports an unknown key

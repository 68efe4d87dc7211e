"""Dashboard-bound messages: agent internals (DiagMsg) and plant ground truth (TruthMsg).

Same wire conventions as :mod:`bus_schema.messages`. These are the largest payloads
and the only ones with estimated or true velocities and forces; agents never receive
them.
"""

from __future__ import annotations

import re
from collections.abc import Collection
from dataclasses import dataclass, field

import numpy as np

from .base import SCHEMA_VERSION, Message
from .codec import WIRE_ARRAYS, ArrayFormat, pack_map, read_float, read_map, read_seq, read_str, unpack_map
from .errors import BusSchemaError
from .keys import BadNameError, check_name

# (attribute, wire name) of the joint arrays of a DiagMsg, in wire order.
_DIAG_ARRAYS = (
    ("q_hat", "q_h"), ("qdot_hat", "qdot_h"), ("z", "z"), ("s", "s"), ("r", "r"), ("q_d", "q_d")
)  # fmt: skip
#: The named values of a DiagMsg that have an entry of their own (the paper's), wire names.
DIAG_FIELDS = {**dict(_DIAG_ARRAYS), "lambda_d": "lam_d"}
#: A named diagnostic: 1 to 32 of [A-Za-z0-9_]; at most MAX_NAMED of them in one DiagMsg,
#: each 1 to MAX_NAMED_LEN float64 values.
DIAG_NAME = re.compile(r"[A-Za-z0-9_]{1,32}")
MAX_NAMED = 16
MAX_NAMED_LEN = 64


@dataclass(frozen=True, eq=False, slots=True)
class DiagMsg(Message):
    """A controller's internals, agent -> dashboard, on ``keys.diag(run, robot)``.

    Every value is optional: a controller sends what it has (agents.controller_api,
    ``diagnostics()``). The paper's controller-observer sends the first seven, each in an entry
    of its own; any other controller's values travel by name in ``named``.

    Attributes:
        seq: control step index k of the StateMsg it was computed from (>= 0).
        sim_time_s: simulation time of that StateMsg [s].
        q_hat: observer estimate of the joint positions, float64[n] [rad], or None.
        qdot_hat: observer estimate of the joint velocities, float64[n] [rad/s], or None.
        z: observation error z = q - q_hat, float64[n] [rad], or None.
        s: the agent's estimate of s = qdot - qdot_r (6), float64[n] [rad/s], or None.
        r: the agent's estimate of r = qdot - qdot_o = zdot + Lambda z (9), float64[n] [rad/s],
            or None.
        q_d: desired joint positions, float64[n] [rad], or None.
        lambda_d: desired contact forces, float64[m], m >= 0 [N], in the convention
            (frame and ordering) of the controller that computes them, or None.
        compute_s: wall-clock time the agent spent on this step [s].
        named: any other named values, name -> float64[1 .. MAX_NAMED_LEN] (units: the
            controller's, in its names); at most MAX_NAMED names matching DIAG_NAME.

    Wire map: ``{"v": 1, "k": seq, "t": sim_time_s, "q_h": bin<f8[n]>,
    "qdot_h": bin<f8[n]>, "z": bin<f8[n]>, "s": bin<f8[n]>, "r": bin<f8[n]>,
    "q_d": bin<f8[n]>, "lam_d": bin<f8[m]>, "c": compute_s}``, each array entry only when
    given (the joint arrays present all of one length n), plus ``"x": {name: bin<f8[k]>}`` when
    ``named`` is not empty (so the paper's map is the one of older builds, byte for byte).
    """

    seq: int
    sim_time_s: float
    q_hat: np.ndarray | None
    qdot_hat: np.ndarray | None
    z: np.ndarray | None
    s: np.ndarray | None
    r: np.ndarray | None
    q_d: np.ndarray | None
    lambda_d: np.ndarray | None
    compute_s: float
    named: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._seq()
        self._float("sim_time_s")
        given = tuple(name for name, _ in _DIAG_ARRAYS if getattr(self, name) is not None)
        if given:
            self._same_n(given)
        if self.lambda_d is not None:
            self._vec("lambda_d")
        self._float("compute_s")
        named = {}
        if len(self.named) > MAX_NAMED:
            raise ValueError(f"DiagMsg.named has {len(self.named)} names, more than {MAX_NAMED}")
        for name, v in self.named.items():
            a = np.atleast_1d(np.asarray(v, dtype=np.float64))
            if not (isinstance(name, str) and DIAG_NAME.fullmatch(name)) or name in DIAG_FIELDS:
                raise ValueError(f"DiagMsg.named: {name!r} is not 1-32 of [A-Za-z0-9_], nor the paper's")
            if a.ndim != 1 or not 1 <= a.size <= MAX_NAMED_LEN:
                raise ValueError(f"DiagMsg.named[{name!r}]: {a.shape}, not 1 to {MAX_NAMED_LEN} values")
            named[name] = a
        object.__setattr__(self, "named", named)

    @classmethod
    def from_named(cls, seq: int, sim_time_s: float, values: dict, compute_s: float) -> DiagMsg:
        """The DiagMsg of a controller's ``diagnostics()``: the names of :data:`DIAG_FIELDS`
        go to their own entries, the others to ``named``."""
        rest = {k: v for k, v in values.items() if k not in DIAG_FIELDS}
        own = [
            v if v is None or (type(v) is np.ndarray and v.ndim == 1) else np.atleast_1d(v)
            for v in (values.get(k) for k in DIAG_FIELDS)
        ]
        return cls(seq, sim_time_s, *own, compute_s, rest)  # type: ignore[arg-type, misc, call-arg]  # 7 arrays

    def encode(self) -> bytes:
        """Payload bytes of this message."""
        return self._encode(WIRE_ARRAYS)

    def _encode(self, arrays: ArrayFormat) -> bytes:
        pack = arrays.pack
        m: dict = {"v": SCHEMA_VERSION, "k": self.seq, "t": self.sim_time_s}
        for name, wire in DIAG_FIELDS.items():
            v = getattr(self, name)
            if v is not None:
                m[wire] = pack(v)
        m["c"] = self.compute_s
        if self.named:
            m["x"] = {name: pack(v) for name, v in self.named.items()}
        return pack_map(m)

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None, m: int | None = None) -> DiagMsg:
        """Validate and decode; as :meth:`StateMsg.decode`, plus ``m``, the expected
        length of ``lambda_d`` (None: any). With ``n=None`` the joint arrays present must
        still agree in length."""
        return cls._decode(payload, key, n, WIRE_ARRAYS, m)

    @classmethod
    def _decode(
        cls, payload: bytes, key: str, n: int | None, arrays: ArrayFormat, m: int | None = None
    ) -> DiagMsg:
        d = unpack_map(payload, key, SCHEMA_VERSION)
        read = arrays.read
        seq, t = read_seq(d, key), read_float(d, key, "t", "sim_time_s")
        joint = []
        for name, wire in _DIAG_ARRAYS:
            a = read(d, key, wire, name, n) if wire in d else None
            if a is not None:
                n = len(a)  # the first array fixes n for the others
            joint.append(a)
        lam = read(d, key, "lam_d", "lambda_d", m) if "lam_d" in d else None
        named = _read_named(d, key, arrays) if "x" in d else {}
        return cls._trusted(seq, t, *joint, lam, read_float(d, key, "c", "compute_s"), named)


def _read_named(d: dict, key: str, arrays: ArrayFormat) -> dict[str, np.ndarray]:
    """The ``"x"`` map of a DiagMsg: names and arrays, checked as the message's own entries."""
    x = read_map(d, key, "x", "named")
    if len(x) > MAX_NAMED:
        raise BusSchemaError(key, "shape", f"'x' (named) has {len(x)} names, more than {MAX_NAMED}")
    out = {}
    for name in x:
        if type(name) is not str or not DIAG_NAME.fullmatch(name) or name in DIAG_FIELDS:
            raise BusSchemaError(key, "bad_type", f"'x' (named) has the invalid name {name!r}")
        a = arrays.read(x, key, name, f"named[{name!r}]", None)
        if not 1 <= len(a) <= MAX_NAMED_LEN:
            raise BusSchemaError(
                key, "shape", f"'x' (named) {name!r} has {len(a)} values, expected 1 .. {MAX_NAMED_LEN}"
            )
        out[name] = a
    return out


@dataclass(frozen=True, eq=False, slots=True)
class RobotTruth(Message):
    """Ground truth of one robot inside a :class:`TruthMsg`.

    Attributes:
        q: joint positions, float64[n] [rad].
        qdot: joint velocities, float64[n] [rad/s].
        tau: joint torques applied over the previous control period [t - T, t), float64[n] [N·m]
            (the TruthMsg of step k is published before torque k exists).
        force_world: force the fingertip applies on the object, float64[3] [N],
            world frame.
        tip_pos: fingertip position, float64[3] [m], world frame.

    Wire map: ``{"q": bin<f8[n]>, "qdot": bin<f8[n]>, "tau": bin<f8[n]>,
    "f": bin<f8[3]>, "tip": bin<f8[3]>}``.
    """

    q: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    force_world: np.ndarray
    tip_pos: np.ndarray

    def __post_init__(self) -> None:
        self._same_n(("q", "qdot", "tau"))
        self._vec("force_world", 3)
        self._vec("tip_pos", 3)

    def _to_map(self) -> dict:
        pack = WIRE_ARRAYS.pack
        return {
            "q": pack(self.q), "qdot": pack(self.qdot), "tau": pack(self.tau),
            "f": pack(self.force_world), "tip": pack(self.tip_pos),
        }  # fmt: skip

    @classmethod
    def _from_map(cls, d: dict, key: str, robot: str, n: int | None) -> RobotTruth:
        read, where = WIRE_ARRAYS.read, f"robots[{robot!r}]"
        q = read(d, key, "q", f"{where}.q", n)
        n = len(q)
        return cls._trusted(
            q,
            read(d, key, "qdot", f"{where}.qdot", n),
            read(d, key, "tau", f"{where}.tau", n),
            read(d, key, "f", f"{where}.force_world", 3),
            read(d, key, "tip", f"{where}.tip_pos", 3),
        )


@dataclass(frozen=True, eq=False, slots=True)
class TruthMsg(Message):
    """Ground truth of the whole scene, plant -> dashboard, on ``keys.truth(run)``.

    The only message with velocities and contact forces; agents never subscribe to it.

    Attributes:
        seq: control step index k (>= 0).
        sim_time_s: simulation time [s].
        phase: name of the scenario phase, e.g. ``"approach"`` or ``"hold"``.
        robots: robot name -> :class:`RobotTruth`.
        object_pos: object position, float64[3] [m], world frame.
        object_quat: object orientation, float64[4], unit quaternion (w, x, y, z),
            object frame -> world frame.

    Wire map: ``{"v": 1, "k": seq, "t": sim_time_s, "ph": phase,
    "rob": {<robot>: RobotTruth map, ...}, "obj_p": bin<f8[3]>, "obj_q": bin<f8[4]>}``.
    """

    seq: int
    sim_time_s: float
    phase: str
    robots: dict[str, RobotTruth]
    object_pos: np.ndarray
    object_quat: np.ndarray

    def __post_init__(self) -> None:
        self._seq()
        self._float("sim_time_s")
        self._str("phase")
        for name, truth in self.robots.items():
            check_name("robot", name)
            if not isinstance(truth, RobotTruth):
                raise ValueError(f"TruthMsg.robots[{name!r}] must be a RobotTruth")
        self._vec("object_pos", 3)
        self._vec("object_quat", 4)

    def encode(self) -> bytes:
        """Payload bytes of this message."""
        pack = WIRE_ARRAYS.pack
        return pack_map({
            "v": SCHEMA_VERSION, "k": self.seq, "t": self.sim_time_s, "ph": self.phase,
            "rob": {name: truth._to_map() for name, truth in self.robots.items()},
            "obj_p": pack(self.object_pos), "obj_q": pack(self.object_quat),
        })  # fmt: skip

    @classmethod
    def decode(
        cls,
        payload: bytes,
        *,
        key: str,
        n: int | None = None,
        robots: Collection[str] | None = None,
    ) -> TruthMsg:
        """Validate and decode; as :meth:`StateMsg.decode`, with ``n`` the joint count
        of every robot, plus ``robots``, the exact set of robot names expected
        (None: any valid names; a missing robot is ``missing_field``, an extra one
        ``shape``)."""
        d = unpack_map(payload, key, SCHEMA_VERSION)
        seq, t = read_seq(d, key), read_float(d, key, "t", "sim_time_s")
        phase = read_str(d, key, "ph", "phase")
        rob = read_map(d, key, "rob", "robots")
        if robots is not None:
            if missing := set(robots) - rob.keys():
                raise BusSchemaError(key, "missing_field", f"robots {sorted(missing)} are missing")
            # sorted by repr: strict_map_key lets bytes keys through beside str ones
            if extra := rob.keys() - set(robots):
                raise BusSchemaError(key, "shape", f"unexpected robots {', '.join(sorted(map(repr, extra)))}")
        truths = {}
        for name, entry in rob.items():
            try:
                check_name("robot", name)
            except BadNameError:
                raise BusSchemaError(key, "bad_type", f"robot name {name!r} is invalid") from None
            if type(entry) is not dict:
                kind = type(entry).__name__
                raise BusSchemaError(key, "bad_type", f"robots[{name!r}] is {kind}, expected a map")
            truths[name] = RobotTruth._from_map(entry, key, name, n)
        pos = WIRE_ARRAYS.read(d, key, "obj_p", "object_pos", 3)
        quat = WIRE_ARRAYS.read(d, key, "obj_q", "object_quat", 4)
        return cls._trusted(seq, t, phase, truths, pos, quat)

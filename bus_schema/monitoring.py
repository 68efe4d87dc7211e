"""Dashboard-bound messages: agent internals (DiagMsg) and plant ground truth (TruthMsg).

Same wire conventions as :mod:`bus_schema.messages`. These are the largest payloads
and the only ones with estimated or true velocities and forces; agents never receive
them.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from .base import SCHEMA_VERSION, Message
from .codec import WIRE_ARRAYS, ArrayFormat, pack_map, read_float, read_map, read_seq, read_str, unpack_map
from .errors import BusSchemaError
from .keys import BadNameError, check_name

# (attribute, wire name) of the joint arrays of a DiagMsg, in wire order.
_DIAG_ARRAYS = (
    ("q_hat", "q_h"), ("qdot_hat", "qdot_h"), ("z", "z"), ("s", "s"), ("r", "r"), ("q_d", "q_d")
)  # fmt: skip


@dataclass(frozen=True, eq=False, slots=True)
class DiagMsg(Message):
    """Observer and controller internals, agent -> dashboard, on ``keys.diag(run, robot)``.

    Attributes:
        seq: control step index k of the StateMsg it was computed from (>= 0).
        sim_time_s: simulation time of that StateMsg [s].
        q_hat: observer estimate of the joint positions, float64[n] [rad].
        qdot_hat: observer estimate of the joint velocities, float64[n] [rad/s].
        z: observation error z = q - q_hat, float64[n] [rad].
        s: the agent's estimate of s = qdot - qdot_r (6), float64[n] [rad/s].
        r: the agent's estimate of r = qdot - qdot_o = zdot + Lambda z (9), float64[n] [rad/s].
        q_d: desired joint positions, float64[n] [rad].
        lambda_d: desired contact forces, float64[m], m >= 0 [N], in the convention
            (frame and ordering) of the controller that computes them.
        compute_s: wall-clock time the agent spent on this step [s].

    Wire map: ``{"v": 1, "k": seq, "t": sim_time_s, "q_h": bin<f8[n]>,
    "qdot_h": bin<f8[n]>, "z": bin<f8[n]>, "s": bin<f8[n]>, "r": bin<f8[n]>,
    "q_d": bin<f8[n]>, "lam_d": bin<f8[m]>, "c": compute_s}``.
    """

    seq: int
    sim_time_s: float
    q_hat: np.ndarray
    qdot_hat: np.ndarray
    z: np.ndarray
    s: np.ndarray
    r: np.ndarray
    q_d: np.ndarray
    lambda_d: np.ndarray
    compute_s: float

    def __post_init__(self) -> None:
        self._seq()
        self._float("sim_time_s")
        self._same_n(tuple(name for name, _ in _DIAG_ARRAYS))
        self._vec("lambda_d")
        self._float("compute_s")

    def encode(self) -> bytes:
        """Payload bytes of this message."""
        return self._encode(WIRE_ARRAYS)

    def _encode(self, arrays: ArrayFormat) -> bytes:
        pack = arrays.pack
        return pack_map({
            "v": SCHEMA_VERSION, "k": self.seq, "t": self.sim_time_s,
            "q_h": pack(self.q_hat), "qdot_h": pack(self.qdot_hat), "z": pack(self.z),
            "s": pack(self.s), "r": pack(self.r), "q_d": pack(self.q_d),
            "lam_d": pack(self.lambda_d), "c": self.compute_s,
        })  # fmt: skip

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None, m: int | None = None) -> DiagMsg:
        """Validate and decode; as :meth:`StateMsg.decode`, plus ``m``, the expected
        length of ``lambda_d`` (None: any). With ``n=None`` the six joint arrays must
        still agree in length."""
        return cls._decode(payload, key, n, WIRE_ARRAYS, m)

    @classmethod
    def _decode(
        cls, payload: bytes, key: str, n: int | None, arrays: ArrayFormat, m: int | None = None
    ) -> DiagMsg:
        d = unpack_map(payload, key, SCHEMA_VERSION)
        read = arrays.read
        seq, t = read_seq(d, key), read_float(d, key, "t", "sim_time_s")
        q_hat = read(d, key, "q_h", "q_hat", n)
        n = len(q_hat)  # the first array fixes n for the others
        joint = [read(d, key, wire, name, n) for name, wire in _DIAG_ARRAYS[1:]]
        lam = read(d, key, "lam_d", "lambda_d", m)
        return cls._trusted(seq, t, q_hat, *joint, lam, read_float(d, key, "c", "compute_s"))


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
            if extra := rob.keys() - set(robots):
                raise BusSchemaError(key, "shape", f"unexpected robots {sorted(map(repr, extra))}")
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

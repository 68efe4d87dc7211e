"""Every message exchanged over the bus, as frozen dataclasses with a msgpack codec.

This module holds the control-loop messages; the dashboard-bound DiagMsg and TruthMsg
live in :mod:`bus_schema.monitoring`, and the start-up check's DigestMsg (what a role runs)
in :mod:`bus_schema.digest`; both are re-exported here.

Wire format: one msgpack map per message, with a ``"v"`` entry equal to
:data:`SCHEMA_VERSION` and short string field names, listed in each class docstring.
Float scalars are msgpack float64; arrays are msgpack ``bin`` holding little-endian
float64 values (``bin<f8[n]>`` below), chosen over lists by measurement (BENCHMARKS.md).
Entries not listed are ignored, so adding an optional entry does not need a new version;
removing or changing one does.

Conventions: joint quantities are in joint order of the robot's model, positions in
[rad], velocities in [rad/s], torques in [N·m]; ``seq`` is the control step index k.
``decode`` accepts untrusted bytes and raises only
:class:`bus_schema.errors.BusSchemaError`. ``encode`` does not check finiteness: a NaN
torque is sent, and the receiver rejects and counts it where it can be seen.
Decoded arrays are read-only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import SCHEMA_VERSION, Message
from .codec import WIRE_ARRAYS, ArrayFormat, pack_map, read_float, read_seq, read_str, unpack_map
from .digest import DigestMsg
from .errors import BusSchemaError
from .monitoring import DiagMsg, RobotTruth, TruthMsg

__all__ = [
    "END_REASONS", "MESSAGE_TYPES", "SCHEMA_VERSION",
    "DiagMsg", "DigestMsg", "EndMsg", "RobotTruth", "StateMsg", "TorqueMsg", "TruthMsg",
]  # fmt: skip

#: Most samples of a TorqueMsg's horizon, and the longest stride between two [periods].
MAX_AHEAD_SAMPLES = 64
MAX_AHEAD_STRIDE = 100
#: Allowed values of :attr:`EndMsg.reason`.
END_REASONS = ("complete", "fault", "stopped", "refused")


@dataclass(frozen=True, eq=False, slots=True)
class StateMsg(Message):
    """Measured joint positions, plant -> agent, on ``keys.state(run, robot)``, and the wrist
    force reading of a robot that has a wrist force sensor.

    Joint positions are all that most agents get: the paper's controller-observer estimates
    velocities and uses no force. A robot whose scenario says ``robots[i].force_sensor = true``
    also gets its own wrist sensor's reading, on its own state key (so, with access control, no
    other agent and not the dashboard may read it: :mod:`bus_schema.topology`).

    Attributes:
        seq: control step index k (>= 0); the agent answers with a TorqueMsg of same seq.
        sim_time_s: simulation time of the measurement [s].
        q: joint positions, float64[n] [rad].
        wrist_force_N: the wrist force sensor's reading, float64[3] [N], WORLD frame, or None
            (the robot has no sensor): the force the fingertip applies ON the object (the sign
            of the desired force lambda_d n, as truth.npz's ``R.force_world``), as measured at
            the wrist: compensated for the tool's weight, and so carrying the tool's inertia
            m_tool a_tool (0.01 N along the push direction on ``short``). Ideal otherwise: no
            noise, bias or filter. :meth:`plant.plant.Plant.wrist_force_world` makes it from
            MuJoCo's ``ft_force``, as computed at the last physics substep before this q.

    Wire map: ``{"v": 1, "k": seq, "t": sim_time_s, "q": bin<f8[n]>}``, plus
    ``"f": bin<f8[3]>`` when there is a wrist force reading (an optional entry: a state
    without it is byte for byte what it was before the field existed).
    """

    seq: int
    sim_time_s: float
    q: np.ndarray
    wrist_force_N: np.ndarray | None = None

    def __post_init__(self) -> None:
        self._seq()
        self._float("sim_time_s")
        self._vec("q")
        if self.wrist_force_N is not None:
            self._vec("wrist_force_N", 3)

    def encode(self) -> bytes:
        """Payload bytes of this message."""
        return self._encode(WIRE_ARRAYS)

    def _encode(self, arrays: ArrayFormat) -> bytes:
        m = {"v": SCHEMA_VERSION, "k": self.seq, "t": self.sim_time_s, "q": arrays.pack(self.q)}
        if self.wrist_force_N is not None:
            m["f"] = arrays.pack(self.wrist_force_N)
        return pack_map(m)

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None) -> StateMsg:
        """Validate and decode a payload that arrived on ``key``.

        Args:
            payload: untrusted bytes from the bus.
            key: key expression it arrived on, used in error messages.
            n: expected number of joints, or None to accept any.

        Raises:
            BusSchemaError: the payload is rejected; ``kind`` says why.
        """
        return cls._decode(payload, key, n, WIRE_ARRAYS)

    @classmethod
    def _decode(cls, payload: bytes, key: str, n: int | None, arrays: ArrayFormat) -> StateMsg:
        m = unpack_map(payload, key, SCHEMA_VERSION)
        return cls._trusted(
            read_seq(m, key),
            read_float(m, key, "t", "sim_time_s"),
            arrays.read(m, key, "q", "q", n),
            arrays.read(m, key, "f", "wrist_force_N", 3) if "f" in m else None,
        )


@dataclass(frozen=True, eq=False, slots=True)
class TorqueMsg(Message):
    """Joint torque command, agent -> plant, on ``keys.torque(run, robot)``.

    Attributes:
        seq: seq of the StateMsg this command answers (>= 0).
        tau: joint torques to apply, float64[n] [N·m].
        compute_s: wall-clock time the agent spent computing tau [s].
        qdot_hat: the agent's velocity estimate at this step, float64[n] [rad/s], or None.
        q_d: the desired joint positions at this step, float64[n] [rad], or None.

    ``qdot_hat`` and ``q_d`` are what the plant records of the agent (truth.npz) each
    step. They ride in the torque so that one message per robot and step is all the plant
    waits for; the full DiagMsg goes to the dashboard at its own, lower rate (issue 10).

    ``ahead`` is the real-time agent's horizon (:mod:`agents.feedforward`): row i is the change
    of its feedforward torque from step seq to step seq + (i + 1) ahead_stride [N·m]. The plant
    applies it if the agent falls silent (:mod:`plant.zero_order_hold`); lockstep agents omit it.

    Wire map: ``{"v": 1, "k": seq, "tau": bin<f8[n]>, "c": compute_s}``, plus
    ``"qh": bin<f8[n]>`` and ``"qd": bin<f8[n]>`` when given (optional entries: older
    senders omit them, and the receiver then records NaN), and ``"ah": bin<f8[H n]>`` (rows
    one after the other, 1 <= H <= MAX_AHEAD_SAMPLES) with ``"as": ahead_stride`` (an int
    1 .. MAX_AHEAD_STRIDE) when there is a horizon.
    """

    seq: int
    tau: np.ndarray
    compute_s: float
    qdot_hat: np.ndarray | None = None
    q_d: np.ndarray | None = None
    ahead: np.ndarray | None = None
    ahead_stride: int = 0

    def __post_init__(self) -> None:
        self._seq()
        n = self._vec("tau")
        self._float("compute_s")
        for name in ("qdot_hat", "q_d"):
            if getattr(self, name) is not None:
                self._vec(name, n)
        if self.ahead is not None:
            a = np.asarray(self.ahead, dtype=np.float64)
            if a.ndim != 2 or a.shape[1] != n or not 1 <= a.shape[0] <= MAX_AHEAD_SAMPLES:
                raise ValueError(f"TorqueMsg.ahead must have shape (H, {n}), 1 <= H <= {MAX_AHEAD_SAMPLES}")
            if type(self.ahead_stride) is not int or not 1 <= self.ahead_stride <= MAX_AHEAD_STRIDE:
                raise ValueError(f"TorqueMsg.ahead_stride must be an int 1 .. {MAX_AHEAD_STRIDE}")
            object.__setattr__(self, "ahead", a)

    def encode(self) -> bytes:
        """Payload bytes of this message."""
        pack = WIRE_ARRAYS.pack
        m = {"v": SCHEMA_VERSION, "k": self.seq, "tau": pack(self.tau), "c": self.compute_s}
        if self.qdot_hat is not None:
            m["qh"] = pack(self.qdot_hat)
        if self.q_d is not None:
            m["qd"] = pack(self.q_d)
        if self.ahead is not None:
            m["ah"] = pack(self.ahead)
            m["as"] = self.ahead_stride
        return pack_map(m)

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None) -> TorqueMsg:
        """Validate and decode; arguments as :meth:`StateMsg.decode`."""
        m = unpack_map(payload, key, SCHEMA_VERSION)
        read = WIRE_ARRAYS.read
        tau = read(m, key, "tau", "tau", n)
        n = len(tau)  # the optional arrays must match tau
        ahead, stride = _read_ahead(m, key, n) if "ah" in m else (None, 0)
        return cls._trusted(
            read_seq(m, key),
            tau,
            read_float(m, key, "c", "compute_s"),
            read(m, key, "qh", "qdot_hat", n) if "qh" in m else None,
            read(m, key, "qd", "q_d", n) if "qd" in m else None,
            ahead,
            stride,
        )


def _read_ahead(m: dict, key: str, n: int) -> tuple[np.ndarray, int]:
    """TorqueMsg's horizon: (H, n) rows and their stride, checked as every array is."""
    flat = WIRE_ARRAYS.read(m, key, "ah", "ahead", None)
    if len(flat) % n or not 1 <= len(flat) // n <= MAX_AHEAD_SAMPLES:
        raise BusSchemaError(
            key,
            "shape",
            f"'ah' (ahead) has {len(flat)} entries, expected H x {n}, 1 <= H <= {MAX_AHEAD_SAMPLES}",
        )
    stride = m.get("as")
    if type(stride) is not int or not 1 <= stride <= MAX_AHEAD_STRIDE:
        raise BusSchemaError(
            key, "bad_type", f"'as' (ahead_stride) is {stride!r}, expected an int 1 .. {MAX_AHEAD_STRIDE}"
        )
    return flat.reshape(-1, n), stride


@dataclass(frozen=True, eq=False, slots=True)
class EndMsg(Message):
    """End of the run, plant -> everyone, on ``keys.end(run)``.

    Attributes:
        seq: last control step index k that was simulated (>= 0).
        sim_time_s: simulation time at the end [s].
        reason: ``"complete"`` (scenario finished), ``"fault"`` (an error stopped the
            plant, see detail), ``"stopped"`` (the user interrupted it) or ``"refused"``
            (the run never started: a role runs another scenario, model file or version
            than the plant, see detail and :mod:`bus_schema.digest`; seq 0).
        detail: one human sentence, may be empty.

    Wire map: ``{"v": 1, "k": seq, "t": sim_time_s, "why": reason, "msg": detail}``.
    """

    seq: int
    sim_time_s: float
    reason: str
    detail: str = ""

    def __post_init__(self) -> None:
        self._seq()
        self._float("sim_time_s")
        if self.reason not in END_REASONS:
            raise ValueError(f"EndMsg.reason must be one of {END_REASONS}, got {self.reason!r}")
        self._str("detail")

    def encode(self) -> bytes:
        """Payload bytes of this message."""
        return pack_map({
            "v": SCHEMA_VERSION, "k": self.seq, "t": self.sim_time_s,
            "why": self.reason, "msg": self.detail,
        })  # fmt: skip

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None) -> EndMsg:
        """Validate and decode; ``n`` is unused, accepted so that every ``decode``
        has the same signature."""
        d = unpack_map(payload, key, SCHEMA_VERSION)
        return cls._trusted(
            read_seq(d, key),
            read_float(d, key, "t", "sim_time_s"),
            read_str(d, key, "why", "reason", END_REASONS),
            read_str(d, key, "msg", "detail"),
        )


#: Message class of each kind returned by :func:`bus_schema.keys.parse`.
MESSAGE_TYPES: dict[str, type[Message]] = {
    "state": StateMsg,
    "torque": TorqueMsg,
    "diag": DiagMsg,
    "truth": TruthMsg,
    "end": EndMsg,
}

"""The replies to the plant's two queries: an agent's process id and its end-of-run counts.

Each agent answers a query on ``keys.pid(run, robot)`` with a :class:`PidReply` (for
metrics.json's "pid") and one on ``keys.rejects(run, robot)`` with a :class:`RejectsReply`
(the payloads it rejected, per kind, for "agent_bus_rejects", and the CPU its loop took, for
"cpu_us_per_step"). Like every payload from the
bus, a reply is untrusted: ``decode`` checks it as the messages are checked and raises only
:class:`bus_schema.errors.BusSchemaError`; the asker then records "no answer".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import SCHEMA_VERSION, Message
from .codec import pack_map, read_map, unpack_map
from .errors import REJECT_KINDS, BusSchemaError


@dataclass(frozen=True, eq=False, slots=True)
class PidReply(Message):
    """An agent's process id, agent -> plant, answering a query on ``keys.pid(run, robot)``.

    Attributes:
        pid: the agent's process id (> 0).

    Wire map: ``{"v": 1, "pid": pid}``.
    """

    pid: int

    def __post_init__(self) -> None:
        if type(self.pid) is not int or self.pid <= 0:
            raise ValueError(f"PidReply.pid must be an int > 0, got {self.pid!r}")

    def encode(self) -> bytes:
        """Payload bytes of this reply."""
        return pack_map({"v": SCHEMA_VERSION, "pid": self.pid})

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None) -> PidReply:
        """Validate and decode; ``n`` is unused (every ``decode`` has the same signature)."""
        m = unpack_map(payload, key, SCHEMA_VERSION)
        if "pid" not in m:
            raise BusSchemaError(key, "missing_field", "field 'pid' is missing")
        pid = m["pid"]
        if type(pid) is not int or pid <= 0:
            raise BusSchemaError(key, "bad_type", f"'pid' is {pid!r}, expected an int > 0")
        return cls._trusted(pid)


@dataclass(frozen=True, eq=False, slots=True)
class RejectsReply(Message):
    """An agent's end-of-run counts, agent -> plant, on ``keys.rejects(run, robot)``.

    Attributes:
        counts: every kind of :data:`bus_schema.errors.REJECT_KINDS` -> payloads rejected
            (an int >= 0); kinds the sender left out count 0.
        loop_cpu_s: the agent process's CPU (every thread, Zenoh's included) from its first
            state to now [s], or None (not measured yet, or an older agent).
        steps: the states it answered in that time (an int >= 0), or None.

    Wire map: ``{"v": 1, "rejects": {kind: count}, "loop_cpu_s": s, "steps": n}``, the last
    two optional.
    """

    counts: dict[str, int]
    loop_cpu_s: float | None = None
    steps: int | None = None

    def __post_init__(self) -> None:
        counts = dict.fromkeys(REJECT_KINDS, 0)
        for kind, count in self.counts.items():
            if kind not in counts or int(count) < 0:
                raise ValueError(f"RejectsReply: {kind!r} = {count!r} is not a known kind and count")
            counts[kind] = int(count)
        object.__setattr__(self, "counts", counts)
        if self.loop_cpu_s is not None and not (math.isfinite(self.loop_cpu_s) and self.loop_cpu_s >= 0):
            raise ValueError(f"RejectsReply.loop_cpu_s must be a finite float >= 0, got {self.loop_cpu_s!r}")
        if self.steps is not None and (type(self.steps) is not int or self.steps < 0):
            raise ValueError(f"RejectsReply.steps must be an int >= 0, got {self.steps!r}")

    def encode(self) -> bytes:
        """Payload bytes of this reply."""
        m: dict = {"v": SCHEMA_VERSION, "rejects": {k: int(v) for k, v in self.counts.items()}}
        if self.loop_cpu_s is not None:
            m["loop_cpu_s"] = float(self.loop_cpu_s)
        if self.steps is not None:
            m["steps"] = self.steps
        return pack_map(m)

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None) -> RejectsReply:
        """Validate and decode: only known kinds with int counts >= 0 are accepted."""
        m = unpack_map(payload, key, SCHEMA_VERSION)
        counts = dict.fromkeys(REJECT_KINDS, 0)
        for kind, count in read_map(m, key, "rejects", "counts").items():
            if kind not in counts:
                raise BusSchemaError(key, "bad_type", f"'rejects' names an unknown kind {kind!r}")
            if type(count) is not int or count < 0:
                raise BusSchemaError(
                    key, "bad_type", f"'rejects' {kind!r} is {count!r}, expected an int >= 0"
                )
            counts[kind] = count
        cpu = m.get("loop_cpu_s")
        if cpu is not None and (type(cpu) is not float or not math.isfinite(cpu) or cpu < 0):
            raise BusSchemaError(key, "bad_type", f"'loop_cpu_s' is {cpu!r}, expected a finite float >= 0")
        steps = m.get("steps")
        if steps is not None and (type(steps) is not int or steps < 0):
            raise BusSchemaError(key, "bad_type", f"'steps' is {steps!r}, expected an int >= 0")
        return cls._trusted(counts, cpu, steps)

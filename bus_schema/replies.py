"""The replies to the plant's two queries: an agent's process id and its rejection counts.

Each agent answers a query on ``keys.pid(run, robot)`` with a :class:`PidReply` (for
metrics.json's "pid") and one on ``keys.rejects(run, robot)`` with a :class:`RejectsReply`
(the payloads it rejected, per kind, for "agent_bus_rejects"). Like every payload from the
bus, a reply is untrusted: ``decode`` checks it as the messages are checked and raises only
:class:`bus_schema.errors.BusSchemaError`; the asker then records "no answer".
"""

from __future__ import annotations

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
    """An agent's rejection counts, agent -> plant, on ``keys.rejects(run, robot)``.

    Attributes:
        counts: every kind of :data:`bus_schema.errors.REJECT_KINDS` -> payloads rejected
            (an int >= 0); kinds the sender left out count 0.

    Wire map: ``{"v": 1, "rejects": {kind: count}}``.
    """

    counts: dict[str, int]

    def __post_init__(self) -> None:
        counts = dict.fromkeys(REJECT_KINDS, 0)
        for kind, count in self.counts.items():
            if kind not in counts or int(count) < 0:
                raise ValueError(f"RejectsReply: {kind!r} = {count!r} is not a known kind and count")
            counts[kind] = int(count)
        object.__setattr__(self, "counts", counts)

    def encode(self) -> bytes:
        """Payload bytes of this reply."""
        return pack_map({"v": SCHEMA_VERSION, "rejects": {k: int(v) for k, v in self.counts.items()}})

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
        return cls._trusted(counts)

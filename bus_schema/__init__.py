"""The one place where every bus key and message is defined and documented.

Pure schema and codec: no Zenoh here, so plant, agents, dashboard and tests share the
same definitions without a session.

- :mod:`bus_schema.keys`: key expressions under ``coop/<run>/`` and name checks.
- :mod:`bus_schema.messages`: the frozen message dataclasses and their wire maps
  (control loop here, dashboard-bound ones in :mod:`bus_schema.monitoring`, shared
  behaviour in :mod:`bus_schema.base`).
- :mod:`bus_schema.codec`: safe msgpack unpacking and validating field readers.
- :mod:`bus_schema.errors`: :class:`BusSchemaError` and its rejection kinds.
- :mod:`bus_schema.replies`: the replies to the plant's queries (pid, rejection counts).
- :mod:`bus_schema.digest`: what a role runs and its digest, the plant's start-up check.
- :mod:`bus_schema.topology`: who publishes, subscribes to, queries and watches which key.
- :mod:`bus_schema.guard`: :class:`SequenceGuard` and :class:`RejectCounter`.

Receive loop sketch::

    try:
        msg = StateMsg.decode(sample.payload.to_bytes(), key=key, n=n)
        guard.check(msg.seq)
    except BusSchemaError as error:
        rejects.add(error)
    else:
        guard.accept(msg.seq)
        ...
"""

from . import keys, topology
from .codec import MAX_PAYLOAD_BYTES
from .errors import REJECT_KINDS, BusSchemaError, ConfigError, CoopError
from .guard import RejectCounter, SequenceGuard
from .keys import BadNameError, check_name, new_run_id
from .messages import (
    END_REASONS,
    MESSAGE_TYPES,
    SCHEMA_VERSION,
    DiagMsg,
    DigestMsg,
    EndMsg,
    RobotTruth,
    StateMsg,
    TorqueMsg,
    TruthMsg,
)
from .replies import PidReply, RejectsReply

__all__ = [
    "BadNameError",
    "BusSchemaError",
    "ConfigError",
    "CoopError",
    "DiagMsg",
    "DigestMsg",
    "END_REASONS",
    "EndMsg",
    "MAX_PAYLOAD_BYTES",
    "MESSAGE_TYPES",
    "PidReply",
    "REJECT_KINDS",
    "RejectCounter",
    "RejectsReply",
    "RobotTruth",
    "SCHEMA_VERSION",
    "SequenceGuard",
    "StateMsg",
    "TorqueMsg",
    "TruthMsg",
    "check_name",
    "keys",
    "topology",
    "new_run_id",
]

"""The project's exception root, and the one exception a bus payload or key can cause.

:class:`CoopError` and :class:`ConfigError` are the root of every error the project raises on
purpose (re-exported by :mod:`coop.errors`, where the rest of the code imports them). They live
here, in the lowest package, so that the bus's schema depends on nothing of the application
while :class:`BusSchemaError` and :class:`bus_schema.keys.BadNameError` are still caught, like
every other user-caused error, as one sentence by the command line.

Every byte that arrives from Zenoh is untrusted: a peer from an older build, another
experiment sharing the router, or plain corruption. Whatever is wrong, receivers see a
single exception type, :class:`BusSchemaError`, whose ``kind`` says which check failed.
That keeps the receive loop to one ``except`` clause and lets
:class:`bus_schema.guard.RejectCounter` count rejections per kind for ``metrics.json``.
"""

from __future__ import annotations


class CoopError(Exception):
    """Root of every error this project raises on purpose."""


class ConfigError(CoopError):
    """A scenario or command-line value is wrong.

    Attributes:
        field: dotted name of the offending field, e.g. ``robot[0].gains.K_R``.
        value: the value that was found.
        fix: one sentence that tells the user what to write instead.
    """

    def __init__(self, field: str, value: object, fix: str):
        self.field = field
        self.value = value
        self.fix = fix
        super().__init__(f"{field} = {value!r} is invalid: {fix}")


#: Every value :attr:`BusSchemaError.kind` can take, in the order the checks run.
REJECT_KINDS: tuple[str, ...] = (
    "too_large",  # payload over MAX_PAYLOAD_BYTES, checked before unpacking
    "not_msgpack",  # the bytes do not unpack (truncated, invalid, trailing data, ...)
    "not_a_map",  # valid msgpack, but the top level is not a map
    "schema_version",  # "v" missing, or not the SCHEMA_VERSION this build speaks
    "missing_field",  # a required entry of the map is absent
    "bad_type",  # an entry has the wrong msgpack type (or an out-of-set value)
    "shape",  # an array has the wrong length (n, or a fixed size such as 3)
    "dtype",  # an array is not little-endian float64 data
    "non_finite",  # NaN or infinity in an array or a float scalar
    "bad_seq",  # seq negative, not an int, or a bool
    "wrong_key",  # message on a key this role should not receive, or unknown key
    "stale_seq",  # seq older than the last accepted one (SequenceGuard)
    "duplicate_seq",  # seq equal to the last accepted one (SequenceGuard)
    "future_seq",  # seq ahead of what the receiver can expect (SequenceGuard)
)


class BusSchemaError(CoopError):
    """A payload or key from the bus was rejected.

    Attributes:
        key: key expression the payload arrived on (or the key that failed to parse).
        kind: which check failed, one of :data:`REJECT_KINDS`.
        reason: one human sentence saying what was found, e.g.
            ``"'q' has 4 entries, expected n = 3"``.
    """

    def __init__(self, key: str, kind: str, reason: str):
        if kind not in REJECT_KINDS:
            # A typo here would silently create a new metrics column: fail loudly.
            raise ValueError(f"unknown rejection kind {kind!r}, expected one of {REJECT_KINDS}")
        self.key = key
        self.kind = kind
        self.reason = reason
        super().__init__(f"{key}: {reason}")

    def __reduce__(self):
        # Default exception pickling would call __init__ with the message only.
        return (type(self), (self.key, self.kind, self.reason))

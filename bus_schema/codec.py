"""Safe msgpack unpacking and the field readers that every message decoder uses.

Each reader takes the unpacked map, the key the payload arrived on (for the error
message), the wire name of the entry and its Python name, and either returns a clean
value or raises :class:`BusSchemaError`. Nothing else escapes: a decoder built from
these readers can be fed arbitrary bytes.

Arrays travel as msgpack ``bin`` of little-endian float64 (:data:`WIRE_ARRAYS`). The
list-of-floats alternative (:data:`LIST_ARRAYS`) is kept only so that
``benchmarks/bench_codec.py`` can re-measure the choice; see BENCHMARKS.md, section
"Codec: arrays as bytes or lists". Decoders accept the chosen format only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import msgpack
import numpy as np

from .errors import BusSchemaError

#: Largest payload accepted, checked before unpacking [bytes]. A TruthMsg of two
#: 6-joint arms is about 0.5 KiB, so this leaves room while bounding memory.
MAX_PAYLOAD_BYTES = 65536
#: Longest msgpack str (phase, detail, map keys, robot names) [characters].
MAX_STR_LEN = 4096
#: Longest msgpack array; only the list format uses arrays [entries].
MAX_ARRAY_LEN = 1024
#: Most entries in one msgpack map (message fields, robots of a TruthMsg).
MAX_MAP_LEN = 64

_F64_LE = np.dtype("<f8")

# unpackb() of msgpack 1.x has no max_buffer_size (only Unpacker has): the size check
# in unpack_map() plays that role. max_ext_len=0 refuses ext types (timestamps
# included), which no message uses.
_UNPACK_LIMITS = dict(
    raw=False,
    strict_map_key=True,
    max_str_len=MAX_STR_LEN,
    max_bin_len=MAX_PAYLOAD_BYTES,
    max_array_len=MAX_ARRAY_LEN,
    max_map_len=MAX_MAP_LEN,
    max_ext_len=0,
)


def pack_map(fields: dict[str, Any]) -> bytes:
    """Pack a message map; ``bytes`` become msgpack ``bin``, ``str`` become ``str``."""
    return msgpack.packb(fields, use_bin_type=True)


def unpack_map(payload: object, key: str, version: int) -> dict[str, Any]:
    """Unpack an untrusted payload into a map of the expected schema version.

    Args:
        payload: bytes from the bus (``bytes``, ``bytearray`` or ``memoryview``).
        key: key expression it arrived on, for the error message.
        version: the schema version the ``"v"`` entry must equal.

    Raises:
        BusSchemaError: kinds ``bad_type``, ``too_large``, ``not_msgpack``,
            ``not_a_map`` or ``schema_version``.
    """
    if type(payload) is not bytes:
        if not isinstance(payload, (bytes, bytearray, memoryview)):
            kind = type(payload).__name__
            raise BusSchemaError(key, "bad_type", f"payload is {kind}, not bytes")
        size = payload.nbytes if isinstance(payload, memoryview) else len(payload)
        if size > MAX_PAYLOAD_BYTES:
            raise BusSchemaError(key, "too_large", f"payload is {size} bytes, over {MAX_PAYLOAD_BYTES}")
        payload = bytes(payload)
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise BusSchemaError(key, "too_large", f"payload is {len(payload)} bytes, over {MAX_PAYLOAD_BYTES}")
    try:
        obj = msgpack.unpackb(payload, **_UNPACK_LIMITS)
    except Exception as exc:  # msgpack raises many ValueError subclasses, and more
        raise BusSchemaError(key, "not_msgpack", f"payload does not unpack ({exc})") from None
    if type(obj) is not dict:
        kind = type(obj).__name__
        raise BusSchemaError(key, "not_a_map", f"payload is a msgpack {kind}, not a map")
    v = obj.get("v")
    if type(v) is not int or v != version:
        raise BusSchemaError(
            key, "schema_version", f"schema version 'v' is {v!r}, this build speaks {version}"
        )
    return obj


def _get(m: dict, key: str, wire: str, name: str) -> Any:
    try:
        return m[wire]
    except KeyError:
        reason = f"field {wire!r} ({name}) is missing"
        raise BusSchemaError(key, "missing_field", reason) from None


def read_seq(m: dict, key: str, wire: str = "k", name: str = "seq") -> int:
    """Read a step index: an int >= 0 (not a bool)."""
    v = _get(m, key, wire, name)
    if type(v) is not int or v < 0:  # type() is int also rules out True/False
        raise BusSchemaError(key, "bad_seq", f"{wire!r} ({name}) is {v!r}, expected an int >= 0")
    return v


def read_float(m: dict, key: str, wire: str, name: str) -> float:
    """Read a finite float scalar; ints are refused, the encoder always writes floats."""
    v = _get(m, key, wire, name)
    if type(v) is not float:
        raise BusSchemaError(key, "bad_type", f"{wire!r} ({name}) is {type(v).__name__}, expected a float")
    if not math.isfinite(v):
        raise BusSchemaError(key, "non_finite", f"{wire!r} ({name}) is {v!r}")
    return v


def read_str(m: dict, key: str, wire: str, name: str, choices: tuple[str, ...] = ()) -> str:
    """Read a str, optionally one of ``choices``."""
    v = _get(m, key, wire, name)
    if type(v) is not str:
        kind = type(v).__name__
        raise BusSchemaError(key, "bad_type", f"{wire!r} ({name}) is {kind}, expected a str")
    if choices and v not in choices:
        reason = f"{wire!r} ({name}) is {v!r}, expected one of {choices}"
        raise BusSchemaError(key, "bad_type", reason)
    return v


def read_map(m: dict, key: str, wire: str, name: str) -> dict:
    """Read a nested map."""
    v = _get(m, key, wire, name)
    if type(v) is not dict:
        kind = type(v).__name__
        raise BusSchemaError(key, "bad_type", f"{wire!r} ({name}) is {kind}, expected a map")
    return v


def _check_count(key: str, wire: str, name: str, count: int, n: int | None) -> None:
    if n is not None and count != n:
        raise BusSchemaError(key, "shape", f"{wire!r} ({name}) has {count} entries, expected {n}")


def pack_bin(a: np.ndarray) -> bytes:
    """Array -> little-endian float64 bytes (no copy of the dtype if already ``<f8``)."""
    return a.astype(_F64_LE, copy=False).tobytes()


def read_bin(m: dict, key: str, wire: str, name: str, n: int | None) -> np.ndarray:
    """Read a float64 array sent as msgpack ``bin``; returns a read-only array.

    Args:
        n: expected number of entries, or None to accept any length.
    """
    v = _get(m, key, wire, name)
    if type(v) is not bytes:
        raise BusSchemaError(
            key, "bad_type", f"{wire!r} ({name}) is {type(v).__name__}, expected bin of float64"
        )
    if len(v) % 8:
        reason = f"{wire!r} ({name}) is {len(v)} bytes, not float64 data"
        raise BusSchemaError(key, "dtype", reason)
    _check_count(key, wire, name, len(v) // 8, n)
    a = np.frombuffer(v, dtype=_F64_LE)  # read-only view: messages stay immutable
    # tolist() + math.isfinite beats np.isfinite(a).all() for the few joints we have.
    if not all(map(math.isfinite, a.tolist())):
        reason = f"{wire!r} ({name}) contains NaN or infinity"
        raise BusSchemaError(key, "non_finite", reason)
    return a


def pack_list(a: np.ndarray) -> list[float]:
    """Array -> list of Python floats (the alternative format, benchmark only)."""
    return a.tolist()


def read_list(m: dict, key: str, wire: str, name: str, n: int | None) -> np.ndarray:
    """Read a float64 array sent as a msgpack array of floats (benchmark only)."""
    v = _get(m, key, wire, name)
    if type(v) is not list:
        raise BusSchemaError(
            key, "bad_type", f"{wire!r} ({name}) is {type(v).__name__}, expected a list of floats"
        )
    _check_count(key, wire, name, len(v), n)
    for x in v:
        if type(x) is not float:
            kind = type(x).__name__
            raise BusSchemaError(key, "dtype", f"{wire!r} ({name}) contains a {kind}")
        if not math.isfinite(x):
            raise BusSchemaError(key, "non_finite", f"{wire!r} ({name}) contains {x!r}")
    a = np.array(v, dtype=np.float64)
    a.flags.writeable = False
    return a


class ArrayFormat(NamedTuple):
    """How float64 arrays are put on the wire: a packer and a validating reader."""

    name: str
    pack: Callable[[np.ndarray], Any]
    read: Callable[[dict, str, str, str, int | None], np.ndarray]


BIN_ARRAYS = ArrayFormat("bin", pack_bin, read_bin)
LIST_ARRAYS = ArrayFormat("list", pack_list, read_list)

#: The wire format of arrays, chosen by measurement (BENCHMARKS.md).
WIRE_ARRAYS = BIN_ARRAYS

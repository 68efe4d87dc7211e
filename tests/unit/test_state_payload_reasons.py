"""Each rejection of a StateMsg payload (what every agent receives each period) reads whole: the
key it arrived on, its kind and its sentence (the wire name, the field's Python name, what was
found). Through it, the checks that every decoder runs first (codec.unpack_map: type, size,
msgpack, map) and the array and float readers' dtype and non-finite checks. Also the size
limit itself: a payload of exactly MAX_PAYLOAD_BYTES is accepted, whatever buffer holds it.

tests/unit/test_bus_schema_messages.py checks the kinds of these; the mutation run of
2026-12-24 (at 373fd74) showed the sentences and keys unread there (docs/mutation.md).
"""

from __future__ import annotations

import math

import msgpack
import numpy as np
import pytest

from bus_schema import BusSchemaError, StateMsg
from bus_schema.codec import MAX_PAYLOAD_BYTES

KEY = "coop/r1/a465/state"


def le(*values: float) -> bytes:
    return np.array(values, dtype="<f8").tobytes()


def state(**entries) -> bytes:
    m = {"v": 1, "k": 0, "t": 0.0, "q": le(1, 2, 3), **entries}
    return msgpack.packb({k: v for k, v in m.items() if v is not None}, use_bin_type=True)


TOO_LARGE = f"payload is {MAX_PAYLOAD_BYTES + 1} bytes, over {MAX_PAYLOAD_BYTES}"

REJECTED = [
    # codec.unpack_map, before any field
    ("text", {}, "bad_type", "payload is str, not bytes"),
    (b"\x00" * (MAX_PAYLOAD_BYTES + 1), {}, "too_large", TOO_LARGE),
    (bytearray(MAX_PAYLOAD_BYTES + 1), {}, "too_large", TOO_LARGE),
    # a memoryview's size is its bytes, not its items (8 bytes each here)
    (memoryview(np.zeros(MAX_PAYLOAD_BYTES // 8 + 1)), {}, "too_large", "payload is 65544 bytes, over 65536"),
    (msgpack.packb([1]), {}, "not_a_map", "payload is a msgpack list, not a map"),
    (state(v=None), {}, "schema_version", "schema version 'v' is None, this build speaks 1"),
    # StateMsg's entries
    (state(k=None), {}, "missing_field", "field 'k' (seq) is missing"),
    (state(k=True), {}, "bad_seq", "'k' (seq) is True, expected an int >= 0"),
    (state(t=None), {}, "missing_field", "field 't' (sim_time_s) is missing"),
    (state(t=1), {}, "bad_type", "'t' (sim_time_s) is int, expected a float"),
    (state(t=math.inf), {}, "non_finite", "'t' (sim_time_s) is inf"),
    (state(q=None), {}, "missing_field", "field 'q' (q) is missing"),
    (state(), {"n": 4}, "shape", "'q' (q) has 3 entries, expected 4"),
    (state(q=b"\x00" * 23), {}, "dtype", "'q' (q) is 23 bytes, not float64 data"),
    (state(q=le(1, math.nan, 3)), {}, "non_finite", "'q' (q) contains NaN or infinity"),
    (state(f=le(1, 2, 3, 4)), {}, "shape", "'f' (wrist_force_N) has 4 entries, expected 3"),
    (state(f=[1.0, 2.0, 3.0]), {}, "bad_type", "'f' (wrist_force_N) is list, expected bin of float64"),
]


@pytest.mark.parametrize(("payload", "kwargs", "kind", "reason"), REJECTED)
def test_a_rejected_state_names_the_field_and_says_what_was_found(payload, kwargs, kind, reason):
    with pytest.raises(BusSchemaError) as info:
        StateMsg.decode(payload, key=KEY, **kwargs)
    assert (info.value.kind, info.value.key, info.value.reason) == (kind, KEY, reason)


def test_bytes_that_do_not_unpack_say_so_with_msgpacks_reason():
    with pytest.raises(BusSchemaError) as info:
        StateMsg.decode(state()[:-1], key=KEY)  # truncated
    e = info.value
    assert (e.kind, e.key) == ("not_msgpack", KEY)
    assert e.reason.startswith("payload does not unpack (") and len(e.reason) > 27, e.reason


def _state_of_size(size: int) -> bytes:
    """A valid state of exactly ``size`` bytes, padded with an entry decoders ignore."""
    payload = state(pad=b"x" * 1000)
    payload = state(pad=b"x" * (1000 + size - len(payload)))
    assert len(payload) == size
    return payload


@pytest.mark.parametrize("buffer", [bytes, bytearray, memoryview])
def test_a_payload_of_exactly_the_limit_is_accepted(buffer):
    msg = StateMsg.decode(buffer(_state_of_size(MAX_PAYLOAD_BYTES)), key=KEY)
    assert msg.q.tolist() == [1.0, 2.0, 3.0]


def test_a_wrist_force_is_read_only_when_sent():
    assert StateMsg.decode(state(), key=KEY).wrist_force_N is None
    assert StateMsg.decode(state(f=le(1, 2, 3)), key=KEY).wrist_force_N.tolist() == [1.0, 2.0, 3.0]

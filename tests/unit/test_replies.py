"""bus_schema/replies.py (an agent's pid and end-of-run counts) and codec.read_list (the list
wire format of arrays, benchmark only): what each accepts, and each rejection's kind and
sentence, read in full (a payload from the bus is untrusted; its sentence is what a user sees
in the log).

The mutation run of 2026-12-24 found that no test in mutmut's selection decoded these at all
(docs/mutation.md): they ran only inside the agent and plant processes.
"""

from __future__ import annotations

import math

import msgpack
import numpy as np
import pytest

from bus_schema import BusSchemaError
from bus_schema.base import SCHEMA_VERSION
from bus_schema.codec import LIST_ARRAYS, read_list
from bus_schema.errors import REJECT_KINDS
from bus_schema.replies import PidReply, RejectsReply

KEY = "coop/r1/a465/rejects"


def _payload(**fields) -> bytes:
    return msgpack.packb({"v": SCHEMA_VERSION, **fields}, use_bin_type=True)


def _rejected(cls, payload: bytes) -> BusSchemaError:
    with pytest.raises(BusSchemaError) as info:
        cls.decode(payload, key=KEY)
    assert info.value.key == KEY and str(info.value) == f"{KEY}: {info.value.reason}"
    return info.value


def test_a_pid_reply_round_trips_and_its_wire_map_is_the_documented_one():
    reply = PidReply(4242)
    assert msgpack.unpackb(reply.encode()) == {"v": SCHEMA_VERSION, "pid": 4242}
    back = PidReply.decode(reply.encode(), key=KEY)
    assert back.pid == 4242 and type(back.pid) is int and back == reply
    # pid 1 is a process too: an agent that is a container's entry point
    assert PidReply.decode(PidReply(1).encode(), key=KEY).pid == 1


@pytest.mark.parametrize("pid", [0, -1, 1.5, True, "7", None])
def test_a_pid_reply_refuses_what_is_not_a_positive_int(pid):
    with pytest.raises(ValueError) as info:
        PidReply(pid)
    assert str(info.value) == f"PidReply.pid must be an int > 0, got {pid!r}"
    error = _rejected(PidReply, _payload(pid=pid))
    assert (error.kind, error.reason) == ("bad_type", f"'pid' is {pid!r}, expected an int > 0")


def test_a_pid_reply_without_its_pid_or_of_another_version_is_rejected():
    error = _rejected(PidReply, _payload())
    assert (error.kind, error.reason) == ("missing_field", "field 'pid' is missing")
    wrong = msgpack.packb({"v": SCHEMA_VERSION + 1, "pid": 3})
    assert _rejected(PidReply, wrong).kind == "schema_version"


def test_a_rejects_reply_fills_every_kind_and_round_trips():
    reply = RejectsReply({"shape": 2, "bad_type": 1}, loop_cpu_s=1.25, steps=6000)
    assert list(reply.counts) == list(REJECT_KINDS)  # every kind, in the kinds' order
    assert reply.counts["shape"] == 2 and reply.counts["bad_type"] == 1
    assert sum(reply.counts.values()) == 3
    wire = msgpack.unpackb(reply.encode())
    assert wire == {"v": SCHEMA_VERSION, "rejects": reply.counts, "loop_cpu_s": 1.25, "steps": 6000}
    back = RejectsReply.decode(reply.encode(), key=KEY)
    assert back == reply and back.loop_cpu_s == 1.25 and back.steps == 6000
    assert type(back.loop_cpu_s) is float and type(back.steps) is int


def test_a_rejects_reply_without_the_optional_fields_leaves_them_out():
    reply = RejectsReply({})
    assert reply.counts == dict.fromkeys(REJECT_KINDS, 0)
    assert msgpack.unpackb(reply.encode()) == {"v": SCHEMA_VERSION, "rejects": reply.counts}
    back = RejectsReply.decode(_payload(rejects={"shape": 4}), key=KEY)
    assert back.loop_cpu_s is None and back.steps is None
    assert back.counts == {**dict.fromkeys(REJECT_KINDS, 0), "shape": 4}  # the others count 0


def test_a_rejects_reply_counts_as_ints_and_keeps_zero():
    reply = RejectsReply({"shape": 3.0, "dtype": 0}, loop_cpu_s=0.0, steps=0)
    assert type(reply.counts["shape"]) is int and reply.counts["shape"] == 3
    assert reply.loop_cpu_s == 0.0 and reply.steps == 0  # zero is a value, not "absent"
    wire = msgpack.unpackb(reply.encode())
    assert wire["loop_cpu_s"] == 0.0 and wire["steps"] == 0 and type(wire["rejects"]["shape"]) is int
    assert RejectsReply.decode(reply.encode(), key=KEY).steps == 0


@pytest.mark.parametrize(
    ("counts", "cpu", "steps", "message"),
    [
        ({"no_such_kind": 1}, None, None, "RejectsReply: 'no_such_kind' = 1 is not a known kind and count"),
        ({"shape": -1}, None, None, "RejectsReply: 'shape' = -1 is not a known kind and count"),
        ({}, -0.5, None, "RejectsReply.loop_cpu_s must be a finite float >= 0, got -0.5"),
        ({}, math.inf, None, "RejectsReply.loop_cpu_s must be a finite float >= 0, got inf"),
        ({}, math.nan, None, "RejectsReply.loop_cpu_s must be a finite float >= 0, got nan"),
        ({}, None, -1, "RejectsReply.steps must be an int >= 0, got -1"),
        ({}, None, 2.0, "RejectsReply.steps must be an int >= 0, got 2.0"),
    ],
)
def test_a_rejects_reply_refuses_bad_values_at_construction(counts, cpu, steps, message):
    with pytest.raises(ValueError) as info:
        RejectsReply(counts, loop_cpu_s=cpu, steps=steps)
    assert str(info.value) == message


@pytest.mark.parametrize(
    ("fields", "kind", "reason"),
    [
        ({}, "missing_field", "field 'rejects' (counts) is missing"),
        ({"rejects": [1]}, "bad_type", "'rejects' (counts) is list, expected a map"),
        ({"rejects": {"bogus": 1}}, "bad_type", "'rejects' names an unknown kind 'bogus'"),
        ({"rejects": {"shape": -2}}, "bad_type", "'rejects' 'shape' is -2, expected an int >= 0"),
        ({"rejects": {"shape": 1.0}}, "bad_type", "'rejects' 'shape' is 1.0, expected an int >= 0"),
        ({"rejects": {}, "loop_cpu_s": 1}, "bad_type", "'loop_cpu_s' is 1, expected a finite float >= 0"),
        (
            {"rejects": {}, "loop_cpu_s": -1.0},
            "bad_type",
            "'loop_cpu_s' is -1.0, expected a finite float >= 0",
        ),
        (
            {"rejects": {}, "loop_cpu_s": math.inf},
            "bad_type",
            "'loop_cpu_s' is inf, expected a finite float >= 0",
        ),
        ({"rejects": {}, "steps": -3}, "bad_type", "'steps' is -3, expected an int >= 0"),
        ({"rejects": {}, "steps": 3.0}, "bad_type", "'steps' is 3.0, expected an int >= 0"),
    ],
)
def test_a_rejects_reply_from_the_bus_is_checked_field_by_field(fields, kind, reason):
    error = _rejected(RejectsReply, _payload(**fields))
    assert (error.kind, error.reason) == (kind, reason)


def test_a_rejects_reply_of_another_version_or_not_a_map_is_rejected():
    assert (
        _rejected(RejectsReply, msgpack.packb({"v": SCHEMA_VERSION + 1, "rejects": {}})).kind
        == "schema_version"
    )
    assert _rejected(RejectsReply, msgpack.packb([1, 2])).kind == "not_a_map"


# --- codec.read_list: arrays as msgpack lists of floats -----------------------------------


def test_the_list_format_round_trips_read_only_float64():
    a = np.array([0.5, -1.25, 3.0])
    m = msgpack.unpackb(msgpack.packb({"q": LIST_ARRAYS.pack(a)}))
    assert LIST_ARRAYS.name == "list" and LIST_ARRAYS.read is read_list
    out = read_list(m, KEY, "q", "q_rad", 3)
    assert out.dtype == np.float64 and not out.flags.writeable
    np.testing.assert_array_equal(out, a)
    assert read_list(m, KEY, "q", "q_rad", None).shape == (3,)  # any length


@pytest.mark.parametrize(
    ("value", "n", "kind", "reason"),
    [
        (b"\x00" * 8, None, "bad_type", "'q' (q_rad) is bytes, expected a list of floats"),
        ([1.0, 2.0], 3, "shape", "'q' (q_rad) has 2 entries, expected 3"),
        ([1.0, 2], None, "dtype", "'q' (q_rad) contains a int"),
        ([1.0, math.nan], None, "non_finite", "'q' (q_rad) contains nan"),
        ([-math.inf], None, "non_finite", "'q' (q_rad) contains -inf"),
    ],
)
def test_the_list_format_rejects_what_is_not_n_finite_floats(value, n, kind, reason):
    with pytest.raises(BusSchemaError) as info:
        read_list({"q": value}, KEY, "q", "q_rad", n)
    assert (info.value.key, info.value.kind, info.value.reason) == (KEY, kind, reason)


def test_the_list_format_names_a_missing_array():
    with pytest.raises(BusSchemaError) as info:
        read_list({}, KEY, "q", "q_rad", 3)
    assert (info.value.key, info.value.kind) == (KEY, "missing_field")
    assert info.value.reason == "field 'q' (q_rad) is missing"

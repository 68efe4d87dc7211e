"""Messages of bus_schema: round trips, every rejection kind, fuzzing, guard, counter."""

from __future__ import annotations

import logging
import math
import pickle
import subprocess
import sys

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bus_schema import (
    MAX_PAYLOAD_BYTES,
    MESSAGE_TYPES,
    REJECT_KINDS,
    SCHEMA_VERSION,
    BusSchemaError,
    DiagMsg,
    EndMsg,
    RejectCounter,
    RobotTruth,
    SequenceGuard,
    StateMsg,
    TorqueMsg,
    TruthMsg,
    keys,
)
from coop.errors import CoopError

KEY = "coop/run-01/left/q"
FUZZ = settings(derandomize=True, max_examples=300, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
DROP = object()  # marks a map entry to delete in crafted payloads


def f64(*values: float) -> np.ndarray:
    return np.array(values, dtype=np.float64)


def le(*values: float) -> bytes:
    return np.array(values, dtype="<f8").tobytes()


def sample_messages() -> list:
    """One message of each type, with awkward but finite floats."""
    odd = f64(-0.0, 5e-324, 1.7976931348623157e308)  # sign of zero, subnormal, max
    rt = RobotTruth(odd, f64(1, 2, 3), f64(-1, 0.5, 1e-9), f64(0.1, -2, 30), f64(0.4, 0.0, 0.25))
    return [
        StateMsg(0, 0.0, odd),
        StateMsg(2**63, 90.0, f64(0.1, 0.2, 0.3)),
        StateMsg(1, 0.001, f64(0.1, 0.2, 0.3), odd),  # with a wrist force reading
        TorqueMsg(17, f64(1.5, -2.25, 1e-300), 3.2e-5),
        DiagMsg(5, 0.005, *(odd + i for i in range(6)), f64(4.0, -4.0), 1e-4),
        DiagMsg(6, 0.006, *(f64(1.0, 2.0, 3.0) for _ in range(6)), f64(), 0.0),  # m = 0
        TruthMsg(9, 0.009, "hold", {"left": rt, "right": rt}, f64(0.5, 0, 0.1), f64(1, 0, 0, 0)),
        TruthMsg(0, 0.0, "", {}, f64(0, 0, 0), f64(0.5, 0.5, 0.5, 0.5)),
        EndMsg(100, 1.0, "complete"),
        EndMsg(3, 0.003, "fault", "simulation failed at t = 0.0030 s: é ☃"),
        EndMsg(4, 0.004, "stopped", ""),
        TorqueMsg(18, f64(1, 2), 1e-5, f64(3, 4), f64(5, 6), np.arange(6.0).reshape(3, 2), 10),  # a horizon
    ]


@pytest.mark.parametrize("msg", sample_messages(), ids=lambda m: type(m).__name__)
def test_round_trip_is_bit_exact(msg):
    payload = msg.encode()
    assert isinstance(payload, bytes) and len(payload) < MAX_PAYLOAD_BYTES
    back = type(msg).decode(payload, key=KEY)
    assert back == msg
    assert back.encode() == payload  # same bytes again: nothing was lost or reordered
    for name in type(msg).__match_args__:
        value = getattr(back, name)
        if isinstance(value, np.ndarray):
            assert value.dtype == np.float64 and not value.flags.writeable
            assert value.tobytes() == getattr(msg, name).tobytes()


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@FUZZ
@given(n=st.integers(0, 12), data=st.data())
def test_round_trip_of_random_values(n, data):
    vec = lambda k: np.array(data.draw(st.lists(finite, min_size=k, max_size=k)))  # noqa: E731
    seq, t = data.draw(st.integers(0, 2**64 - 1)), data.draw(finite)
    state = StateMsg(seq, t, vec(n))
    assert StateMsg.decode(state.encode(), key=KEY, n=n) == state
    diag = DiagMsg(seq, t, *(vec(n) for _ in range(6)), vec(data.draw(st.integers(0, 6))), t)
    assert DiagMsg.decode(diag.encode(), key=KEY, n=n) == diag


def test_equality_sees_single_bit_differences():
    a = StateMsg(1, 0.5, f64(0.0, 1.0))
    assert a == StateMsg(1, 0.5, [0.0, 1.0])
    assert a != StateMsg(1, 0.5, f64(-0.0, 1.0))
    assert a != StateMsg(1, 0.5, f64(0.0, np.nextafter(1.0, 2.0)))
    assert a != StateMsg(2, 0.5, f64(0.0, 1.0))
    assert a != TorqueMsg(1, f64(0.0, 1.0), 0.5)
    assert a != StateMsg(1, 0.25, f64(0.0, 1.0))  # a float field, not only the arrays
    # a dict field (DiagMsg.named): the same names with other values, or one name more
    named = DiagMsg(1, 0.5, *[None] * 7, 0.0, {"a": f64(1.0)})
    assert named == DiagMsg(1, 0.5, *[None] * 7, 0.0, {"a": f64(1.0)})
    assert named != DiagMsg(1, 0.5, *[None] * 7, 0.0, {"a": f64(2.0)})
    assert named != DiagMsg(1, 0.5, *[None] * 7, 0.0, {"a": f64(1.0), "b": f64(1.0)})


def test_wire_map_is_documented():
    """The map in the docstrings is the map on the wire."""
    assert SCHEMA_VERSION == 1
    state = msgpack.unpackb(StateMsg(3, 0.5, f64(1, 2)).encode())
    assert state == {"v": 1, "k": 3, "t": 0.5, "q": le(1, 2)}
    sensed = msgpack.unpackb(StateMsg(3, 0.5, f64(1, 2), f64(4, 5, 6)).encode())
    assert sensed == {"v": 1, "k": 3, "t": 0.5, "q": le(1, 2), "f": le(4, 5, 6)}
    torque = msgpack.unpackb(TorqueMsg(3, f64(1, 2), 1e-5).encode())
    assert torque == {"v": 1, "k": 3, "tau": le(1, 2), "c": 1e-5}
    diag = msgpack.unpackb(sample_messages()[4].encode())
    assert list(diag) == ["v", "k", "t", "q_h", "qdot_h", "z", "s", "r", "q_d", "lam_d", "c"]
    truth = msgpack.unpackb(sample_messages()[6].encode())
    assert list(truth) == ["v", "k", "t", "ph", "rob", "obj_p", "obj_q"]
    assert list(truth["rob"]["left"]) == ["q", "qdot", "tau", "f", "tip"]
    end = msgpack.unpackb(EndMsg(1, 2.0, "fault", "x").encode())
    assert end == {"v": 1, "k": 1, "t": 2.0, "why": "fault", "msg": "x"}
    for cls in MESSAGE_TYPES.values():
        assert "Wire map" in cls.__doc__


def test_a_trusted_build_takes_one_value_per_field_exactly():
    """Message._trusted skips __post_init__ for what decode checked; a decoder that hands it
    too few or too many values fails there, instead of making a message with a field unset."""
    assert StateMsg._trusted(1, 0.5, f64(1), None) == StateMsg(1, 0.5, f64(1))
    with pytest.raises(ValueError):
        StateMsg._trusted(1, 0.5, f64(1))
    with pytest.raises(ValueError):
        StateMsg._trusted(1, 0.5, f64(1), None, None)


def test_message_types_match_key_kinds():
    run = "r"
    assert MESSAGE_TYPES[keys.parse(run, keys.state(run, "a"))[0]] is StateMsg
    assert MESSAGE_TYPES[keys.parse(run, keys.torque(run, "a"))[0]] is TorqueMsg
    assert MESSAGE_TYPES[keys.parse(run, keys.diag(run, "a"))[0]] is DiagMsg
    assert MESSAGE_TYPES[keys.parse(run, keys.truth(run))[0]] is TruthMsg
    assert MESSAGE_TYPES[keys.parse(run, keys.end(run))[0]] is EndMsg


def test_constructors_catch_sender_bugs():
    with pytest.raises(ValueError):
        StateMsg(-1, 0.0, f64(1))
    with pytest.raises(ValueError):
        StateMsg(True, 0.0, f64(1))
    with pytest.raises(ValueError):
        StateMsg(0, 0.0, np.zeros((2, 2)))
    with pytest.raises(ValueError):
        StateMsg(0, 0.0, f64(1), f64(1, 2))  # a wrist force has 3 components
    with pytest.raises(ValueError):
        DiagMsg(0, 0.0, f64(1, 2), *(f64(1) for _ in range(5)), f64(), 0.0)
    with pytest.raises(ValueError):
        RobotTruth(f64(1), f64(1), f64(1), f64(1, 2), f64(1, 2, 3))
    with pytest.raises(ValueError):
        TruthMsg(0, 0.0, "p", {}, f64(0, 0, 0), f64(1, 0, 0))
    with pytest.raises(ValueError):
        EndMsg(0, 0.0, "done")
    with pytest.raises(ValueError):
        EndMsg(0, 0.0, "complete", None)
    # numpy scalars and lists are normalised to plain int/float and float64 arrays
    msg = StateMsg(np.int64(4), np.float32(0.5), [1, 2])
    assert type(msg.seq) is int and type(msg.sim_time_s) is float and msg.q.dtype == np.float64
    assert StateMsg.decode(msg.encode(), key=KEY) == msg


# --- crafted payloads, one or more per rejection kind --------------------------------

STATE = {"v": 1, "k": 7, "t": 0.5, "q": le(0.1, 0.2, 0.3)}


def state_payload(**changes) -> bytes:
    fields = {**STATE, **changes}
    return msgpack.packb({k: v for k, v in fields.items() if v is not DROP})


def truth_payload(**robot_changes) -> bytes:
    fields = msgpack.unpackb(sample_messages()[6].encode())
    fields["rob"]["left"].update(robot_changes)
    return msgpack.packb(fields)


CRAFTED = [
    ("too_large", StateMsg, b"\x00" * (MAX_PAYLOAD_BYTES + 1), {}),
    ("too_large", StateMsg, bytearray(MAX_PAYLOAD_BYTES + 1), {}),
    ("too_large", StateMsg, state_payload(pad=b"x" * MAX_PAYLOAD_BYTES), {}),
    ("not_msgpack", StateMsg, b"", {}),
    ("not_msgpack", StateMsg, b"\xc1", {}),
    ("not_msgpack", StateMsg, state_payload()[:-1], {}),  # truncated
    ("not_msgpack", StateMsg, state_payload() + b"\x00", {}),  # trailing byte
    ("not_msgpack", StateMsg, b"\x91" * 5000 + b"\xc0", {}),  # nested too deep
    ("not_msgpack", StateMsg, msgpack.packb(msgpack.ExtType(1, b"x")), {}),
    ("not_msgpack", StateMsg, msgpack.packb({1: 2}), {}),  # non-str map key
    ("not_msgpack", StateMsg, b"\xa2\xff\xfe", {}),  # invalid UTF-8
    ("not_a_map", StateMsg, msgpack.packb([1, 0.5, b""]), {}),
    ("not_a_map", StateMsg, msgpack.packb(None), {}),
    ("schema_version", StateMsg, state_payload(v=DROP), {}),
    ("schema_version", StateMsg, state_payload(v=2), {}),
    ("schema_version", StateMsg, state_payload(v=True), {}),
    ("schema_version", StateMsg, state_payload(v=1.0), {}),
    ("missing_field", StateMsg, state_payload(q=DROP), {}),
    ("missing_field", StateMsg, state_payload(t=DROP), {}),
    ("missing_field", StateMsg, state_payload(k=DROP), {}),
    ("missing_field", TruthMsg, truth_payload(), {"robots": {"left", "right", "extra"}}),
    ("bad_type", StateMsg, "not bytes", {}),
    ("bad_type", StateMsg, state_payload(t=1), {}),  # an int, not a float
    ("bad_type", StateMsg, state_payload(q=[0.1, 0.2, 0.3]), {"n": 3}),  # list format
    ("bad_type", StateMsg, state_payload(q="abc"), {}),
    ("bad_type", EndMsg, msgpack.packb({"v": 1, "k": 0, "t": 0.0, "why": "done", "msg": ""}), {}),
    ("bad_type", EndMsg, msgpack.packb({"v": 1, "k": 0, "t": 0.0, "why": "fault", "msg": 3}), {}),
    ("shape", StateMsg, state_payload(), {"n": 4}),
    ("shape", StateMsg, state_payload(q=b""), {"n": 3}),
    ("shape", StateMsg, state_payload(f=le(1, 2)), {"n": 3}),  # wrist_force_N needs 3
    ("bad_type", StateMsg, state_payload(f=[1.0, 2.0, 3.0]), {}),
    ("non_finite", StateMsg, state_payload(f=le(0, math.nan, 0)), {}),
    ("shape", TruthMsg, truth_payload(f=le(1, 2)), {}),  # force_world needs 3
    ("shape", TruthMsg, truth_payload(qdot=le(1, 2)), {}),  # qdot shorter than q
    ("shape", TruthMsg, truth_payload(), {"robots": {"left"}}),
    ("dtype", StateMsg, state_payload(q=b"\x00" * 23), {}),
    ("dtype", TorqueMsg, msgpack.packb({"v": 1, "k": 0, "tau": b"\x00" * 9, "c": 0.0}), {}),
    (
        "shape",
        TorqueMsg,
        msgpack.packb({"v": 1, "k": 0, "tau": le(1, 2), "c": 0.0, "ah": le(1, 2, 3), "as": 1}),
        {},
    ),
    (
        "shape",
        TorqueMsg,
        msgpack.packb({"v": 1, "k": 0, "tau": le(1), "c": 0.0, "ah": le(*range(65)), "as": 1}),
        {},
    ),
    (
        "bad_type",
        TorqueMsg,
        msgpack.packb({"v": 1, "k": 0, "tau": le(1), "c": 0.0, "ah": le(1), "as": 0}),
        {},
    ),
    ("bad_type", TorqueMsg, msgpack.packb({"v": 1, "k": 0, "tau": le(1), "c": 0.0, "ah": le(1)}), {}),
    (
        "non_finite",
        TorqueMsg,
        msgpack.packb({"v": 1, "k": 0, "tau": le(1), "c": 0.0, "ah": le(math.nan), "as": 1}),
        {},
    ),
    ("non_finite", StateMsg, state_payload(q=le(0.1, math.nan, 0.3)), {}),
    ("non_finite", StateMsg, state_payload(q=le(-math.inf)), {}),
    ("non_finite", StateMsg, state_payload(t=math.inf), {}),
    ("non_finite", TruthMsg, truth_payload(tip=le(0, 0, math.nan)), {}),
    ("bad_seq", StateMsg, state_payload(k=-1), {}),
    ("bad_seq", StateMsg, state_payload(k=True), {}),
    ("bad_seq", StateMsg, state_payload(k=7.0), {}),
    ("bad_seq", StateMsg, state_payload(k="7"), {}),
]


@pytest.mark.parametrize("kind, cls, payload, kwargs", CRAFTED, ids=[c[0] for c in CRAFTED])
def test_crafted_payload_is_rejected_with_its_kind(kind, cls, payload, kwargs):
    with pytest.raises(BusSchemaError) as info:
        cls.decode(payload, key=KEY, **kwargs)
    error = info.value
    assert (error.kind, error.key) == (kind, KEY)
    assert str(error) == f"{KEY}: {error.reason}"


def test_valid_crafted_payload_is_accepted():
    """The crafted payloads above differ from a good one only where intended."""
    assert StateMsg.decode(state_payload(), key=KEY, n=3) == StateMsg(7, 0.5, f64(0.1, 0.2, 0.3))
    assert StateMsg.decode(memoryview(state_payload()), key=KEY).seq == 7
    assert StateMsg.decode(state_payload(), key=KEY).wrist_force_N is None
    sensed = StateMsg.decode(state_payload(f=le(1, -2, 3)), key=KEY, n=3).wrist_force_N
    assert sensed is not None and sensed.tolist() == [1, -2, 3] and not sensed.flags.writeable
    assert StateMsg.decode(state_payload(extra="ignored"), key=KEY).seq == 7
    TruthMsg.decode(truth_payload(), key=KEY, n=3, robots=["left", "right"])


def test_other_kinds_come_from_keys_and_guard():
    wrong = pytest.raises(BusSchemaError)
    with wrong as info:
        keys.parse("run-01", "coop/run-02/left/q")
    kinds = {info.value.kind}
    guard = SequenceGuard(KEY)
    guard.accept(5)
    for seq, expected in ((4, None), (5, None), (7, 6)):
        with pytest.raises(BusSchemaError) as info:
            guard.check(seq, expected)
        kinds.add(info.value.kind)
    crafted = {kind for kind, *_ in CRAFTED}
    assert kinds == {"wrong_key", "stale_seq", "duplicate_seq", "future_seq"}
    assert crafted | kinds == set(REJECT_KINDS)  # every kind is exercised


def test_error_type():
    error = BusSchemaError(KEY, "shape", "'q' (q) has 4 entries, expected 3")
    assert isinstance(error, CoopError)
    assert str(error) == f"{KEY}: 'q' (q) has 4 entries, expected 3"
    copy = pickle.loads(pickle.dumps(error))  # errors cross process boundaries in tests
    assert (copy.key, copy.kind, copy.reason) == (error.key, error.kind, error.reason)
    with pytest.raises(ValueError):
        BusSchemaError(KEY, "typo", "x")


# --- fuzzing: hostile input only ever raises BusSchemaError --------------------------

DECODERS = [
    lambda p: StateMsg.decode(p, key=KEY, n=3),
    lambda p: StateMsg.decode(p, key=KEY),
    lambda p: TorqueMsg.decode(p, key=KEY, n=3),
    lambda p: DiagMsg.decode(p, key=KEY, n=3, m=2),
    lambda p: DiagMsg.decode(p, key=KEY),
    lambda p: TruthMsg.decode(p, key=KEY, n=3, robots=("left", "right")),
    lambda p: TruthMsg.decode(p, key=KEY),
    lambda p: EndMsg.decode(p, key=KEY),
]


def decode_all(payload) -> None:
    for decode in DECODERS:
        try:
            decode(payload)
        except BusSchemaError as error:
            assert error.kind in REJECT_KINDS


@FUZZ
@given(st.binary(max_size=512))
def test_fuzz_arbitrary_bytes(payload):
    decode_all(payload)


scalars = (
    st.none() | st.booleans() | st.floats() | st.binary(max_size=40) | st.text(max_size=10)
    | st.integers(-(2**63), 2**64 - 1)
    | st.sampled_from([1, 0, -1, 3, "left", "complete", "v", "k", b"\x00" * 24])
    | st.lists(st.floats(), max_size=4).map(lambda v: np.array(v, "<f8").tobytes())
)  # fmt: skip
field_names = st.text(max_size=6) | st.sampled_from(list(STATE) + ["rob", "why", "c", "q_h"])
objects = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(field_names, inner, max_size=6),
    max_leaves=30,
)


@FUZZ
@given(objects)
def test_fuzz_arbitrary_msgpack_objects(obj):
    decode_all(msgpack.packb(obj))


@FUZZ
@given(data=st.data(), index=st.integers(0, len(sample_messages()) - 1))
def test_fuzz_valid_maps_with_one_entry_replaced(data, index):
    """Reach the field readers: everything right but one entry (or one robot entry)."""
    fields = msgpack.unpackb(sample_messages()[index].encode())
    target = fields
    if "rob" in fields and fields["rob"] and data.draw(st.booleans()):
        target = fields["rob"]["left"]
    name = data.draw(st.sampled_from(sorted(target) + ["rob"]))
    target[name] = data.draw(objects)
    decode_all(msgpack.packb(fields))


@FUZZ
@given(st.binary(min_size=1, max_size=300), st.integers(0, 299))
def test_fuzz_corrupted_valid_payloads(noise, at):
    payload = bytearray(sample_messages()[6].encode())
    at %= len(payload)
    payload[at : at + len(noise)] = noise
    decode_all(bytes(payload))


def test_package_does_not_import_zenoh():
    code = "import sys, bus_schema; assert 'zenoh' not in sys.modules, 'zenoh imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


# --- SequenceGuard --------------------------------------------------------------------


def check_kind(guard: SequenceGuard, seq: int, expected=None):
    try:
        guard.check(seq, expected)
    except BusSchemaError as error:
        assert error.key == guard.key
        return error.kind
    return None


def test_sequence_guard():
    guard = SequenceGuard(KEY, max_gap=10)
    assert guard.last is None
    assert check_kind(guard, 1000) is None  # the first message may start anywhere
    assert check_kind(guard, 4, expected=3) == "future_seq"
    guard.accept(0)
    assert check_kind(guard, 0) == "duplicate_seq"
    assert check_kind(guard, 1) is None
    assert check_kind(guard, 10) is None
    assert check_kind(guard, 11) == "future_seq"
    assert check_kind(guard, 2, expected=1) == "future_seq"
    assert check_kind(guard, 1, expected=1) is None
    guard.accept(5)
    assert guard.last == 5
    assert check_kind(guard, 4) == "stale_seq"
    assert check_kind(guard, 0, expected=9) == "stale_seq"
    assert check_kind(guard, 5) == "duplicate_seq"
    assert check_kind(guard, 6, expected=6) is None
    assert check_kind(SequenceGuard(KEY), 1000) is None  # a first message may start anywhere
    default = SequenceGuard(KEY)  # default max_gap is 1000 steps (a second at 1 kHz)
    default.accept(0)
    assert check_kind(default, 1000) is None
    assert check_kind(default, 1001) == "future_seq"


def _reason(guard: SequenceGuard, seq: int, expected=None) -> str:
    with pytest.raises(BusSchemaError) as caught:
        guard.check(seq, expected)
    assert caught.value.key == KEY
    return caught.value.reason


def test_sequence_guard_says_which_seqs_in_its_reasons():
    """Each rejection names the key and the numbers, as the log line a user reads."""
    guard = SequenceGuard(KEY, max_gap=10)
    assert guard.key == KEY
    assert _reason(guard, 4, expected=3) == "seq 4 is ahead of expected 3"
    guard.accept(5)
    assert _reason(guard, 4) == "seq 4 is older than last accepted 5"
    assert _reason(guard, 5) == "seq 5 was already accepted"
    assert _reason(guard, 16) == "seq 16 jumps more than 10 past 5"


# --- RejectCounter --------------------------------------------------------------------


def test_reject_counter_counts_and_logs_once_per_kind(caplog):
    counter = RejectCounter()
    assert counter.as_dict() == dict.fromkeys(REJECT_KINDS, 0)
    caplog.set_level(logging.WARNING, logger="bus_schema")
    for i in range(5):
        counter.add(BusSchemaError(KEY, "shape", f"bad shape {i}"))
    for _ in range(3):
        counter.add(BusSchemaError(KEY, "non_finite", "NaN"))
    counts = counter.as_dict()
    assert counts["shape"] == 5 and counts["non_finite"] == 3 and counter.total == 8
    assert sum(counts.values()) == 8 and list(counts) == list(REJECT_KINDS)
    records = [r for r in caplog.records if r.name == "bus_schema"]
    assert len(records) == 2
    assert records[0].getMessage() == (
        f"rejected a message (shape): {KEY}: bad shape 0; further 'shape' rejections are counted, not logged"
    )
    assert records[1].getMessage() == (
        f"rejected a message (non_finite): {KEY}: NaN; "
        "further 'non_finite' rejections are counted, not logged"
    )
    assert all(r.levelno == logging.WARNING for r in records)
    counter.as_dict()["shape"] = 0  # a copy: callers cannot reset the counts
    assert counter.as_dict()["shape"] == 5


def test_reject_counter_uses_given_logger(caplog):
    counter = RejectCounter(logging.getLogger("agent.left"))
    caplog.set_level(logging.WARNING)
    counter.add(BusSchemaError(KEY, "bad_seq", "x"))
    counter.add(BusSchemaError(KEY, "bad_seq", "y"))
    assert [r.name for r in caplog.records] == ["agent.left"]


def test_a_rejection_of_an_unknown_kind_is_a_programming_error_naming_the_kinds():
    """A typo in a kind would make a new metrics column: BusSchemaError refuses it loudly."""
    from bus_schema import BusSchemaError

    with pytest.raises(ValueError) as info:
        BusSchemaError("coop/r1/a465/state", "too_big", "whatever")
    assert str(info.value) == f"unknown rejection kind 'too_big', expected one of {REJECT_KINDS}"

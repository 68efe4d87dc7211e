"""Each rejection of a bus payload says what was wrong: its kind (what the counters of
metrics.json see) AND its whole sentence (what a user reads in the log: the wire name, the
field's Python name, what was found and what is expected), for DigestMsg, DiagMsg's named
values, TruthMsg, TorqueMsg (its entries and its horizon) and the str and map readers of
codec. Also the limits themselves: a payload exactly at each one is accepted.

The mutation run of 2026-12-24 found these sentences unread: tests/unit/test_bus_schema_messages.py
checks the kinds only, so a field named None or a reason dropped went unseen
(docs/mutation.md).
"""

from __future__ import annotations

import msgpack
import numpy as np
import pytest

from bus_schema import BusSchemaError, DiagMsg, DigestMsg, EndMsg, RobotTruth, TorqueMsg, TruthMsg
from bus_schema.codec import MAX_ARRAY_LEN, MAX_STR_LEN
from bus_schema.messages import MAX_AHEAD_SAMPLES, MAX_AHEAD_STRIDE
from bus_schema.monitoring import MAX_NAMED, MAX_NAMED_LEN

KEY = "coop/r1/a465/any"


def le(*values: float) -> bytes:
    return np.array(values, dtype="<f8").tobytes()


def _pack(m: dict) -> bytes:
    return msgpack.packb({k: v for k, v in m.items() if v is not None}, use_bin_type=True)


def digest(**entries) -> bytes:
    return _pack({"v": 1, "n": "short", "f": ["a", "b"], "x": ["1", "2"], **entries})


def diag(**entries) -> bytes:
    return _pack({"v": 1, "k": 0, "t": 0.0, "c": 0.0, **entries})


def _truth_map() -> dict:
    rt = RobotTruth(np.ones(3), np.ones(3), np.ones(3), np.ones(3), np.ones(3))
    msg = TruthMsg(1, 0.1, "hold", {"a": rt}, np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
    return msgpack.unpackb(msg.encode())


def truth(rob: object = ..., **entries) -> bytes:
    m = {**_truth_map(), **entries}
    if rob is not ...:
        m["rob"] = rob
    return _pack(m)


def robot(**changes) -> bytes:
    m = _truth_map()
    m["rob"]["a"].update(changes)
    return _pack(m)


def torque(**entries) -> bytes:
    return _pack({"v": 1, "k": 0, "tau": le(1, 2), "c": 0.0, **entries})


def end(**entries) -> bytes:
    return _pack({"v": 1, "k": 0, "t": 0.0, "why": "complete", "msg": "", **entries})


REJECTED = [
    # DigestMsg (bus_schema/digest.py)
    (DigestMsg, digest(f=None), {}, "missing_field", "field 'f' (field names) is missing"),
    (DigestMsg, digest(x=None), {}, "missing_field", "field 'x' (field values) is missing"),
    (DigestMsg, digest(n=None), {}, "missing_field", "field 'n' (scenario) is missing"),
    (DigestMsg, digest(f="a"), {}, "bad_type", "'f' (field names) is not a list of str"),
    (DigestMsg, digest(x=["1", 2]), {}, "bad_type", "'x' (field values) is not a list of str"),
    (DigestMsg, digest(n=3), {}, "bad_type", "'n' (scenario) is int, expected a str"),
    (DigestMsg, digest(x=["1"]), {}, "shape", "'f' has 2 names and 'x' 1 values"),
    (DigestMsg, digest(f=["a", "a"]), {}, "bad_type", "'f' (field names) has an empty or a repeated name"),
    (DigestMsg, digest(f=["", "b"]), {}, "bad_type", "'f' (field names) has an empty or a repeated name"),
    # DiagMsg's own entries (bus_schema/monitoring.py, DiagMsg._decode): each names its field
    (DiagMsg, diag(v=2), {}, "schema_version", "schema version 'v' is 2, this build speaks 1"),
    (DiagMsg, diag(k=-1), {}, "bad_seq", "'k' (seq) is -1, expected an int >= 0"),
    (DiagMsg, diag(t=1), {}, "bad_type", "'t' (sim_time_s) is int, expected a float"),
    (DiagMsg, diag(c=1), {}, "bad_type", "'c' (compute_s) is int, expected a float"),
    (DiagMsg, diag(q_h=le(1, 2)), {"n": 3}, "shape", "'q_h' (q_hat) has 2 entries, expected 3"),
    (DiagMsg, diag(q_h=le(1, 2, 3), q_d=le(1, 2)), {}, "shape", "'q_d' (q_d) has 2 entries, expected 3"),
    (DiagMsg, diag(lam_d=le(1, 2)), {"m": 1}, "shape", "'lam_d' (lambda_d) has 2 entries, expected 1"),
    # DiagMsg's named values (bus_schema/monitoring.py, _read_named)
    (DiagMsg, diag(x=[1.0]), {}, "bad_type", "'x' (named) is list, expected a map"),
    (
        DiagMsg,
        diag(x={f"n{i}": le(1) for i in range(MAX_NAMED + 1)}),
        {},
        "shape",
        "'x' (named) has 17 names, more than 16",
    ),
    (DiagMsg, diag(x={"bad name": le(1)}), {}, "bad_type", "'x' (named) has the invalid name 'bad name'"),
    (DiagMsg, diag(x={"q_hat": le(1)}), {}, "bad_type", "'x' (named) has the invalid name 'q_hat'"),
    (DiagMsg, diag(x={"a": [1.0]}), {}, "bad_type", "'a' (named['a']) is list, expected bin of float64"),
    (DiagMsg, diag(x={"a": b""}), {}, "shape", "'x' (named) 'a' has 0 values, expected 1 .. 64"),
    (
        DiagMsg,
        diag(x={"a": le(*range(MAX_NAMED_LEN + 1))}),
        {},
        "shape",
        "'x' (named) 'a' has 65 values, expected 1 .. 64",
    ),
    # TruthMsg and its robots (RobotTruth._from_map)
    (TruthMsg, truth(), {"n": 4}, "shape", "'q' (robots['a'].q) has 3 entries, expected 4"),
    (TruthMsg, robot(qdot=le(1, 2)), {}, "shape", "'qdot' (robots['a'].qdot) has 2 entries, expected 3"),
    (TruthMsg, robot(tau=le(1, 2)), {}, "shape", "'tau' (robots['a'].tau) has 2 entries, expected 3"),
    (
        TruthMsg,
        robot(f=le(1, 2, 3, 4)),
        {},
        "shape",
        "'f' (robots['a'].force_world) has 4 entries, expected 3",
    ),
    (
        TruthMsg,
        robot(tip=le(1, 2, 3, 4)),
        {},
        "shape",
        "'tip' (robots['a'].tip_pos) has 4 entries, expected 3",
    ),
    (TruthMsg, truth(rob=None), {}, "missing_field", "field 'rob' (robots) is missing"),
    (TruthMsg, truth(rob=[1]), {}, "bad_type", "'rob' (robots) is list, expected a map"),
    (TruthMsg, truth(ph=None), {}, "missing_field", "field 'ph' (phase) is missing"),
    (TruthMsg, truth(ph=3), {}, "bad_type", "'ph' (phase) is int, expected a str"),
    (TruthMsg, truth(v=2), {}, "schema_version", "schema version 'v' is 2, this build speaks 1"),
    (TruthMsg, truth(k=-1), {}, "bad_seq", "'k' (seq) is -1, expected an int >= 0"),
    (TruthMsg, truth(t=1), {}, "bad_type", "'t' (sim_time_s) is int, expected a float"),
    (TruthMsg, truth(), {"robots": {"a", "b"}}, "missing_field", "robots ['b'] are missing"),
    (TruthMsg, truth(), {"robots": set()}, "shape", "unexpected robots 'a'"),
    # msgpack's strict_map_key lets a bin key through: str and bytes never meet in a sort
    (
        TruthMsg,
        truth(rob={"a": {}, b"x": {}, "c": {}}),
        {"robots": {"a"}},
        "shape",
        "unexpected robots 'c', b'x'",
    ),
    (TruthMsg, truth(rob={"bad name": {}}), {}, "bad_type", "robot name 'bad name' is invalid"),
    (TruthMsg, truth(rob={"a": [1]}), {}, "bad_type", "robots['a'] is list, expected a map"),
    (TruthMsg, truth(obj_p=None), {}, "missing_field", "field 'obj_p' (object_pos) is missing"),
    (TruthMsg, truth(obj_p=le(1, 2, 3, 4)), {}, "shape", "'obj_p' (object_pos) has 4 entries, expected 3"),
    (TruthMsg, truth(obj_q=le(1, 2, 3)), {}, "shape", "'obj_q' (object_quat) has 3 entries, expected 4"),
    # TorqueMsg's own entries (bus_schema/messages.py, TorqueMsg.decode)
    (TorqueMsg, torque(v=2), {}, "schema_version", "schema version 'v' is 2, this build speaks 1"),
    (TorqueMsg, torque(k=-1), {}, "bad_seq", "'k' (seq) is -1, expected an int >= 0"),
    (TorqueMsg, torque(tau=None), {}, "missing_field", "field 'tau' (tau) is missing"),
    (TorqueMsg, torque(), {"n": 3}, "shape", "'tau' (tau) has 2 entries, expected 3"),
    (TorqueMsg, torque(c=1), {}, "bad_type", "'c' (compute_s) is int, expected a float"),
    (TorqueMsg, torque(qh=le(1, 2, 3)), {}, "shape", "'qh' (qdot_hat) has 3 entries, expected 2"),
    (TorqueMsg, torque(qd=le(1, 2, 3)), {}, "shape", "'qd' (q_d) has 3 entries, expected 2"),
    # TorqueMsg's horizon (bus_schema/messages.py, _read_ahead)
    (
        TorqueMsg,
        torque(ah=le(1, 2, 3), **{"as": 1}),
        {},
        "shape",
        "'ah' (ahead) has 3 entries, expected H x 2, 1 <= H <= 64",
    ),
    (
        TorqueMsg,
        torque(ah=le(*range(2 * MAX_AHEAD_SAMPLES + 2)), **{"as": 1}),
        {},
        "shape",
        "'ah' (ahead) has 130 entries, expected H x 2, 1 <= H <= 64",
    ),
    (
        TorqueMsg,
        torque(ah=[1.0, 2.0], **{"as": 1}),
        {},
        "bad_type",
        "'ah' (ahead) is list, expected bin of float64",
    ),
    (
        TorqueMsg,
        torque(ah=le(1, 2), **{"as": 0}),
        {},
        "bad_type",
        "'as' (ahead_stride) is 0, expected an int 1 .. 100",
    ),
    (
        TorqueMsg,
        torque(ah=le(1, 2), **{"as": 101}),
        {},
        "bad_type",
        "'as' (ahead_stride) is 101, expected an int 1 .. 100",
    ),
    (TorqueMsg, torque(ah=le(1, 2)), {}, "bad_type", "'as' (ahead_stride) is None, expected an int 1 .. 100"),
    # codec.read_str, through EndMsg
    (
        EndMsg,
        end(why="done"),
        {},
        "bad_type",
        "'why' (reason) is 'done', expected one of ('complete', 'fault', 'stopped', 'refused')",
    ),
    (EndMsg, end(why=None), {}, "missing_field", "field 'why' (reason) is missing"),
    (EndMsg, end(msg=3), {}, "bad_type", "'msg' (detail) is int, expected a str"),
    (EndMsg, end(msg=None), {}, "missing_field", "field 'msg' (detail) is missing"),
    (EndMsg, end(v=2), {}, "schema_version", "schema version 'v' is 2, this build speaks 1"),
    (EndMsg, end(k=-1), {}, "bad_seq", "'k' (seq) is -1, expected an int >= 0"),
    (EndMsg, end(t=None), {}, "missing_field", "field 't' (sim_time_s) is missing"),
    (EndMsg, end(t=1), {}, "bad_type", "'t' (sim_time_s) is int, expected a float"),
]


@pytest.mark.parametrize(("cls", "payload", "kwargs", "kind", "reason"), REJECTED)
def test_a_rejection_names_the_field_and_says_what_was_found(cls, payload, kwargs, kind, reason):
    with pytest.raises(BusSchemaError) as info:
        cls.decode(payload, key=KEY, **kwargs)
    error = info.value
    assert (error.kind, error.key, error.reason) == (kind, KEY, reason)
    assert str(error) == f"{KEY}: {reason}"


def test_a_payload_at_each_limit_is_accepted():
    """The limits are inclusive: 16 names, 64 values, 64 rows, strides 1 and 100."""
    named = {f"n{i}": le(float(i)) for i in range(MAX_NAMED)}
    assert len(DiagMsg.decode(diag(x=named), key=KEY).named) == MAX_NAMED
    longest = DiagMsg.decode(diag(x={"a": le(*range(MAX_NAMED_LEN))}), key=KEY).named["a"]
    assert longest.tolist() == list(range(MAX_NAMED_LEN))
    for stride in (1, MAX_AHEAD_STRIDE):
        msg = TorqueMsg.decode(torque(ah=le(*range(2 * MAX_AHEAD_SAMPLES)), **{"as": stride}), key=KEY)
        assert msg.ahead.shape == (MAX_AHEAD_SAMPLES, 2) and msg.ahead_stride == stride
        assert msg.ahead[-1].tolist() == [126.0, 127.0]  # rows of n, in wire order


def test_a_truth_is_decoded_with_every_robots_arrays():
    msg = TruthMsg.decode(robot(tau=le(4, 5, 6), tip=le(7, 8, 9)), key=KEY, n=3)
    a = msg.robots["a"]
    assert a.tau.tolist() == [4, 5, 6] and a.tip_pos.tolist() == [7, 8, 9] and a.q.tolist() == [1, 1, 1]


def test_from_named_makes_a_zero_dimensional_array_one_value():
    msg = DiagMsg.from_named(1, 0.001, {"lambda_d": np.array(15.0), "q_d": np.array(0.5)}, 1e-5)
    assert msg.lambda_d is not None and msg.lambda_d.tolist() == [15.0]
    assert msg.q_d is not None and msg.q_d.tolist() == [0.5]


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (
            lambda: EndMsg(0, 0.0, "done"),
            "EndMsg.reason must be one of ('complete', 'fault', 'stopped', 'refused'), got 'done'",
        ),
        (lambda: EndMsg(0, 0.0, "complete", None), "EndMsg.detail must be a str"),
        (lambda: TruthMsg(0, 0.0, 3, {}, np.zeros(3), np.ones(4)), "TruthMsg.phase must be a str"),
        (
            lambda: TruthMsg(0, 0.0, "p", {"a": 1}, np.zeros(3), np.ones(4)),
            "TruthMsg.robots['a'] must be a RobotTruth",
        ),
        (
            lambda: TruthMsg(0, 0.0, "p", {}, np.zeros(4), np.ones(4)),
            "TruthMsg.object_pos must have shape (3,), got (4,)",
        ),
        (
            lambda: TruthMsg(0, 0.0, "p", {}, np.zeros(3), np.ones(3)),
            "TruthMsg.object_quat must have shape (4,), got (3,)",
        ),
        (
            lambda: RobotTruth(np.ones(1), np.ones(1), np.ones(1), np.ones(4), np.ones(3)),
            "RobotTruth.force_world must have shape (3,), got (4,)",
        ),
        (
            lambda: RobotTruth(np.ones(1), np.ones(1), np.ones(1), np.ones(3), np.ones(4)),
            "RobotTruth.tip_pos must have shape (3,), got (4,)",
        ),
        (
            lambda: RobotTruth(np.ones(2), np.ones(1), np.ones(2), np.ones(3), np.ones(3)),
            "RobotTruth arrays differ in length: {'q': 2, 'qdot': 1, 'tau': 2}",
        ),
    ],
)
def test_a_sender_bug_is_a_value_error_with_its_sentence(build, message):
    with pytest.raises(ValueError) as info:
        build()
    assert str(info.value) == message


# --- the sender's side of DigestMsg: _check_fields ------------------------------------


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ((("a", 1),), "DigestMsg.fields must be (name, text) pairs of strings, names not empty"),
        ((("", "1"),), "DigestMsg.fields must be (name, text) pairs of strings, names not empty"),
        ((("a", "1"), ("a", "2")), "DigestMsg.fields must have unique names"),
        (
            tuple((f"f{i}", "") for i in range(MAX_ARRAY_LEN + 1)),
            "DigestMsg: at most 1024 fields of at most 4096 characters",
        ),
        ((("n" * (MAX_STR_LEN + 1), "1"),), "DigestMsg: at most 1024 fields of at most 4096 characters"),
        ((("a", "t" * (MAX_STR_LEN + 1)),), "DigestMsg: at most 1024 fields of at most 4096 characters"),
    ],
)
def test_a_digest_of_bad_fields_is_a_sender_bug_with_its_sentence(fields, message):
    with pytest.raises(ValueError) as info:
        DigestMsg("s", fields)
    assert str(info.value) == message


def test_a_digest_at_its_limits_is_accepted():
    many = tuple((f"f{i}", "") for i in range(MAX_ARRAY_LEN))
    assert len(DigestMsg("s", many).fields) == MAX_ARRAY_LEN
    long = DigestMsg("s", (("n" * MAX_STR_LEN, "t" * MAX_STR_LEN),))
    assert [len(s) for s in long.fields[0]] == [MAX_STR_LEN, MAX_STR_LEN]

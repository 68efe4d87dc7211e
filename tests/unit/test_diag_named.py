"""A DiagMsg assumes nothing of the paper: every value optional, a controller's own values by
name in "x" (bus_schema.monitoring), and the paper's map what it always was."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest

from bus_schema import BusSchemaError, DiagMsg
from bus_schema.monitoring import MAX_NAMED, MAX_NAMED_LEN

KEY = "coop/run/a/diag"


def test_the_papers_values_take_their_own_entries_and_the_map_is_unchanged():
    paper = {n: np.arange(3.0) + i for i, n in enumerate(("q_hat", "qdot_hat", "z", "s", "r", "q_d"))}
    msg = DiagMsg.from_named(7, 0.007, {**paper, "lambda_d": 15.0}, 1e-5)
    assert msg.named == {} and np.array_equal(msg.lambda_d, [15.0])
    assert list(msgpack.unpackb(msg.encode())) == [
        "v",
        "k",
        "t",
        "q_h",
        "qdot_h",
        "z",
        "s",
        "r",
        "q_d",
        "lam_d",
        "c",
    ]
    assert msg == DiagMsg(7, 0.007, *paper.values(), np.array([15.0]), 1e-5)


def test_a_controllers_own_values_travel_by_name():
    msg = DiagMsg.from_named(3, 0.003, {"error_mrad": [1.0, -2.0, 0.5], "gain": 40.0}, 2e-5)
    assert msg.q_hat is None and msg.lambda_d is None
    wire = msgpack.unpackb(msg.encode())
    assert list(wire) == ["v", "k", "t", "c", "x"] and list(wire["x"]) == ["error_mrad", "gain"]
    back = DiagMsg.decode(msg.encode(), key=KEY)
    assert back == msg and back.named["gain"].tolist() == [40.0] and not back.named["gain"].flags.writeable


def _payload(x) -> bytes:
    return msgpack.packb({"v": 1, "k": 0, "t": 0.0, "c": 0.0, "x": x}, use_bin_type=True)


@pytest.mark.parametrize(
    ("x", "kind"),
    [
        ({"bad name": np.ones(1).tobytes()}, "bad_type"),
        ({"q_hat": np.ones(1).tobytes()}, "bad_type"),  # the paper's names have their own entries
        ({"a": b""}, "shape"),
        ({"a": np.ones(MAX_NAMED_LEN + 1).tobytes()}, "shape"),
        ({f"n{i}": np.ones(1).tobytes() for i in range(MAX_NAMED + 1)}, "shape"),
        ({"a": np.array([np.nan]).tobytes()}, "non_finite"),
        ({"a": [1.0]}, "bad_type"),
        ([1.0], "bad_type"),
    ],
)
def test_a_bad_named_entry_is_rejected_by_kind(x, kind):
    with pytest.raises(BusSchemaError) as error:
        DiagMsg.decode(_payload(x), key=KEY)
    assert error.value.kind == kind


def test_joint_arrays_present_must_agree_in_length():
    m = {"v": 1, "k": 0, "t": 0.0, "c": 0.0, "qdot_h": np.ones(3).tobytes(), "q_d": np.ones(2).tobytes()}
    with pytest.raises(BusSchemaError) as error:
        DiagMsg.decode(msgpack.packb(m, use_bin_type=True), key=KEY)
    assert error.value.kind == "shape"
    with pytest.raises(ValueError):
        DiagMsg.from_named(0, 0.0, {"qdot_hat": np.ones(3), "q_d": np.ones(2)}, 0.0)

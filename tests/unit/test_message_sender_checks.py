"""What a message's constructor checks of its sender (``__post_init__`` of StateMsg, TorqueMsg
and DiagMsg, with the normalisers of bus_schema.base): each wrong field is a ValueError whose
sentence names the class, the field and what it must be; each limit is inclusive (a horizon of 1
and of MAX_AHEAD_SAMPLES rows, strides 1 and MAX_AHEAD_STRIDE, 16 named values of up to 64
entries); and what it accepts becomes a plain int, a float or float64 arrays (the joint arrays,
the horizon, the named values), whatever the sender gave.

tests/unit/test_bus_schema_messages.py checks that these are refused at all; the mutation run of
2026-12-24 (at 373fd74) showed the limits and the sentences unread there (docs/mutation.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from bus_schema import DiagMsg, StateMsg, TorqueMsg
from bus_schema.messages import MAX_AHEAD_SAMPLES, MAX_AHEAD_STRIDE
from bus_schema.monitoring import MAX_NAMED, MAX_NAMED_LEN

TAU = np.array([1.0, 2.0])
AHEAD = "TorqueMsg.ahead must have shape (H, 2), 1 <= H <= 64"
STRIDE = "TorqueMsg.ahead_stride must be an int 1 .. 100"


def torque(**fields) -> TorqueMsg:
    return TorqueMsg(0, TAU, 0.0, **fields)


def diag(named: dict) -> DiagMsg:
    return DiagMsg(0, 0.0, None, None, None, None, None, None, None, 0.0, named=named)


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: StateMsg(-1, 0.0, TAU), "StateMsg.seq must be an int >= 0, got -1"),
        (lambda: StateMsg(True, 0.0, TAU), "StateMsg.seq must be an int >= 0, got True"),
        (lambda: StateMsg(0, 0.0, np.ones((2, 2))), "StateMsg.q must have shape 1-D, got (2, 2)"),
        (lambda: StateMsg(0, 0.0, TAU, np.ones(2)), "StateMsg.wrist_force_N must have shape (3,), got (2,)"),
        (lambda: torque(qdot_hat=np.ones(3)), "TorqueMsg.qdot_hat must have shape (2,), got (3,)"),
        (lambda: torque(q_d=np.ones(1)), "TorqueMsg.q_d must have shape (2,), got (1,)"),
        (lambda: torque(ahead=np.ones(2), ahead_stride=1), AHEAD),  # one row, but not 2-D
        (lambda: torque(ahead=np.ones((1, 3)), ahead_stride=1), AHEAD),
        (lambda: torque(ahead=np.ones((0, 2)), ahead_stride=1), AHEAD),
        (lambda: torque(ahead=np.ones((MAX_AHEAD_SAMPLES + 1, 2)), ahead_stride=1), AHEAD),
        (lambda: torque(ahead=np.ones((1, 2)), ahead_stride=0), STRIDE),
        (lambda: torque(ahead=np.ones((1, 2)), ahead_stride=MAX_AHEAD_STRIDE + 1), STRIDE),
        (lambda: torque(ahead=np.ones((1, 2)), ahead_stride=2.0), STRIDE),
        (
            lambda: diag({f"n{i}": 1.0 for i in range(MAX_NAMED + 1)}),
            "DiagMsg.named has 17 names, more than 16",
        ),
        (lambda: diag({"q_hat": 1.0}), "DiagMsg.named: 'q_hat' is not 1-32 of [A-Za-z0-9_], nor the paper's"),
        (lambda: diag({"a": np.ones((2, 2))}), "DiagMsg.named['a']: (2, 2), not 1 to 64 values"),
        (lambda: diag({"a": np.ones(MAX_NAMED_LEN + 1)}), "DiagMsg.named['a']: (65,), not 1 to 64 values"),
        (lambda: diag({"a": np.ones(0)}), "DiagMsg.named['a']: (0,), not 1 to 64 values"),
    ],
)
def test_a_wrong_field_is_a_value_error_naming_it(build, message):
    with pytest.raises(ValueError) as info:
        build()
    assert str(info.value) == message


@pytest.mark.parametrize("rows", [1, MAX_AHEAD_SAMPLES])
@pytest.mark.parametrize("stride", [1, MAX_AHEAD_STRIDE])
def test_a_horizon_at_its_limits_is_accepted(rows, stride):
    msg = torque(ahead=np.ones((rows, 2)), ahead_stride=stride)
    assert msg.ahead.shape == (rows, 2) and msg.ahead_stride == stride


def test_named_values_at_their_limits_are_accepted():
    msg = diag({f"n{i}": np.ones(MAX_NAMED_LEN) for i in range(MAX_NAMED)})
    assert len(msg.named) == MAX_NAMED and msg.named["n15"].shape == (MAX_NAMED_LEN,)


def test_ints_become_float64_arrays():
    state = StateMsg(2, 0, [1, 2], [0, 0, 1])
    assert (type(state.seq), type(state.sim_time_s)) == (int, float)
    assert state.q.dtype == np.float64 and state.wrist_force_N.dtype == np.float64
    msg = torque(ahead=np.array([[1, 2]]), ahead_stride=1)
    assert msg.ahead.dtype == np.float64 and msg.ahead.tolist() == [[1.0, 2.0]]
    named = diag({"a": 3, "b": [1, 2]}).named
    assert named["a"].dtype == np.float64 and named["a"].tolist() == [3.0]
    assert named["b"].dtype == np.float64 and named["b"].tolist() == [1.0, 2.0]

"""plant.torque_delay's TorqueLoss (each torque lost with probability p, the last one held
instead; the first never lost) and DelayedExchange's losses, per robot in name order.

The draws are those of ``numpy.random.default_rng([seed, robot index, LOSS_STREAM])``, one a
push: that stream is what makes a lossy run the same in process and over Zenoh, so the tests
replay it. The mutation run of 2026-12-24 found TorqueLoss untested in mutmut's selection
(docs/mutation.md).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_torque_delay import RecordingExchange

from plant.torque_delay import LOSS_STREAM, DelayedExchange, TorqueLoss


def _replay(ratio: float, seed: int, index: int, pushes: int) -> list[int]:
    """What push(0), push(1), ... return, from the documented stream."""
    rng = np.random.default_rng([seed, index, LOSS_STREAM])
    out: list[int] = []
    for k in range(pushes):
        lost = rng.random() < ratio
        out.append(out[-1] if lost and out else k)
    return out


@pytest.mark.parametrize("ratio", [-0.1, 1.0, 1.5])
def test_a_loss_that_is_not_a_share_below_one_is_one_sentence(ratio):
    with pytest.raises(ValueError) as info:
        TorqueLoss(ratio, 0, 0)
    assert str(info.value) == f"torque loss must be a share >= 0 and < 1, not {ratio!r}"


def test_losses_replay_the_seeded_stream_and_hold_the_last_torque():
    loss = TorqueLoss(0.3, 5, 1)
    got = [loss.push(k) for k in range(2000)]
    assert got == _replay(0.3, 5, 1, 2000)
    lost = sum(a == b for a, b in zip(got, got[1:], strict=False))
    assert 540 <= lost <= 660  # 600 expected of 1999 at p = 0.3 (binomial sd 20); measured 581
    assert got != _replay(0.3, 6, 1, 2000) and got != _replay(0.3, 5, 2, 2000)  # seed and index count


def test_the_first_torque_is_never_lost_and_no_loss_passes_everything():
    assert TorqueLoss(0.999, 0, 0).push("first") == "first"
    assert [TorqueLoss(0.0, 0, 0).push(k) for k in range(3)] == [0, 1, 2]
    none = TorqueLoss(0.0, 0, 0)
    assert [none.push(k) for k in range(500)] == list(range(500))


def test_a_draw_equal_to_the_share_is_not_a_loss():
    """lost = draw < p: set p to the second draw itself."""
    rng = np.random.default_rng([0, 0, LOSS_STREAM])
    rng.random()
    p = rng.random()
    loss = TorqueLoss(p, 0, 0)
    assert [loss.push(k) for k in range(2)] == [0, 1]


def test_a_delayed_exchange_loses_each_robots_torques_from_its_own_stream():
    """Robots in name order: "a" has index 0, "b" index 1, whatever order the replies come in."""
    wrapped = DelayedExchange(RecordingExchange(), 1, loss_ratio=0.4, seed=3)
    got = {"a": [], "b": []}
    for k in range(300):
        for r, (torque, _) in wrapped({"b": k, "a": k}, {}).items():
            got[r].append(torque[2])  # the step of the torque applied
    for index, r in enumerate(("a", "b")):
        # the delay's FIFO gives step 0 twice (k = 0 and 1), then k - 1; losses hold the last
        rng = np.random.default_rng([3, index, LOSS_STREAM])
        expected: list[int] = []
        for k in range(300):
            delayed = max(k - 1, 0)
            expected.append(expected[-1] if rng.random() < 0.4 and expected else delayed)
        assert got[r] == expected, r
    assert DelayedExchange(RecordingExchange(), 1).seed == 0  # the bundled scenarios' seed


def test_with_torque_delay_wraps_only_a_delay_or_a_loss_and_seeds_0_by_default():
    from plant.torque_delay import with_torque_delay

    plain = RecordingExchange()
    assert with_torque_delay(plain, 0) is plain  # bit for bit the plain exchange
    lossy = with_torque_delay(plain, 0, loss_ratio=0.2)
    assert isinstance(lossy, DelayedExchange) and (lossy.periods, lossy.loss_ratio, lossy.seed) == (0, 0.2, 0)
    assert with_torque_delay(plain, 2, seed=7).seed == 7

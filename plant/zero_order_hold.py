"""Real time's hold: the torque each robot gets at a deadline its agent missed.

At the deadline of step k, a robot whose torque k is not in keeps its newest valid torque
(zero before the first one: no torque rather than a guess), and the miss is counted. If the
agent sends horizons (a real-time agent's, :mod:`agents.feedforward`), the plant adds the
feedforward's change since the held torque's step, read off the newest horizon: the agent's
feedback part is held, its feedforward follows the desired path, which is what the agent
itself would have sent had it tracked perfectly. It is still only what the agent sent; past
the horizon its last sample holds, and past ``silence_s`` the plant brakes (below). A torque
of an earlier step that arrives late is counted as late and held from then on if it is the
newest. An agent from which no valid torque at all (late ones included) arrived for
``silence_s`` (``first_reply_s`` before its first) is frozen: :class:`ExchangeFault` of kind
"deadline". Deadline misses alone are not a fault: on 2 shared cores a slow but alive agent
misses many, and the hold covers them.

The clock is the caller's (``time.perf_counter`` seconds), passed in, so that the tests can
script it.
"""

from __future__ import annotations

import numpy as np

from bus_schema import TorqueMsg
from plant.exchange import ExchangeFault


def ahead_change(ahead: np.ndarray, stride: int, j: int) -> np.ndarray:
    """The feedforward's change j periods after the held torque's step [N m], linear between
    the horizon's samples (row i at (i + 1) stride periods, and 0 at 0); past the horizon, its
    last row."""
    x = j / stride
    i = int(x)
    if i >= len(ahead):
        return ahead[-1]
    before = ahead[i - 1] if i > 0 else 0.0
    return before + (x - i) * (ahead[i] - before)


class ZeroOrderHold:
    """The held torques, misses, late replies and last valid replies of every robot.

    Args:
        n: robot name -> number of joints.
        silence_s: longest silence of an alive agent [s].
        first_reply_s: longest wait for an agent's first torque, from the first state [s].

    Attributes:
        miss: robot -> deadlines missed.
        late: robot -> torques that came after their deadline.
    """

    def __init__(self, n: dict[str, int], silence_s: float, first_reply_s: float):
        self.n, self.silence_s, self.first_reply_s = n, silence_s, first_reply_s
        self.held: dict[str, TorqueMsg] = {}
        self.horizon: dict[str, TorqueMsg] = {}  # robot -> its newest torque with a horizon
        self.heard: dict[str, float] = {}  # robot -> clock of its newest valid torque [s]
        self.miss = dict.fromkeys(n, 0)
        self.late = dict.fromkeys(n, 0)

    def heard_from(self, robot: str, arrived_s: float) -> None:
        """A valid torque of ``robot``, of any step, arrived at ``arrived_s``."""
        self.heard[robot] = arrived_s

    def paused(self, seconds: float) -> None:
        """The plant's world stood still for ``seconds`` (its own stall, :mod:`plant.period_clock`):
        that wall time is no agent's silence."""
        for robot in self.heard:
            self.heard[robot] += seconds

    def _newest_horizon(self, robot: str, torque: TorqueMsg) -> None:
        if torque.ahead is not None:
            h = self.horizon.get(robot)
            if h is None or torque.seq > h.seq:
                self.horizon[robot] = torque

    def in_time(self, robot: str, torque: TorqueMsg) -> TorqueMsg:
        """Torque k came by its deadline: it is applied and held."""
        self.held[robot] = torque
        self._newest_horizon(robot, torque)
        return torque

    def late_reply(self, robot: str, torque: TorqueMsg) -> None:
        """A torque of an earlier step came after its deadline: still the newest valid one?"""
        self.late[robot] += 1
        self._newest_horizon(robot, torque)
        held = self.held.get(robot)
        if held is None or torque.seq > held.seq:
            self.held[robot] = torque

    def at_deadline(self, robot: str, k: int, start_s: float, now_s: float) -> TorqueMsg:
        """Torque k of ``robot`` missed its deadline: what to apply, or ExchangeFault if the
        agent has been silent too long (``start_s``: the clock at the first state)."""
        self.miss[robot] += 1
        heard = self.heard.get(robot)
        silent = now_s - (heard if heard is not None else start_s)
        if silent > (self.silence_s if heard is not None else self.first_reply_s):
            raise ExchangeFault(
                f"no torque from the agent of {robot} for {silent * 1e3:.0f} ms (step {k})",
                role=f"agent/{robot}",
                kind="deadline",
                step=k,
            )
        held = self.held.get(robot)
        if held is not None:
            horizon = self.horizon.get(robot)
            if horizon is None or horizon.seq > held.seq:
                return held
            # The feedforward's change from the held torque's step to k, on the newest horizon.
            b, ahead, stride = horizon.seq, horizon.ahead, horizon.ahead_stride
            assert ahead is not None  # kept only for torques that carry one
            change = ahead_change(ahead, stride, k - b) - ahead_change(ahead, stride, held.seq - b)
            return TorqueMsg._trusted(held.seq, held.tau + change, 0.0, held.qdot_hat, held.q_d, None, 0)
        # Not held: a late first reply (seq 0 too) replaces it when it comes.
        return TorqueMsg(seq=k, tau=np.zeros(self.n[robot]), compute_s=0.0)

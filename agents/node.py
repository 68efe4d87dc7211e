"""An agent as a message handler: a StateMsg in, a TorqueMsg and a DiagMsg out.

This is the part of an agent that both transports run: in process, the plant loop calls
:meth:`AgentNode.on_state` directly; over Zenoh, the agent process calls it from its subscriber.
So the numbers cannot depend on the transport.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from agents.controller import ControllerObserver, initial_joint_positions
from agents.feedforward import Horizon, feedforward_table
from bus_schema import DiagMsg, StateMsg, TorqueMsg

if TYPE_CHECKING:
    from coop.scenario import Scenario


class AgentNode:
    """Robot ``robot_name``'s controller-observer behind the bus messages."""

    def __init__(
        self, scenario: Scenario, robot_name: str, velocity: str | None = None, horizon: bool = False
    ):
        """``horizon``: send with each torque the feedforward's change over the next periods
        (:mod:`agents.feedforward`), for a plant that runs on the wall clock."""
        self.name = robot_name
        self.controller = ControllerObserver(scenario, robot_name, velocity)
        self.n = self.controller.model.n
        self.last_seq: int | None = None
        self.horizon = Horizon(feedforward_table(self.controller)) if horizon else None
        self._horizon_seq: int | None = None  # seq of the last torque that carried one

    def on_state(
        self, msg: StateMsg, qdot_true: np.ndarray | None = None, diag: bool = True, defer: bool = False
    ) -> tuple[TorqueMsg, DiagMsg | None]:
        """One control period from a (validated) state message; ``qdot_true`` only for oracle.

        The TorqueMsg carries qdot_hat and q_d, what the plant records of the agent; the full
        DiagMsg is built only if ``diag`` (the dashboard takes one every few steps).
        ``defer``: leave the observer's update to :meth:`prepare`, after the torque is sent.
        """
        start = time.perf_counter()
        periods = 1 if self.last_seq is None else max(1, msg.seq - self.last_seq)
        self.last_seq = msg.seq
        out = self.controller.step(msg.sim_time_s, msg.q, qdot_true, periods, defer_update=defer)
        compute_s = time.perf_counter() - start
        # Our own arrays, fresh from the step: no need for __post_init__'s normalisation.
        ahead, stride = None, 0
        h = self.horizon
        if h is not None and (self._horizon_seq is None or msg.seq - self._horizon_seq >= h.stride):
            # Once a stride: the plant keeps the newest horizon, and the one of 9 steps ago
            # still reaches past its silence bound (agents.feedforward).
            ahead, stride, self._horizon_seq = h.ahead(msg.seq), h.stride, msg.seq
        torque = TorqueMsg._trusted(msg.seq, out.tau, compute_s, out.qdot_hat, out.q_d, ahead, stride)
        if not diag:
            return torque, None
        return torque, DiagMsg(
            seq=msg.seq,
            sim_time_s=msg.sim_time_s,
            q_hat=out.q_hat,
            qdot_hat=out.qdot_hat,
            z=out.z,
            s=out.s_hat,
            r=out.r_hat,
            q_d=out.q_d,
            lambda_d=out.lambda_d,
            compute_s=compute_s,
        )

    def prepare(self, seq: int) -> None:
        """Precompute what step ``seq`` needs that depends on time alone (its desired
        trajectory, and the observer's update of the step just answered), off the path from
        state to torque."""
        self.controller.complete()
        self.controller.prepare(seq * self.controller.period_s)


def initial_poses(scenario: Scenario) -> dict[str, np.ndarray]:
    """Every robot's q_d(0) [rad]: where the plant places the arms, at rest, before the run
    (handed to :class:`plant.loop.PlantLoop`, which knows no agent code)."""
    return {r.name: initial_joint_positions(scenario, r.name) for r in scenario.robots}

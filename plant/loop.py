"""The plant's control loop, independent of the transport.

Each control period k, at t_k = k T:
  1. read every robot's joint positions through its encoders and send them (StateMsg k),
     with its wrist force sensor's reading for a robot that has one (``robots[i].force_sensor``);
  2. get each robot's torque for k (TorqueMsg k) and its diagnostics, from the exchange;
  3. record the truth of row k, apply the torques and step the physics.

A scenario's ``torque_delay_periods`` d delays the torques by d steps on the way in, and its
``torque_loss_ratio`` loses a seeded share of them (:mod:`plant.torque_delay`), whatever the
exchange.

The exchange is the only thing that differs between in-process and Zenoh runs: an object
with ``exchange(states: dict[str, StateMsg], truths) -> dict[str, (TorqueMsg, DiagMsg | None)]``
(:class:`plant.exchange.Exchange`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from bus_schema import StateMsg
from coop.results.recording import Recorder
from plant.encoders import Encoders
from plant.exchange import Exchange
from plant.plant import Plant
from plant.torque_delay import takes_during, with_torque_delay

if TYPE_CHECKING:
    from coop.scenario import Scenario


class PlantLoop:
    """Owns the plant, the encoders and the recorder of one run."""

    def __init__(self, scenario: Scenario, q0: Mapping[str, np.ndarray]):
        """``q0``: robot name -> joint positions the arm starts at, at rest [rad] (the agents'
        q_d(0), :func:`agents.node.initial_poses`: passed in, the plant knows no agent)."""
        self.scenario = scenario
        self.plant = Plant(scenario)
        for name in self.plant.robot_names:
            self.plant.set_joint_positions(name, q0[name])
        # One encoder set per robot, seeded apart, so adding a robot changes no other's noise.
        s = scenario.sensing
        self.encoders = {
            name: Encoders(s.encoder_counts_per_deg, s.noise_std_rad, s.seed + i)
            for i, name in enumerate(self.plant.robot_names)
        }
        n = {name: len(self.plant.idx.robot_dof[name]) for name in self.plant.robot_names}
        self.recorder = Recorder(scenario, n)
        self.compute_s: dict[str, list[float]] = {name: [] for name in self.plant.robot_names}
        self.wall_s = 0.0

    def run(self, exchange: Exchange, progress=None, steps: int | None = None) -> None:
        """Run ``steps`` control periods (the whole scenario by default).

        The exchange is called as ``exchange(states, truths, during)``: it sends the states,
        calls ``during()`` (the recording of row k, which needs no torque) while the agents
        compute, and then waits for their torques. An exchange without a ``during``
        parameter is called as ``exchange(states, truths)`` and the row is recorded after.
        """
        scenario, plant, rec = self.scenario, self.plant, self.recorder
        # d = 0 and no loss: unchanged
        exchange = with_torque_delay(
            exchange, scenario.torque_delay_periods, scenario.torque_loss_ratio, scenario.sensing.seed
        )
        overlap = takes_during(exchange)
        T = scenario.control_period_s
        names = plant.robot_names
        sensing = {r.name for r in scenario.robots if r.force_sensor}
        N = scenario.n_steps if steps is None else steps
        start = time.perf_counter()
        for k in range(N):
            t = k * T
            truths = plant.robot_truths()
            states = {}
            q_meas = {}
            for name in names:
                q_meas[name] = self.encoders[name].measure(truths[name].q)
                # Our own values (an int, a float, the encoders' fresh float64 array): the
                # constructor's normalisation has nothing to do (as agents.node's TorqueMsg).
                # the wrist force reading goes to a robot with a sensor, in its own state only
                wrist = plant.wrist_force_world(name) if name in sensing else None
                states[name] = StateMsg._trusted(k, t, q_meas[name], wrist)

            def record_row(k=k, truths=truths, q_meas=q_meas) -> None:
                for name in names:
                    rec.record_robot_truth(k, name, truths[name], q_meas[name])
                rec.record_object(k, *plant.object_pose())

            try:
                if overlap:
                    replies = exchange(states, truths, record_row)
                else:
                    replies = exchange(states, truths)
                    record_row()
            except BaseException:
                rec.rows = min(rec.rows, k)  # row k was never simulated: not part of the run
                raise
            for name in names:
                torque, diag = replies[name]
                applied = plant.apply_torques(name, torque.tau)
                # What the agent estimated at this step: its DiagMsg if the exchange gives one
                # (a delayed exchange: the undelayed reply), else its torque, which carries it.
                src = diag if diag is not None else torque
                rec.record_robot_agent(
                    k, name, applied, getattr(src, "qdot_hat", None), getattr(src, "q_d", None)
                )
                self.compute_s[name].append(torque.compute_s)
            plant.step()
            if progress is not None:
                progress(k, t)
        self.wall_s = time.perf_counter() - start

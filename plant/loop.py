"""The plant's control loop, independent of the transport.

Each control period k, at t_k = k T:
  1. read every robot's joint positions through its encoders and send them (StateMsg k);
  2. get each robot's torque for k (TorqueMsg k) and its diagnostics, from the exchange;
  3. record the truth of row k, apply the torques and step the physics.

A scenario's ``torque_delay_periods`` d delays the torques by d steps on the way in
(:mod:`coop.torque_delay`), whatever the exchange.

The exchange is the only thing that differs between in-process and Zenoh runs: an object
with ``exchange(states: dict[str, StateMsg], truths) -> dict[str, (TorqueMsg, DiagMsg | None)]``.
"""

from __future__ import annotations

import time

from agents.controller import initial_joint_positions
from bus_schema import StateMsg
from coop.recording import Recorder
from coop.torque_delay import with_torque_delay
from plant.encoders import Encoders
from plant.plant import Plant


class PlantLoop:
    """Owns the plant, the encoders and the recorder of one run."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.plant = Plant(scenario)
        for name in self.plant.robot_names:
            self.plant.set_joint_positions(name, initial_joint_positions(scenario, name))
        # One encoder set per robot, seeded apart, so adding a robot changes no other's noise.
        s = scenario.sensing
        self.encoders = {name: Encoders(s.encoder_counts_per_deg, s.noise_std_rad, s.seed + i)
                         for i, name in enumerate(self.plant.robot_names)}
        n = {name: len(self.plant.idx.robot_dof[name]) for name in self.plant.robot_names}
        self.recorder = Recorder(scenario, n)
        self.compute_s = {name: [] for name in self.plant.robot_names}
        self.wall_s = 0.0

    def run(self, exchange, progress=None, steps: int | None = None) -> None:
        """Run ``steps`` control periods (the whole scenario by default)."""
        scenario, plant, rec = self.scenario, self.plant, self.recorder
        exchange = with_torque_delay(exchange, scenario.torque_delay_periods)  # d = 0: unchanged
        T = scenario.control_period_s
        names = plant.robot_names
        N = scenario.n_steps if steps is None else steps
        start = time.perf_counter()
        for k in range(N):
            t = k * T
            truths = {name: plant.robot_truth(name) for name in names}
            states = {}
            q_meas = {}
            for name in names:
                q_meas[name] = self.encoders[name].measure(truths[name].q)
                states[name] = StateMsg(seq=k, sim_time_s=t, q=q_meas[name])
            replies = exchange(states, truths)
            for name in names:
                torque, diag = replies[name]
                applied = plant.apply_torques(name, torque.tau)
                truth = truths[name]
                truth.tau = applied
                rec.record_robot(k, name, truth, q_meas[name],
                                 diag.qdot_hat if diag is not None else float("nan"),
                                 diag.q_d if diag is not None else float("nan"))
                self.compute_s[name].append(torque.compute_s)
            rec.record_object(k, *plant.object_pose())
            plant.step()
            if progress is not None:
                progress(k, t)
        self.wall_s = time.perf_counter() - start

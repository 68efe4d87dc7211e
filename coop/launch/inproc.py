"""``coop run --transport inproc``: plant and agents in one process, through the bus's messages.

The messages are handed over as they are, the very StateMsg and TorqueMsg objects the bus
would encode: the codec is lossless (float64 arrays as their bytes, floats as msgpack
doubles), so the bytes would decode to the same values, and tests/system/test_determinism.py
checks that truth.npz is bit-identical to a Zenoh run's. Skipping the encode-decode round trip took about 10 %
off the in-process step (BENCHMARKS.md, "2026-12-15 and 2026-12-16: in process without the codec; ..."); the
schema's checks are the bus's business, and tests/unit/test_bus_schema_messages.py covers them. The
measurement an agent gets is read-only, as a decoded one is. Only the oracle velocity variant needs something
the bus never carries (the true joint velocity), and it exists only here.

A non-finite torque from an agent (a diverged closed loop), or a controller's step that raises,
raises :class:`coop.errors.SimulationError`, so the run stops there like a MuJoCo instability.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agents.controller_loader import check_all
from agents.node import AgentNode, initial_poses
from bus_schema import keys
from coop.errors import SimulationError
from coop.results.faults import fault_record
from coop.results.summary import cpu_us_per_step, finish, stop_steps, summarize
from plant.loop import PlantLoop

if TYPE_CHECKING:
    from coop.scenario import Scenario


class InprocExchange:
    """Hands each StateMsg to its robot's AgentNode (its controller) and returns its replies."""

    def __init__(self, scenario: Scenario, velocity: str | None = None, run: str = "inproc"):
        self.run = run
        self.velocity = velocity or scenario.velocity
        self.agents = {r.name: AgentNode(scenario, r.name, self.velocity) for r in scenario.robots}
        # CPU [s] spent in each agent's step: the agents' share of this one process
        self.cpu_s = dict.fromkeys(self.agents, 0.0)

    def __call__(self, states: dict, truths: dict) -> dict:
        replies = {}
        for name, state in states.items():
            agent = self.agents[name]
            state.q.flags.writeable = False  # the plant records this array: the agent only reads it
            qdot_true = truths[name].qdot if self.velocity == "oracle" else None
            cpu = time.thread_time()
            try:
                torque, diag = agent.on_state(state, qdot_true, diag=False)  # no dashboard in process
            except Exception as error:  # a controller's bug: the run stops there, in one sentence
                raise SimulationError(
                    state.sim_time_s,
                    f"the controller of {name} failed at step {state.seq}: {type(error).__name__}: {error}",
                ) from error
            self.cpu_s[name] += time.thread_time() - cpu
            if not np.isfinite(torque.tau).all():
                # The bus would reject it (and a lockstep Zenoh run time out); in process the
                # diverged closed loop ends the run as an unstable simulation, recorded so far.
                raise SimulationError(
                    state.sim_time_s,
                    f"the agent of {name} computed a non-finite "
                    f"torque at step {state.seq} (the closed loop diverged)",
                )
            # The diagnostics feed no control path: they are handed over as they are.
            replies[name] = (torque, diag)
        return replies


def run_inproc(
    scenario: Scenario, out_dir: Path, progress=None, stop_after_s: float | None = None, checked: bool = False
) -> dict:
    """The scenario with plant and agents in this process; returns metrics.json's dict.

    First the start-up check of every robot's controller (agents.controller_loader), unless
    the caller made it (``checked``)."""
    steps = stop_steps(scenario, stop_after_s)
    if not checked:
        check_all(scenario)
    start = time.perf_counter()
    loop = PlantLoop(scenario, initial_poses(scenario))
    exchange = InprocExchange(scenario)
    faults: list = []
    cpu_start = time.process_time()
    try:
        loop.run(exchange, progress=progress, steps=steps)
    except SimulationError as error:
        # Recorded in metrics.json (written below with the rows up to the failure), then raised.
        faults.append(
            fault_record(
                keys.PLANT_ROLE,
                "simulation",
                error.time_s,
                str(error),
                step=int(error.time_s / scenario.control_period_s + 1e-9),
            )
        )
        raise
    finally:
        loop_cpu_s = time.process_time() - cpu_start
        truth = loop.recorder.truth()
        wall_s = time.perf_counter() - start
        pid = os.getpid()
        metrics = summarize(
            scenario,
            truth,
            transport="inproc",
            mode="lockstep",
            velocity=exchange.velocity,
            wall_s=wall_s,
            plant_pid=pid,
            robot_pids={n: pid for n in scenario.robot_names},
            faults=faults,
            compute_s=loop.compute_s,
            torque_counters=loop.plant.counters,
            extra={"loop_wall_s": loop.wall_s},
        )
        # One process: the plant's entry is what the agents' steps left of its CPU.
        rows = int(truth["t"].shape[0])
        cpu = {keys.PLANT_ROLE: cpu_us_per_step(loop_cpu_s - sum(exchange.cpu_s.values()), rows)}
        cpu.update({r: cpu_us_per_step(c, rows) for r, c in exchange.cpu_s.items()})
        metrics["cpu_us_per_step"] = cpu
        finish(out_dir, scenario, truth, metrics)
    return metrics

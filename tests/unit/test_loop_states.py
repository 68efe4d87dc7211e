"""plant.loop.PlantLoop for a few steps of the short scenario (real MuJoCo), with a stand-in
exchange in place of the agents (in process or over Zenoh): the states it sends (a wrist force
reading for the robot with a sensor only), the ``during`` hook handed to an exchange that takes
one, the progress callback's (k, t) and the loop's wall time.

The mutation run of 2026-12-24 found these unread in mutmut's selection (docs/mutation.md).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from test_metrics import SHORT

from bus_schema import TorqueMsg
from plant.loop import PlantLoop
from plant.plant import Plant

STEPS = 5


class StandInExchange:
    """Stands in for the agents: zero torques; records the states and whether ``during`` came."""

    def __init__(self, n: dict[str, int]):
        self.n, self.states, self.hooks = n, [], 0

    def __call__(self, states, truths, during):
        self.states.append(states)
        during()
        self.hooks += 1
        return {
            r: (TorqueMsg._trusted(s.seq, np.zeros(self.n[r]), 1e-5, None, None, None, 0), None)
            for r, s in states.items()
        }


def test_states_carry_a_wrist_reading_only_for_the_robot_with_a_sensor_and_progress_gets_k_and_t():
    first, other = SHORT.robots[0].name, SHORT.robots[1].name
    robots = (dataclasses.replace(SHORT.robots[0], force_sensor=True), *SHORT.robots[1:])
    sc = dataclasses.replace(SHORT, robots=robots)
    dofs = Plant(sc).idx.robot_dof
    loop = PlantLoop(sc, {r: np.zeros(len(dofs[r])) for r in dofs})  # at q = 0, at rest
    ex = StandInExchange({r: len(loop.plant.idx.robot_dof[r]) for r in loop.plant.robot_names})
    seen = []
    loop.run(ex, progress=lambda k, t: seen.append((k, t)), steps=STEPS)
    assert ex.hooks == STEPS and loop.recorder.rows == STEPS  # during() recorded each row
    assert seen == [(k, k * SHORT.control_period_s) for k in range(STEPS)]
    for states in ex.states:
        wrist = states[first].wrist_force_N
        assert wrist is not None and wrist.shape == (3,) and np.isfinite(wrist).all()
        assert states[other].wrist_force_N is None
    assert isinstance(loop.wall_s, float) and loop.wall_s > 0.0

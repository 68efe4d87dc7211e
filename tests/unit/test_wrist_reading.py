"""The wrist force sensor's reading at rest out of contact is zero: the plant removes the tool's
weight (plant.plant.Plant.wrist_force_world), and reads the force sensor's own three values.

Two steps of short with the paper's agents in process, a sensor on a465: the arms hold their
initial pose, nothing touches the tool. (tests/integration/test_wrist_force.py checks the
reading in contact; it is not in mutmut's test selection, this is.)
"""

from __future__ import annotations

import numpy as np

from agents.node import initial_poses
from coop.launch.inproc import InprocExchange
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled
from plant.loop import PlantLoop


def test_at_rest_out_of_contact_the_reading_is_zero_not_the_tools_weight():
    sc = with_overrides(load_scenario(bundled("short")), **{"robots[0].force_sensor": True})
    loop = PlantLoop(sc, initial_poses(sc))
    inner, readings = InprocExchange(sc), []

    def exchange(states, truths):
        readings.append(states["a465"].wrist_force_N)
        return inner(states, truths)

    loop.run(exchange, steps=2)
    np.testing.assert_allclose(readings[1], 0.0, atol=1e-12)  # measured 0.0 (test_wrist_force)

"""The wrist force sensor's reading (plant side): who gets it, what it is, and that it changes
nothing else.

Real plant, real paper agents in process (:class:`coop.launch.inproc.InprocExchange`); the
exchange below only looks at the states the loop sends before handing them on.
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.node import initial_poses
from coop.launch.inproc import InprocExchange
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled
from plant.loop import PlantLoop

SHORT = load_scenario(bundled("short"))
#: 2.6 s of short: the approach, the contact at 2 s and most of the lift.
STEPS = 2600


class Watching:
    """Hands every state to the agents in process and keeps each robot's wrist reading."""

    def __init__(self, scenario):
        self.inner = InprocExchange(scenario)
        self.readings: dict[str, list] = {r: [] for r in scenario.robot_names}

    def __call__(self, states, truths):
        for r, s in states.items():
            self.readings[r].append(s.wrist_force_N)
        return self.inner(states, truths)


def _run(scenario):
    loop = PlantLoop(scenario, initial_poses(scenario))
    ex = Watching(scenario)
    loop.run(ex, steps=STEPS)
    return loop.recorder.truth(), ex.readings


@pytest.fixture(scope="module")
def runs():
    sensed = with_overrides(SHORT, **{"robots[0].force_sensor": True})
    return _run(SHORT), _run(sensed)


def test_only_the_robot_with_a_sensor_gets_a_reading(runs):
    (_, plain), (_, sensed) = runs
    assert all(w is None for r in plain for w in plain[r])
    assert all(w is None for w in sensed["a255"])
    assert all(w is not None and w.shape == (3,) for w in sensed["a465"])


def test_the_sensor_changes_no_number_of_the_run(runs):
    (a, _), (b, _) = runs
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []


def test_the_reading_is_the_contact_force_seen_at_the_wrist(runs):
    """World frame, the tool's weight removed: at rest out of contact zero; in contact the
    force the fingertip applies on the object (the truth's force_world, the sign of lambda_d n)
    to within the tool's inertia."""
    _, (truth, readings) = runs
    w = np.array(readings["a465"])
    t = truth["t"]
    np.testing.assert_allclose(w[1], 0.0, atol=1e-12)  # at rest, out of contact, at step 1
    n = np.array(SHORT.robot("a465").push_direction_in_world)
    contact = (t >= 2.2) & (t < 2.6)
    f = truth["a465.force_world"][contact]
    assert (f @ n).min() > 3.0  # pushing (measured 3.59 N at 2.2 s, on the 15 N/s ramp)
    # measured 0.0101 N (max over 2.2-2.6 s: m_tool times the tool's acceleration along n)
    assert np.abs(w[contact] @ n - f @ n).max() < 0.0125
    # z: friction carries the box; the lift's acceleration of the 0.5 kg tool (measured 0.119 N)
    assert np.abs(w[contact, 2] - f[:, 2]).max() < 0.15

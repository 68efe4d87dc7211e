"""The interface between the plant's loop and the agents, whatever carries the messages."""

from __future__ import annotations

from typing import Protocol

from bus_schema import DiagMsg, StateMsg, TorqueMsg
from plant.plant import RobotTruth

#: The exchange's reply for one robot: its torque, and its diagnostics if it gives them.
Reply = tuple[TorqueMsg, "DiagMsg | None"]


class Exchange(Protocol):
    """What :meth:`PlantLoop.run` calls each step: the states out, the replies in.

    ``exchange(states, truths)`` or, where it takes it, ``exchange(states, truths, during)``:
    it sends every robot's StateMsg k, may call ``during()`` (the recording of row k) while
    the agents compute, and returns every robot's reply of step k. The in-process, the
    delayed and the Zenoh exchanges are the three kinds.
    """

    def __call__(
        self, states: dict[str, StateMsg], truths: dict[str, RobotTruth], /, *args
    ) -> dict[str, Reply]: ...

"""The interface between the plant's loop and the agents, whatever carries the messages."""

from __future__ import annotations

import time
from typing import Protocol

from bus_schema import DiagMsg, StateMsg, TorqueMsg
from coop.errors import CoopError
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


class ExchangeFault(CoopError):
    """The plant cannot go on: a reply timed out in lockstep, or an agent went away.

    Attributes:
        role: liveliness role of the agent at fault, e.g. ``"agent/a465"``.
        kind: ``"agent_gone"``, ``"timeout"`` or ``"deadline"``.
        step: control step k at which it was detected.
        detected_unix_s: wall time (time.time()) at which the plant learned of it [s]:
            for "agent_gone", when the liveliness DELETE reached the plant.
        waited_s: for a lockstep "timeout", how long the plant had waited for the missing
            reply, from the publication of its step's state to the detection [s]; else None.
    """

    def __init__(
        self,
        message: str,
        *,
        role: str = "",
        kind: str = "timeout",
        step: int = 0,
        detected_unix_s: float | None = None,
        waited_s: float | None = None,
    ):
        super().__init__(message)
        self.role, self.kind, self.step, self.waited_s = role, kind, step, waited_s
        self.detected_unix_s = time.time() if detected_unix_s is None else detected_unix_s

"""The one exception root of the project.

Every error that a user can cause (a wrong config, a wrong argument, a bad payload
from the bus) is a subclass of :class:`CoopError`, and carries the offending values,
so that the command line can print one sentence and exit without a traceback.

:class:`CoopError` and :class:`ConfigError` are defined in :mod:`bus_schema.errors`, the
lowest package, and re-exported here; :class:`SimulationError` is the plant's.
"""

from __future__ import annotations

from bus_schema.errors import ConfigError, CoopError

__all__ = ["ConfigError", "CoopError", "SimulationError"]


class SimulationError(CoopError):
    """The physics became unstable (a MuJoCo warning) or produced a non-finite state.

    Attributes:
        time_s: simulation time at which it was detected [s].
        reason: what MuJoCo or the check reported.
    """

    def __init__(self, time_s: float, reason: str):
        self.time_s = time_s
        self.reason = reason
        super().__init__(f"simulation failed at t = {time_s:.4f} s: {reason}")

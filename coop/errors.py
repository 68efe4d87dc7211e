"""The one exception root of the project.

Every error that a user can cause (a wrong config, a wrong argument, a bad payload
from the bus) is a subclass of :class:`CoopError`, and carries the offending values,
so that the command line can print one sentence and exit without a traceback.
"""

from __future__ import annotations


class CoopError(Exception):
    """Root of every error this project raises on purpose."""


class ConfigError(CoopError):
    """A scenario or command-line value is wrong.

    Attributes:
        field: dotted name of the offending field, e.g. ``robot[0].gains.K_R``.
        value: the value that was found.
        fix: one sentence that tells the user what to write instead.
    """

    def __init__(self, field: str, value: object, fix: str):
        self.field = field
        self.value = value
        self.fix = fix
        super().__init__(f"{field} = {value!r} is invalid: {fix}")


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

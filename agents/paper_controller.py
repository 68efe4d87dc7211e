"""The paper's controller-observer behind the controller interface: the built-in ``"paper"``.

:class:`PaperController` is :class:`agents.controller.ControllerObserver` (the law (11) with the
observer (13)-(14)) seen through :mod:`agents.controller_api`, with every optional part:

- ``step(t_s, q_rad, periods)``: one period of (11); the observer's update (13)-(14), which the
  torque does not need, waits for :meth:`prepare` (or the next step, whichever comes first), so
  the numbers are those of ControllerObserver.step bit for bit;
- ``recorded()``: qdot_hat (the observer's estimate) and q_d, what truth.npz records;
- ``diagnostics()``: q_hat, qdot_hat, z = q - q_hat, s_hat (6), r_hat (9), q_d and lambda_d,
  the DiagMsg's fields of the paper (:mod:`bus_schema.monitoring`);
- ``feedforward()``: (11) along the desired path (:mod:`agents.feedforward`);
- ``prepare(t_next_s)``: the observer's update, then the next step's table lookup.

It takes no controller_options: the paper's gains are the scenario's ``robots[i].gains``, and
its velocity source the scenario's ``velocity`` (``--velocity``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.controller import ControllerObserver, StepOutput
from agents.feedforward import feedforward_table

if TYPE_CHECKING:
    from coop.scenario import Scenario


class PaperController:
    """Law (11) + observer (13)-(14) of robot ``robot``; ``velocity`` overrides the scenario's
    velocity source (the in-process runner's ``oracle``, which only it can feed)."""

    def __init__(
        self, scenario: Scenario, robot: str, options: Mapping[str, Any], velocity: str | None = None
    ):
        if options:
            raise ValueError(
                f"the paper's controller takes no options (got {', '.join(options)}): its gains are "
                "robots[i].gains, its velocity source the scenario's velocity"
            )
        self.observer = ControllerObserver(scenario, robot, velocity)
        self.period_s = self.observer.period_s
        self._out: StepOutput | None = None

    def step(
        self, t_s: float, q_rad: np.ndarray, periods: int = 1, qdot_true_rad_s: np.ndarray | None = None
    ) -> np.ndarray:
        """tau (11) [N m] at t [s] from q [rad]; ``qdot_true_rad_s`` feeds the oracle only."""
        out = self._out = self.observer.step(t_s, q_rad, qdot_true_rad_s, periods, True)  # deferred update
        return out.tau

    def recorded(self) -> tuple[np.ndarray, np.ndarray]:
        out = self._out
        return out.qdot_hat, out.q_d  # type: ignore[union-attr]  # after a step

    def diagnostics(self) -> dict[str, np.ndarray]:
        out = self._out
        assert out is not None, "diagnostics() before the first step"
        return {
            "q_hat": out.q_hat,
            "qdot_hat": out.qdot_hat,
            "z": out.z,
            "s": out.s_hat,
            "r": out.r_hat,
            "q_d": out.q_d,
            "lambda_d": out.lambda_d,
        }

    def prepare(self, t_next_s: float) -> None:
        self.observer.complete()
        self.observer.prepare(t_next_s)

    def feedforward(self) -> np.ndarray:
        return feedforward_table(self.observer)

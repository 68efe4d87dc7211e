"""The paper's controller-observer behind the controller interface: the built-in ``"paper"``.

:class:`PaperController` is :class:`agents.controller.ControllerObserver` (the law (11) with the
observer (13)-(14)) seen through :mod:`agents.controller_api`, with every optional part:

- ``step(t_s, q_rad, periods)``: one period of (11), :meth:`ControllerObserver.torque`
  itself (no call between the agent and the law: the slot costs the paper nothing there); the
  observer's update (13)-(14), which the torque does not need, waits for ``prepare`` (or the
  next step, whichever comes first), so the numbers are ControllerObserver.step's bit for bit;
- ``recorded()``: qdot_hat (the observer's estimate) and q_d, what truth.npz records;
- ``diagnostics()``: q_hat, qdot_hat, z = q - q_hat, s_hat (6), r_hat (9), q_d and lambda_d,
  the DiagMsg's fields of the paper (:mod:`bus_schema.monitoring`);
- ``feedforward()``: (11) along the desired path (:mod:`agents.feedforward`);
- ``prepare(t_next_s)``: the observer's update, then the next step's table lookup
  (:meth:`ControllerObserver.advance`).

It takes no controller_options: the paper's gains are the scenario's ``robots[i].gains``, and
its velocity source the scenario's ``velocity`` (``--velocity``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.controller import ControllerObserver
from agents.feedforward import feedforward_table

if TYPE_CHECKING:
    from coop.scenario import Scenario


class PaperController(ControllerObserver):
    """Law (11) + observer (13)-(14) of robot ``robot``; ``velocity`` overrides the scenario's
    velocity source (the in-process runner's ``oracle``, which only it can feed: ``step``'s
    ``qdot_true_rad_s``)."""

    def __init__(
        self, scenario: Scenario, robot: str, options: Mapping[str, Any], velocity: str | None = None
    ):
        if options:
            raise ValueError(
                f"the paper's controller takes no options (got {', '.join(options)}): its gains are "
                "robots[i].gains, its velocity source the scenario's velocity"
            )
        super().__init__(scenario, robot, velocity)

    # The interface's step and prepare are the law's own methods (this class is the observer).
    step = ControllerObserver.torque  # type: ignore[assignment]
    prepare = ControllerObserver.advance  # type: ignore[assignment]  # complete(), then prepare()

    def recorded(self) -> tuple[np.ndarray, np.ndarray]:
        out = self.last
        return out.qdot_hat, out.q_d  # type: ignore[union-attr]  # after a step

    def diagnostics(self) -> dict[str, np.ndarray]:
        out = self.last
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

    def feedforward(self) -> np.ndarray:
        return feedforward_table(self)

"""The three ways of getting the joint velocity the law needs, selected by one flag.

- ``observer``: the paper's observer (13)-(14) (see :mod:`agents.observer`).
- ``difference``: numerical differentiation, v_k = (q_k - q_{k-1}) / T, optionally through a
  first-order low-pass filter of cut-off f_c (discretized exactly: a = exp(-2 pi f_c T)).
- ``oracle``: the true joint velocity from the simulator. For evaluation only: it exists in
  process, never over the bus (an agent on the bus receives joint positions alone).

Each gives the law the same four signals: q_hat, qdot_hat, qdot_o and z. ``periods`` is the
number of control periods since the last measurement processed (1, except for a real-time
agent that skipped to the newest state). Without an observer,
q_hat = q and z = 0, so (8) gives qdot_o = qdot_hat.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

from agents.observer import Observer
from coop.errors import ConfigError

VARIANTS = ("observer", "difference", "oracle")


class Estimate(NamedTuple):
    """What a velocity source gives the law at one step (rad, rad/s)."""

    q_hat: np.ndarray
    qdot_hat: np.ndarray
    qdot_o: np.ndarray
    z: np.ndarray


class VelocitySource(Protocol):
    """What the law asks of its velocity source, at each step: an :class:`Estimate` from the
    measured q (``qdot_true`` only for the oracle), then, once the law has computed the
    reference acceleration qddot_r_hat, the update of its own state. The observer, the
    difference and the oracle are the three kinds."""

    def estimate(self, q: np.ndarray, qdot_true: np.ndarray | None = None, periods: int = 1) -> Estimate: ...

    def update(self, qddot_r_hat: np.ndarray, periods: int = 1) -> None: ...

    def skip(self, dq_d: np.ndarray, dqdot_d: np.ndarray) -> None: ...


class ObserverVelocity:
    """The paper's observer: (13)-(14), with (8) for qdot_o."""

    def __init__(self, q0, Lambda: float, k_d: float, period_s: float):
        self.observer = Observer(q0, Lambda, k_d, period_s)
        self.Lambda = float(Lambda)
        self._last: Estimate | None = None

    def estimate(self, q, qdot_true=None, periods: int = 1) -> Estimate:
        z, qdot_hat = self.observer.outputs(q)
        # q_hat itself, not a copy: the observer's update replaces it, never writes into it.
        self._last = Estimate(self.observer.q_hat, qdot_hat, qdot_hat - self.Lambda * z, z)
        return self._last

    def update(self, qddot_r_hat, periods: int = 1) -> None:
        e = self._last
        assert e is not None, "estimate() comes before update() at every step"
        self.observer.update(e.z, e.qdot_hat, qddot_r_hat, periods)

    def skip(self, dq_d: np.ndarray, dqdot_d: np.ndarray) -> None:
        """No measurement came for some periods: carry the observer's state along the desired
        path's change over them, dq_d [rad] and dqdot_d [rad/s] (:meth:`Observer.skip`)."""
        self.observer.skip(dq_d, dqdot_d)


class DifferenceVelocity:
    """Backward difference of the measured q, with an optional first-order low-pass filter."""

    def __init__(self, q0, period_s: float, filter_cutoff_hz: float = 0.0):
        self.period_s = float(period_s)
        self.alpha = float(np.exp(-2 * np.pi * filter_cutoff_hz * period_s)) if filter_cutoff_hz > 0 else 0.0
        self.q_prev = np.array(q0, dtype=float)
        self.v = np.zeros_like(self.q_prev)

    def estimate(self, q, qdot_true=None, periods: int = 1) -> Estimate:
        raw = (q - self.q_prev) / (self.period_s * periods)
        self.q_prev = np.array(q, dtype=float)
        self.v = self.alpha * self.v + (1.0 - self.alpha) * raw
        zero = np.zeros_like(self.v)
        return Estimate(self.q_prev.copy(), self.v.copy(), self.v.copy(), zero)

    def update(self, qddot_r_hat, periods: int = 1) -> None:
        pass

    def skip(self, dq_d, dqdot_d) -> None:
        pass  # a difference over the gap needs no prediction: estimate() divides by it


class OracleVelocity:
    """The simulator's true joint velocity (in-process evaluation only)."""

    def estimate(self, q, qdot_true=None, periods: int = 1) -> Estimate:
        if qdot_true is None:
            raise ConfigError(
                "velocity",
                "oracle",
                "the oracle needs the true velocity, which "
                "only the in-process transport has: use --transport inproc",
            )
        v = np.array(qdot_true, dtype=float)
        return Estimate(np.array(q, dtype=float), v, v.copy(), np.zeros_like(v))

    def update(self, qddot_r_hat, periods: int = 1) -> None:
        pass

    def skip(self, dq_d, dqdot_d) -> None:
        pass


def make_velocity_source(
    variant: str, q0, Lambda: float, k_d: float, period_s: float, filter_cutoff_hz: float = 0.0
):
    """The velocity source named ``variant`` (one of :data:`VARIANTS`)."""
    if variant == "observer":
        return ObserverVelocity(q0, Lambda, k_d, period_s)
    if variant == "difference":
        return DifferenceVelocity(q0, period_s, filter_cutoff_hz)
    if variant == "oracle":
        return OracleVelocity()
    raise ConfigError("velocity", variant, f"choose one of {', '.join(VARIANTS)}")

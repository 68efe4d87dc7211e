"""An agent as a message handler: a StateMsg in, a TorqueMsg and a DiagMsg out.

This is the part of an agent that both transports run: in process, the plant loop calls
:meth:`AgentNode.on_state` directly; over Zenoh, the agent process calls it from its subscriber.
So the numbers cannot depend on the transport.

The node runs the robot's controller (``robots[i].controller``, :mod:`agents.controller_api`),
the paper's :class:`agents.paper_controller.PaperController` unless the scenario names another,
and uses of it what the class has: ``periods``, sensor readings, ``recorded()``,
``diagnostics()``, ``prepare()`` and, in real time, ``feedforward()``.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from agents.builtin_controllers import BUILT_IN
from agents.controller import initial_joint_positions
from agents.controller_api import step_keywords
from agents.controller_loader import check_feedforward, construct, field_of, load_class
from agents.feedforward import Horizon
from agents.paper_controller import PaperController
from bus_schema import DiagMsg, StateMsg, TorqueMsg
from coop import models

if TYPE_CHECKING:
    from coop.scenario import Scenario


class AgentNode:
    """Robot ``robot_name``'s controller behind the bus messages.

    ``scenario`` is the whole scenario (for the field ``robots[i].controller`` of an error);
    the controller is constructed on its own part only (:func:`agents.controller_loader.own_part`).
    """

    def __init__(
        self, scenario: Scenario, robot_name: str, velocity: str | None = None, horizon: bool = False
    ):
        """``velocity``: the paper's velocity source, if not the scenario's (in process:
        ``oracle``). ``horizon``: send with each torque the feedforward's change over the next
        periods (:mod:`agents.feedforward`), for a plant that runs on the wall clock."""
        self.name = robot_name
        spec = scenario.robot(robot_name).controller
        field = field_of(scenario, robot_name)
        cls = load_class(spec, robot_name, field)
        # The paper's velocity source may be the caller's (in process: the oracle, which only
        # it can feed); other controllers read the scenario as they like.
        extra = {"velocity": velocity} if cls is PaperController and velocity is not None else {}
        c = self.controller = construct(cls, scenario, robot_name, field, spec, **extra)
        self.n = models.joint_count(scenario.robot(robot_name).model)
        self._shape = (self.n,)
        self.period_s = float(scenario.control_period_s)
        self._step = c.step
        self._periods, sensor_kws = step_keywords(cls)
        self._sensors = tuple(zip(getattr(cls, "sensors", ()) or (), sensor_kws))
        self._truth = _takes(c.step, "qdot_true_rad_s")  # the paper's oracle, in process only
        # step(t_s, q_rad, periods, ...) and no sensors: periods passed by position, the cheapest call
        self._periods_third = not self._sensors and _third_is_periods(c.step)
        # A built-in's torques are its tests' business (tests/unit/test_agent_node.py); a
        # user's class is checked every step, as cheaply as it goes.
        self._check = spec not in BUILT_IN
        self._recorded, self._diagnostics, self._prepare = (
            m if callable(m := getattr(c, name, None)) else None
            for name in ("recorded", "diagnostics", "prepare")
        )
        self.last_seq: int | None = None
        self.horizon = None
        if horizon and callable(getattr(c, "feedforward", None)):
            self.horizon = Horizon(check_feedforward(c, scenario, robot_name, field, spec))
        self._horizon_seq: int | None = None  # seq of the last torque that carried one

    def on_state(
        self,
        msg: StateMsg,
        qdot_true: np.ndarray | None = None,
        diag: bool = True,
        defer: bool = False,
        readings: Mapping[str, np.ndarray] | None = None,
    ) -> tuple[TorqueMsg, DiagMsg | None]:
        """One control period from a (validated) state message; ``qdot_true`` only for the
        paper's oracle, ``readings`` the sensor readings the controller asked for (by name).

        The TorqueMsg carries what the plant records of the agent (``recorded()``); the
        DiagMsg is built only if ``diag`` (the dashboard takes one every few steps).
        ``defer``: unused, kept for callers (a controller's ``prepare`` is :meth:`prepare`).
        """
        start = time.perf_counter()
        periods = 1 if self.last_seq is None else max(1, msg.seq - self.last_seq)
        self.last_seq = msg.seq
        if self._periods_third and qdot_true is None:  # the paper's, and most: one test
            tau = self._step(msg.sim_time_s, msg.q, periods)
        else:
            tau = self._step_with(msg, periods, qdot_true, readings)
        if self._check:  # a user's class: what it returned is checked every step
            tau = self._checked(tau, msg.seq)
        rec = self._recorded
        qdot_hat, q_d = (None, None) if rec is None else rec()
        compute_s = time.perf_counter() - start
        # Our own arrays, fresh from the step: no need for __post_init__'s normalisation.
        ahead, stride = None, 0
        h = self.horizon
        if h is not None and (self._horizon_seq is None or msg.seq - self._horizon_seq >= h.stride):
            # Once a stride: the plant keeps the newest horizon, and the one of 9 steps ago
            # still reaches past its silence bound (agents.feedforward).
            ahead, stride, self._horizon_seq = h.ahead(msg.seq), h.stride, msg.seq
        torque = TorqueMsg._trusted(msg.seq, tau, compute_s, qdot_hat, q_d, ahead, stride)
        if not diag:
            return torque, None
        # Without diagnostics() a DiagMsg all the same: the dashboard pairs each truth with one.
        values = self._diagnostics() if self._diagnostics is not None else {}
        return torque, DiagMsg.from_named(msg.seq, msg.sim_time_s, values, compute_s)

    def _step_with(self, msg: StateMsg, periods: int, qdot_true, readings) -> np.ndarray:
        """The step of a class that takes sensor readings or no ``periods``, or the oracle's."""
        kwargs: dict = {"periods": periods} if self._periods else {}
        if qdot_true is not None and self._truth:
            kwargs["qdot_true_rad_s"] = qdot_true
        for name, kw in self._sensors:
            # the plant's reading rides in this robot's own state (bus_schema.StateMsg's field of
            # the keyword's name); ``readings`` may stand in for it
            value = readings.get(name) if readings is not None else getattr(msg, kw, None)
            if value is None:
                raise ValueError(
                    f"step {msg.seq}: no {name} reading of robot {self.name} came with the state"
                )
            kwargs[kw] = value
        return self._step(msg.sim_time_s, msg.q, **kwargs)

    def _checked(self, tau, seq: int) -> np.ndarray:
        if type(tau) is not np.ndarray or tau.dtype.char != "d":  # a list, float32, ...
            tau = np.asarray(tau, dtype=np.float64)
        if tau.shape != self._shape:
            raise ValueError(f"step {seq}: the controller returned shape {tau.shape}, not ({self.n},)")
        return tau

    def prepare(self, seq: int) -> None:
        """Let the controller do, off the path from state to torque, what step ``seq`` needs of
        time alone (the paper: its observer's update, and the next step's desired trajectory)."""
        if self._prepare is not None:
            self._prepare(seq * self.period_s)


def _third_is_periods(method) -> bool:
    try:
        params = list(inspect.signature(method).parameters.values())
    except (TypeError, ValueError):  # no signature to read: a C callable
        return False
    return (
        len(params) >= 3 and params[2].name == "periods" and params[2].kind is params[2].POSITIONAL_OR_KEYWORD
    )


def _takes(method, name: str) -> bool:
    try:
        return name in inspect.signature(method).parameters
    except (TypeError, ValueError):  # no signature to read: a C callable
        return False


def initial_poses(scenario: Scenario) -> dict[str, np.ndarray]:
    """Every robot's q_d(0) [rad]: where the plant places the arms, at rest, before the run
    (handed to :class:`plant.loop.PlantLoop`, which knows no agent code)."""
    return {r.name: initial_joint_positions(scenario, r.name) for r in scenario.robots}

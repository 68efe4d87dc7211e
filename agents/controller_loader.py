"""From ``robots[i].controller`` to a running controller, and the start-up check of every choice.

A robot's ``controller`` is a built-in name (:mod:`agents.builtin_controllers`),
``"package.module:Class"`` (importable in the agent's Python) or ``"path/to/file.py:Class"``
(made absolute by the scenario loader, :mod:`coop.scenario.controller_choice`). Every wrong
choice raises :class:`coop.errors.ConfigError` on the field ``robots[i].controller`` with one
sentence naming the robot and the fix: an unknown name, a module or file not found, an import
error (with the module's own first error line), no such class, a constructor that fails, or a
first ``step`` on the initial pose that returns the wrong shape, a non-finite value, or raises;
and a class that asks for a sensor reading the robot has no sensor for (:func:`check_sensors`,
on the field ``robots[i].force_sensor``).

Loading a module or a file runs its code with the agent's rights (SAFETY.md).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import importlib.util
import inspect
import sys
import traceback
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.builtin_controllers import BUILT_IN
from agents.controller_api import SENSORS, initial_pose, step_keywords
from bus_schema import DiagMsg
from coop import models
from coop.errors import ConfigError

if TYPE_CHECKING:
    from coop.scenario import Scenario


def own_part(scenario: Scenario, robot: str) -> Scenario:
    """The scenario with only ``robot`` in it: the agent must not know the other robots, only
    how many fingers hold the object (l, for its share of the weight)."""
    return dataclasses.replace(scenario, robots=(scenario.robot(robot),), fingers=scenario.finger_count)


def field_of(scenario: Scenario, robot: str) -> str:
    """``robots[i].controller`` of robot ``robot`` of the whole ``scenario``."""
    return f"robots[{scenario.robot_names.index(robot)}].controller"


class _Refusal:
    """Raises the ConfigError of one robot's choice: ``refuse(what, fix)``."""

    def __init__(self, field: str, spec: str, robot: str):
        self.field, self.spec, self.robot = field, spec, robot

    def __call__(self, what: str, fix: str) -> ConfigError:
        return ConfigError(self.field, self.spec, f"robot {self.robot}: {what}; {fix}")


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__


def _where(error: BaseException, path: str | None) -> str:
    """' (line N of FILE)' of the deepest frame of ``error`` in ``path`` (or the deepest)."""
    if isinstance(error, SyntaxError) and error.lineno:
        return f" (line {error.lineno} of {Path(error.filename or '?').name})"
    frames = traceback.extract_tb(error.__traceback__)
    mine = [f for f in frames if path is None or Path(f.filename) == Path(path)] or frames[-1:]
    return f" (line {mine[-1].lineno} of {Path(mine[-1].filename).name})" if mine else ""


def _import_file(path: Path, refuse: _Refusal):
    if not path.is_file():
        raise refuse(
            f"there is no file {path}",
            "give a path relative to the scenario file's folder (on the command line: to the current "
            "directory) of a Python file, as 'path/to/file.py:Class'",
        )
    name = f"coop_controller_{path.stem}_{hashlib.sha1(str(path).encode()).hexdigest()[:8]}"
    if name in sys.modules:  # two robots, one file: one module
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise refuse(f"{path} cannot be loaded as a Python module", "give a .py file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # before running it, as an import does (dataclasses need it)
    try:
        spec.loader.exec_module(module)
    except Exception as error:
        del sys.modules[name]
        raise refuse(
            f"importing {path.name} failed: {_first_line(error)}{_where(error, str(path))}", "fix that file"
        ) from None
    return module


def _import_module(dotted: str, refuse: _Refusal):
    try:
        return importlib.import_module(dotted)
    except ModuleNotFoundError as error:
        missing = error.name or ""
        if missing and (dotted == missing or dotted.startswith(missing + ".")):
            raise refuse(
                f"there is no module {dotted!r} in this Python ({_first_line(error)})",
                "install it, add its folder to PYTHONPATH, or give a file as 'path/to/file.py:Class'",
            ) from None
        raise refuse(
            f"importing {dotted} failed: {_first_line(error)}{_where(error, None)}", "fix that module"
        ) from None
    except Exception as error:
        file = getattr(sys.modules.get(dotted), "__file__", None)
        raise refuse(
            f"importing {dotted} failed: {_first_line(error)}{_where(error, file)}", "fix that module"
        ) from None


def load_class(spec: str, robot: str, field: str) -> type:
    """The class ``spec`` names (module docstring), checked to have a ``step`` method."""
    refuse = _Refusal(field, spec, robot)
    source = spec
    if ":" not in spec:
        if spec not in BUILT_IN:
            raise refuse(
                f"there is no built-in controller {spec!r}",
                f"use one of {', '.join(BUILT_IN)}, or 'package.module:Class', or 'path/to/file.py:Class'",
            )
        source = BUILT_IN[spec]
    where, _, cls_name = source.rpartition(":")
    if not where or not cls_name.isidentifier():
        raise refuse("that is not 'module:Class' nor 'file.py:Class'", "write the class name after a colon")
    if where.endswith(".py"):
        module = _import_file(Path(where), refuse)
    else:
        module = _import_module(where, refuse)
    cls = getattr(module, cls_name, None)
    if cls is None:
        classes = sorted(n for n, v in vars(module).items() if inspect.isclass(v) and not n.startswith("_"))
        listed = f" (it defines {', '.join(classes)})" if classes else ""
        raise refuse(f"{where} has no class {cls_name}", f"name a class defined in it{listed}")
    if not inspect.isclass(cls):
        raise refuse(f"{where}:{cls_name} is a {type(cls).__name__}, not a class", "name a class")
    if not callable(getattr(cls, "step", None)):
        raise refuse(f"{cls_name} has no step method", "give it step(self, t_s, q_rad) returning n torques")
    unknown = [s for s in (getattr(cls, "sensors", ()) or ()) if s not in SENSORS]
    if unknown:
        raise refuse(
            f"{cls_name}.sensors asks for {', '.join(map(repr, unknown))}",
            f"ask only for sensors this project has: {', '.join(SENSORS)}",
        )
    return cls


def construct(cls: type, scenario: Scenario, robot: str, field: str, spec: str, **extra: Any):
    """``cls(scenario, robot, options)`` on the agent's own part of the scenario (``extra``:
    keywords of a built-in, such as the paper's velocity source)."""
    mine = own_part(scenario, robot)
    options = dict(scenario.robot(robot).controller_options)
    try:
        return cls(mine, robot, options, **extra)
    except Exception as error:
        raise _Refusal(field, spec, robot)(
            f"{cls.__name__}(scenario, robot, options) raised {_first_line(error)}{_where(error, None)}",
            f"fix the class or {field}_options",
        ) from None


def _torque(value: Any, n: int, what: str, refuse: _Refusal) -> np.ndarray:
    try:
        tau = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise refuse(f"{what} returned a {type(value).__name__}", f"return {n} joint torques [N m]") from None
    if tau.shape != (n,):
        raise refuse(f"{what} returned shape {tau.shape}", f"return {n} joint torques [N m], one per joint")
    if not np.isfinite(tau).all():
        raise refuse(f"{what} returned {tau.tolist()}", "return finite torques")
    return tau


def first_step(controller: Any, scenario: Scenario, robot: str, field: str, spec: str) -> None:
    """One ``step(0.0, q0)`` on the initial pose, its shape and values checked, and its
    diagnostics() and recorded() if the class has them."""
    refuse = _Refusal(field, spec, robot)
    q0 = initial_pose(scenario, robot)
    q0.flags.writeable = False
    takes_periods, sensor_kws = step_keywords(type(controller))
    kwargs: dict[str, Any] = {kw: np.zeros(3) for kw in sensor_kws}
    if takes_periods:
        kwargs["periods"] = 1
    name = type(controller).__name__
    what = f"the first {name}.step(0.0, q0) on the initial pose"
    try:
        out = controller.step(0.0, q0, **kwargs)
    except Exception as error:
        raise refuse(f"{what} raised {_first_line(error)}{_where(error, None)}", "fix the step") from None
    _torque(out, len(q0), what, refuse)
    for method in ("diagnostics", "recorded"):
        if not callable(getattr(controller, method, None)):
            continue
        try:
            got = getattr(controller, method)()
            if method == "diagnostics":
                DiagMsg.from_named(0, 0.0, got, 0.0)  # what the message refuses, refused now
            elif not (isinstance(got, tuple) and len(got) == 2) or any(
                v is not None and np.shape(v) != (len(q0),) for v in got
            ):
                raise ValueError(f"returned {got!r}, not (qdot_hat or None, q_d or None) of {len(q0)} each")
        except Exception as error:
            raise refuse(f"{name}.{method}() after the first step: {_first_line(error)}", "fix it") from None
    if callable(getattr(controller, "feedforward", None)):
        check_feedforward(controller, scenario, robot, field, spec)


def check_feedforward(controller: Any, scenario: Scenario, robot: str, field: str, spec: str) -> np.ndarray:
    """``feedforward()``'s table, (n_steps + 1, n) finite torques [N m], or the refusal."""
    refuse = _Refusal(field, spec, robot)
    name, n = type(controller).__name__, models.joint_count(scenario.robot(robot).model)
    try:
        table = np.asarray(controller.feedforward(), dtype=float)
    except Exception as error:
        raise refuse(f"{name}.feedforward() raised {_first_line(error)}", "fix it") from None
    want = (scenario.n_steps + 1, n)
    if table.shape != want:
        raise refuse(
            f"{name}.feedforward() returned shape {table.shape}",
            f"return {want}, the torque at every t_k = k T",
        )
    if not np.isfinite(table).all():
        raise refuse(f"{name}.feedforward() returned non-finite torques", "return finite ones")
    return table


#: Sensor name (a class's ``sensors``) -> the robot's field that says it has that sensor.
SENSOR_FIELDS = {"wrist_force": "force_sensor"}


def check_sensors(cls: type, scenario: Scenario, robot: str) -> None:
    """Refuse a class that asks for a reading this robot's scenario gives it no sensor for."""
    i = scenario.robot_names.index(robot)
    spec = scenario.robot(robot)
    for sensor in getattr(cls, "sensors", ()) or ():
        name = SENSOR_FIELDS[sensor]
        if not getattr(spec, name):
            raise ConfigError(
                f"robots[{i}].{name}",
                getattr(spec, name),
                f"robot {robot}: its controller {spec.controller!r} reads the {sensor} sensor, which this "
                f"robot does not have; set robots[{i}].{name} = true (--set 'robots[{i}].{name}=true'), "
                "or choose a controller that needs no sensor",
            )


def check(scenario: Scenario, robot: str, built_in_too: bool = False) -> type:
    """The start-up check of ``robot``'s choice (module docstring); returns its class.

    A built-in is only looked up unless ``built_in_too``: the test suite checks each
    (tests/unit/test_controller_loader.py), and constructing the paper's costs its tables.
    """
    spec = scenario.robot(robot).controller
    field = field_of(scenario, robot)
    cls = load_class(spec, robot, field)
    check_sensors(cls, scenario, robot)
    if spec in BUILT_IN and not built_in_too:
        return cls
    first_step(construct(cls, scenario, robot, field, spec), scenario, robot, field, spec)
    return cls


def check_all(scenario: Scenario) -> None:
    """:func:`check` of every robot of ``scenario``: what ``coop run`` does before the run."""
    for r in scenario.robot_names:
        check(scenario, r)

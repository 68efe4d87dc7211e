"""What each command asks for, as frozen dataclasses: parsed once by the CLI, checked once here.

The ``coop`` command (:mod:`coop.cli`) turns its flags into one of these and nothing below
it sees a flag: the launcher takes a :class:`RunOptions`, and each process's entry point its
own options (:func:`plant.process.main`, :func:`agents.process.main`,
:func:`dashboards.process.main`). Each ``validate(scenario)`` holds every check that needs
more than one flag or the scenario, and stops with one :class:`~coop.errors.ConfigError`
naming the flag and the fix; as dm_control's ``rl/control.py`` refuses incompatible timing
arguments in one place, the oracle check is :func:`check_bus_velocity`, and nowhere else.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from bus_schema import keys
from coop.errors import ConfigError
from coop.results.rundir import check_out_dir, default_out_dir
from coop.runtime import cpu_latency, rt_priority
from coop.runtime.netfault import NetFaults, NetOptions
from coop.runtime.session import Endpoints, check_port
from coop.scenario.overrides import ScenarioOptions

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: Default wait for the other roles to appear on the bus [s].
STARTUP_TIMEOUT_S = 30.0
#: The dashboard's viewers (:mod:`dashboards.viewer`).
VIEWERS = ("spawn", "web", "none")


def check_seconds(flag: str, value: float, zero_ok: bool = False) -> None:
    """A time flag: a finite number of seconds, > 0 (or >= 0 with ``zero_ok``)."""
    if not (math.isfinite(value) and (value >= 0 if zero_ok else value > 0)):  # NaN and inf included
        raise ConfigError(flag, value, f"give {'0 or ' if zero_ok else ''}a positive number of seconds")


def check_bus_velocity(scenario: Scenario) -> None:
    """The oracle needs the simulator's true velocity, which never goes over the bus."""
    if scenario.velocity == "oracle":
        raise ConfigError(
            "--velocity",
            "oracle",
            "the oracle exists only with --transport inproc: the true velocity never goes over the bus",
        )


def default_viewer() -> str:
    """``spawn`` where a display exists (DISPLAY or WAYLAND_DISPLAY set), else ``none``."""
    return "spawn" if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") else "none"


def check_viewer(viewer: str | None) -> str:
    """The viewer to use; ConfigError for a name not in VIEWERS or spawn without a display."""
    viewer = viewer or default_viewer()
    if viewer not in VIEWERS:
        raise ConfigError("--viewer", viewer, f"use one of {', '.join(VIEWERS)}")
    if viewer == "spawn" and default_viewer() != "spawn":
        raise ConfigError(
            "--viewer", viewer, "there is no display (DISPLAY is unset): use --viewer web or --viewer none"
        )
    return viewer


def _resolve_cpu_dma_latency(options) -> None:
    """A frozen options' ``cpu_dma_latency`` not given becomes its mode's default."""
    object.__setattr__(options, "cpu_dma_latency", cpu_latency.resolve(options.cpu_dma_latency, options.mode))


#: TruthMsg stride of ``coop plant`` run by hand [steps] (100 Hz at 1 kHz).
TRUTH_EVERY = 10
#: ... and of the plant ``coop run`` starts [steps]: 20 Hz at 1 kHz, the live view's rate
#: (dashboards.live.LIVE_HZ); the recording gets every step from truth.npz at the end. Five
#: times fewer TruthMsgs and DiagMsgs cut the dashboard's CPU in the loop from 68 to 24 µs a
#: step (short scenario, real time, --viewer none, 2026-12-21, BENCHMARKS.md).
RUN_TRUTH_EVERY = 50


#: Lockstep's default --timeout [s]: how long the plant waits for a torque before it calls the
#: agent hung. A dead agent is seen at once (its liveliness token), so this bound only has to
#: catch a frozen one, and it must not catch a slow host: at normal scheduling on a 2-core host
#: at load 25-50, steps of the paper waited more than the former 1 s and the run stopped on a
#: fault (2026-12-24, a491753; BENCHMARKS.md "lockstep at normal scheduling").
LOCKSTEP_TIMEOUT_S = 10.0


@dataclass(frozen=True, kw_only=True)
class Timing:
    """The plant's exchange settings and the real-time ones, shared by run and plant.

    Attributes:
        mode: "lockstep" (the plant waits for every torque) or "realtime" (wall clock).
        timeout: lockstep: a torque missing after this long is a fault [s].
        deadline: realtime: torque k is due this long after step k starts [s]; None: T / 2.
        truth_every: publish the truth every this many steps (0: never).
        duration: stop after this much sim time [s]; None: the whole scenario.
        rt_priority: SCHED_FIFO priority; None: the default of ``mode``
            (:func:`coop.runtime.rt_priority.default_priority`: 20 in real time, none in lockstep).
        cpu_dma_latency: CPU wake-up latency bound [µs]; None: left to the OS; not given
            (:data:`~coop.runtime.cpu_latency.MODE_DEFAULT`): the default of ``mode``, 0 in real
            time and None in lockstep, resolved when the options are made.
        plant_slip: realtime: "pause" (a plant that wakes more than a period late pauses
            the simulated world, :mod:`plant.period_clock`) or "catch-up" (strict wall clock:
            the missed periods run back to back on held torques).
    """

    mode: str = "lockstep"
    timeout: float = LOCKSTEP_TIMEOUT_S
    deadline: float | None = None
    truth_every: int = TRUTH_EVERY
    duration: float | None = None
    rt_priority: int | None = None
    cpu_dma_latency: int | None = cpu_latency.MODE_DEFAULT
    plant_slip: str = "pause"

    def __post_init__(self) -> None:
        _resolve_cpu_dma_latency(self)

    @property
    def priority(self) -> int:
        """The SCHED_FIFO priority asked for (0: normal scheduling)."""
        return rt_priority.requested(self.rt_priority, self.mode)

    def check_timing(self, scenario: Scenario) -> None:
        """--duration, --timeout, --deadline, --truth-every and --rt-priority against the
        scenario's control period T; ConfigError naming the first wrong one."""
        T = scenario.control_period_s
        if self.duration is not None and not (math.isfinite(self.duration) and self.duration >= T - 1e-12):
            raise ConfigError(
                "--duration",
                self.duration,
                f"give a positive number of seconds, at least one control period ({T:g} s)",
            )
        check_seconds("--timeout", self.timeout)
        if self.deadline is not None and not (math.isfinite(self.deadline) and 0 < self.deadline < T):
            raise ConfigError(
                "--deadline",
                self.deadline,
                f"give a number of seconds above 0 and below the control period ({T:g} s): the plant "
                "steps the physics between the deadline and the next period",
            )
        if self.truth_every < 0:
            raise ConfigError("--truth-every", self.truth_every, "give 0 (never) or a step count")
        _ = self.priority  # a bad --rt-priority stops here, before any process starts

    def check_deadline(self) -> None:
        """``--deadline`` is real time's: in lockstep the plant waits for every torque (up to
        ``--timeout``), so a deadline has no meaning there and is refused, not ignored."""
        if self.deadline is not None and self.mode != "realtime":
            raise ConfigError(
                "--deadline",
                self.deadline,
                "it is the torque deadline of --mode realtime: add --mode realtime, or leave it "
                "out in lockstep, where the plant waits for every torque up to --timeout",
            )


@dataclass(frozen=True, kw_only=True)
class RunOptions(Timing):
    """``coop run``: one experiment, in process or as processes over Zenoh."""

    truth_every: int = RUN_TRUTH_EVERY

    scenario: ScenarioOptions = field(default_factory=ScenarioOptions)
    transport: str = "zenoh"
    out: str | None = None
    no_progress: bool = False
    port: int | None = None
    no_dashboard: bool = False
    viewer: str | None = None
    linger: float = 0.0
    access_control: bool = False
    tls: bool = False
    net: NetOptions = field(default_factory=NetOptions)

    def validate(self, scenario: Scenario, out: Path | None = None) -> NetFaults | None:
        """Every check of ``coop run`` that can be made before a process starts or a file is
        written, the run directory ``out`` included (None: the default one); the network faults.

        The launcher starts nothing before this has passed, so a refused value costs no process
        and leaves no run directory (issue 32)."""
        if self.transport != "inproc":
            check_bus_velocity(scenario)
        self.check_timing(scenario)
        check_out_dir(out if out is not None else Path(self.out or default_out_dir(scenario.name)))
        check_seconds("--linger", self.linger, zero_ok=True)
        if self.linger and self.viewer != "web":
            raise ConfigError("--linger", self.linger, "it keeps the web viewer up: add --viewer web")
        if self.viewer and (self.transport == "inproc" or self.no_dashboard):
            raise ConfigError(
                "--viewer",
                self.viewer,
                "the viewer is the dashboard's: it needs --transport zenoh and no --no-dashboard",
            )
        self.check_deadline()
        if self.transport != "inproc":
            if self.port is not None:
                check_port(self.port)
            if not self.no_dashboard and self.viewer:
                check_viewer(self.viewer)
            return self.net.faults(self.mode)
        if self.mode != "lockstep":
            raise ConfigError("--mode", self.mode, "real time needs --transport zenoh")
        if self.net.requested:
            raise ConfigError(
                "--net-loss/--net-delay-ms/--net-jitter-ms",
                "set",
                "network faults are injected in the bus layer: they need --transport zenoh",
            )
        if self.access_control or self.tls:
            raise ConfigError(
                "--access-control/--tls",
                True,
                "access control and TLS are the bus's: they need --transport zenoh",
            )
        return None


@dataclass(frozen=True, kw_only=True)
class RoleOptions:
    """What every process of a distributed run takes (``coop plant|agent|dashboard``).

    Attributes:
        scenario: the scenario and its overrides.
        run: run id shared by every role of one experiment (the key namespace).
        startup_timeout: give up if the other roles are not on the bus after this long [s].
        endpoints: how to reach the bus.
    """

    scenario: ScenarioOptions = field(default_factory=ScenarioOptions)
    run: str
    startup_timeout: float = STARTUP_TIMEOUT_S
    endpoints: Endpoints = field(default_factory=Endpoints)

    def check_run(self) -> None:
        """The run id must be a key chunk (:func:`bus_schema.keys.check_name`), the start-up
        timeout a number of seconds, the endpoints well formed (:meth:`Endpoints.check`):
        every role checks them before its slow start-up (MuJoCo, Pinocchio, Rerun)."""
        keys.check_name("run", self.run)
        check_seconds("--startup-timeout", self.startup_timeout)
        self.endpoints.check()


@dataclass(frozen=True, kw_only=True)
class PlantOptions(Timing, RoleOptions):
    """``coop plant``: the simulation, which writes the run directory ``out``.

    Attributes:
        await_dashboard: before the first step, wait this long for a dashboard that is
            ready to record [s]; 0: start as soon as the agents are there. ``coop run``
            asks for it when it starts a dashboard, so the live view starts at t = 0 instead
            of catching up on a backlog (issue 10, item 7). A dashboard that does not come
            in time is left to join late: it is a monitor, never part of the loop.
    """

    out: str | None = None
    net: NetOptions = field(default_factory=NetOptions)
    await_dashboard: float = 0.0

    def validate(self, scenario: Scenario) -> NetFaults | None:
        """The plant's checks; returns its network faults (None: off)."""
        check_bus_velocity(scenario)
        self.check_deadline()
        self.check_timing(scenario)
        if not (math.isfinite(self.await_dashboard) and self.await_dashboard >= 0):  # NaN included
            raise ConfigError(
                "--await-dashboard", self.await_dashboard, "give 0 (do not wait) or a number of seconds"
            )
        self.check_run()
        check_out_dir(Path(self.out or default_out_dir(scenario.name)))  # written at the end of the run
        return self.net.faults(self.mode)


@dataclass(frozen=True, kw_only=True)
class AgentOptions(RoleOptions):
    """``coop agent``: one robot's controller-observer.

    Attributes:
        robot: the robot's name in the scenario.
        mode: "realtime": compute on the newest state only, skipping stale ones.
        diag_every: publish a DiagMsg every this many steps.
    """

    robot: str
    mode: str = "lockstep"
    diag_every: int = 10
    rt_priority: int | None = None
    cpu_dma_latency: int | None = cpu_latency.MODE_DEFAULT
    net: NetOptions = field(default_factory=NetOptions)

    def __post_init__(self) -> None:
        _resolve_cpu_dma_latency(self)

    def validate(self, scenario: Scenario) -> NetFaults | None:
        """The agent's checks, all before any session opens; returns its network faults."""
        self.check_run()
        scenario.robot(keys.check_name("robot", self.robot))  # ConfigError naming the valid robots
        if self.diag_every < 1:
            raise ConfigError("--diag-every", self.diag_every, "give a step count >= 1")
        check_bus_velocity(scenario)
        return self.net.faults(self.mode)


@dataclass(frozen=True, kw_only=True)
class DashboardOptions(RoleOptions):
    """``coop dashboard``: watches the run and records it with Rerun.

    Attributes:
        out: directory of recording.rrd and dashboard.json.
        viewer: "spawn", "web" or "none"; None: spawn where a display exists.
        web_port: --viewer web: HTTP port of the web viewer; None: a free one.
        linger: --viewer web: keep serving this long after the end of the run [s].
    """

    out: str | None = None
    viewer: str | None = None
    web_port: int | None = None
    linger: float = 0.0

    def validate(self, scenario: Scenario) -> str:
        """The dashboard's checks; returns the viewer to use."""
        self.check_run()
        viewer = check_viewer(self.viewer)
        check_seconds("--linger", self.linger, zero_ok=True)
        check_out_dir(Path(self.out or default_out_dir(scenario.name)))
        return viewer

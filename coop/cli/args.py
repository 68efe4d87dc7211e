"""Every flag of the ``coop`` command, and the typed options it turns them into.

The flags are the command line's contract: their names never change. Each ``*_options``
function reads a parsed ``argparse.Namespace`` once and returns the frozen dataclass of
:mod:`coop.options`; nothing below the CLI ever sees a Namespace.
"""

from __future__ import annotations

import argparse
import dataclasses

from coop.options import (
    LOCKSTEP_TIMEOUT_S,
    STARTUP_TIMEOUT_S,
    AgentOptions,
    DashboardOptions,
    PlantOptions,
    RunOptions,
)
from coop.runtime import cpu_latency, rt_priority
from coop.runtime.netfault import NET_KINDS, NetOptions
from coop.runtime.session import SESSION_MODES, Endpoints
from coop.scenario.overrides import ScenarioOptions

MODES = ("lockstep", "realtime")


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario",
        default="paper",
        help="name of a bundled scenario (paper, short, three, ...) or path to a TOML file (default: paper)",
    )
    p.add_argument(
        "--velocity",
        choices=("observer", "difference", "oracle"),
        help="joint velocity source of the law (default: the scenario's)",
    )
    p.add_argument(
        "--control-period",
        type=float,
        metavar="S",
        help="control period [s] (default: the scenario's, 0.001)",
    )
    p.add_argument(
        "--physics-substeps",
        type=int,
        metavar="N",
        help="physics steps per control period (default: the scenario's; with "
        "--control-period, as many as keep the scenario's physics timestep)",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="FIELD=VALUE",
        help="change any scenario value, by its TOML field, e.g. "
        "--set 'robots[0].gains.K_R=[40, 40, 40]' (repeatable)",
    )
    p.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="stop after S seconds of sim time (the scenario itself is unchanged)",
    )
    p.add_argument(
        "--quantize",
        type=float,
        metavar="COUNTS_PER_DEG",
        help="encoder resolution, e.g. 200 as on the A255 (default: ideal)",
    )
    p.add_argument("--noise", type=float, metavar="RAD", help="encoder noise std [rad]")
    p.add_argument("--seed", type=int, help="seed of the encoder noise")
    p.add_argument(
        "--filter-cutoff",
        type=float,
        metavar="HZ",
        help="difference variant: first-order filter cut-off [Hz] (0: none)",
    )


def add_timing_arguments(p: argparse.ArgumentParser, truth_every: int) -> None:
    """The plant's exchange settings, shared by `coop run` and `coop plant` (``truth_every``:
    the default of --truth-every, coop.options.RUN_TRUTH_EVERY or TRUTH_EVERY)."""
    p.add_argument(
        "--timeout",
        type=float,
        default=LOCKSTEP_TIMEOUT_S,
        metavar="S",
        help=f"lockstep: a torque missing after S s is a fault (default {LOCKSTEP_TIMEOUT_S:g})",
    )
    p.add_argument(
        "--deadline",
        type=float,
        metavar="S",
        help="realtime: torque k is due S s after step k starts (default: half a period; "
        "refused in lockstep, where the plant waits for every torque)",
    )
    p.add_argument(
        "--truth-every",
        type=int,
        default=truth_every,
        metavar="STEPS",
        help=f"publish the truth for the dashboard every STEPS steps (default {truth_every}, 0: never)",
    )
    p.add_argument(
        "--plant-slip",
        choices=("pause", "catch-up"),
        default="pause",
        help="realtime: a plant that wakes more than a period late pauses the simulated world "
        "(pause, default) or runs the missed periods back to back on held torques (catch-up: "
        "a strict wall clock)",
    )


def add_realtime_arguments(p: argparse.ArgumentParser) -> None:
    """``--rt-priority`` (:mod:`coop.runtime.rt_priority`) and ``--cpu-dma-latency``
    (:mod:`coop.runtime.cpu_latency`)."""
    p.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help=f"run the plant and the agents under SCHED_FIFO priority N, 1-99 (default: "
        f"{rt_priority.DEFAULT_PRIORITY} in real time, normal scheduling in lockstep; 0: normal "
        "scheduling; in lockstep it changes no number, only the speed)",
    )
    p.add_argument(
        "--cpu-dma-latency",
        type=cpu_latency.parse,
        default=cpu_latency.MODE_DEFAULT,  # not a string: argparse does not parse it
        metavar="US|none",
        help="keep the CPUs' wake-up latency under US µs while the run lasts, through "
        f"{cpu_latency.PATH} (default: {cpu_latency.DEFAULT_US} in real time, no deep idle "
        "state; none in lockstep); none: leave it to the OS",
    )


def add_role_arguments(p: argparse.ArgumentParser) -> None:
    """--run, --startup-timeout and the endpoint flags (the scenario flags are added apart)."""
    p.add_argument(
        "--run",
        required=True,
        metavar="RUN_ID",
        help="run id shared by every role of one experiment (key namespace)",
    )
    p.add_argument(
        "--startup-timeout",
        type=float,
        default=STARTUP_TIMEOUT_S,
        metavar="S",
        help=f"give up if the other roles are not on the bus after S s (default {STARTUP_TIMEOUT_S:g})",
    )
    g = p.add_argument_group("zenoh")
    g.add_argument(
        "--zenoh-config",
        metavar="FILE",
        help="Zenoh config file (json5); --listen/--connect override its endpoints",
    )
    g.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable)",
    )
    g.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to connect to, e.g. tcp/plant-host:7447 (repeatable)",
    )
    g.add_argument(
        "--zenoh-mode", choices=SESSION_MODES, help="session mode (default: router if listening, else client)"
    )


def add_viewer_argument(p: argparse.ArgumentParser) -> None:
    """``--viewer``, shared by ``coop run`` and ``coop dashboard``."""
    p.add_argument(
        "--viewer",
        metavar="spawn|web|none",
        help="spawn: native Rerun viewer (default when a display exists); web: serve the "
        "web viewer and print its URL; none (default without a display). "
        "DIR/recording.rrd is written whatever the viewer",
    )


def add_dashboard_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``coop dashboard`` beyond the role's common ones."""
    p.add_argument(
        "--out",
        metavar="DIR",
        help="directory of recording.rrd and dashboard.json (default: runs/<scenario>-<time>)",
    )
    add_viewer_argument(p)
    p.add_argument(
        "--web-port",
        type=int,
        metavar="PORT",
        help="--viewer web: HTTP port of the web viewer on 127.0.0.1 (default: a free one)",
    )
    p.add_argument(
        "--linger",
        type=float,
        default=0.0,
        metavar="S",
        help="--viewer web: keep serving S s after the end of the run; Ctrl-C ends it early (default 0)",
    )


def add_net_arguments(p: argparse.ArgumentParser) -> None:
    """The network-fault flags (off by default; :mod:`coop.runtime.netfault`)."""
    g = p.add_argument_group("network faults (off by default; see coop/runtime/netfault.py)")
    g.add_argument(
        "--net-loss",
        type=float,
        default=0.0,
        metavar="P",
        help="drop each put on --net-keys with probability P, e.g. 0.01",
    )
    g.add_argument(
        "--net-delay-ms", type=float, default=0.0, metavar="MS", help="delay each put on --net-keys by MS ms"
    )
    g.add_argument(
        "--net-jitter-ms", type=float, default=0.0, metavar="MS", help="spread the delay uniformly by +-MS ms"
    )
    g.add_argument(
        "--net-keys", default="", metavar="KINDS", help=f"comma-separated kinds among {','.join(NET_KINDS)}"
    )
    g.add_argument("--net-seed", type=int, default=0, metavar="N", help="seed of the draws")


# --- Namespace -> options, once ---


def scenario_options(args: argparse.Namespace) -> ScenarioOptions:
    return ScenarioOptions(
        scenario=args.scenario,
        velocity=args.velocity,
        control_period=args.control_period,
        physics_substeps=args.physics_substeps,
        quantize=args.quantize,
        noise=args.noise,
        seed=args.seed,
        filter_cutoff=args.filter_cutoff,
        set=tuple(args.set or ()),
    )


def _net(args: argparse.Namespace) -> NetOptions:
    return NetOptions(
        loss=args.net_loss or 0.0,
        delay_ms=args.net_delay_ms or 0.0,
        jitter_ms=args.net_jitter_ms or 0.0,
        keys=args.net_keys or "",
        seed=args.net_seed or 0,
    )


def _role(args: argparse.Namespace) -> dict:
    return {
        "scenario": scenario_options(args),
        "run": args.run,
        "startup_timeout": args.startup_timeout,
        "endpoints": Endpoints(args.zenoh_config, tuple(args.listen), tuple(args.connect), args.zenoh_mode),
    }


def _options(cls, args: argparse.Namespace, **given):
    """``cls`` from the flags: each field not ``given`` is the flag of the same name (its dest)."""
    rest = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls) if f.name not in given}
    return cls(**given, **rest)


def run_options(args: argparse.Namespace) -> RunOptions:
    return _options(RunOptions, args, scenario=scenario_options(args), net=_net(args))


def plant_options(args: argparse.Namespace) -> PlantOptions:
    return _options(PlantOptions, args, **_role(args), net=_net(args))


def agent_options(args: argparse.Namespace) -> AgentOptions:
    return _options(AgentOptions, args, **_role(args), net=_net(args))


def dashboard_options(args: argparse.Namespace) -> DashboardOptions:
    return _options(DashboardOptions, args, **_role(args))

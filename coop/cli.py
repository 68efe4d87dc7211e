"""The ``coop`` command.

    coop run [--scenario paper] [--transport inproc] [--velocity observer] [--out DIR] ...
    coop plant --run RUN_ID --scenario S --out DIR --listen tcp/0.0.0.0:7447 [--mode realtime]
    coop agent --run RUN_ID --scenario S --robot a465 --connect tcp/PLANT_HOST:7447
    coop dashboard --run RUN_ID --scenario S --connect tcp/PLANT_HOST:7447
    coop --version          (also ``python -m coop ...``, see coop/__main__.py)

``coop run --transport zenoh`` (the default) starts the three roles as processes on this
host (:mod:`coop.launcher`); each role can also be started by hand, on any host.

A wrong argument or scenario value stops the program with one sentence naming the field and
the fix (exit status 2); it never ends in a traceback.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from pathlib import Path

from coop.errors import CoopError, ConfigError
from coop.scenarios import resolve_scenario_path  # also imported from here by study, benchmarks


#: Command-line flag (argparse dest) -> scenario field it overrides (see with_overrides).
OVERRIDES = {
    "velocity": "velocity",
    "control_period": "control_period_s",
    "physics_substeps": "physics_substeps",
    "quantize": "sensing__encoder_counts_per_deg",
    "noise": "sensing__noise_std_rad",
    "seed": "sensing__seed",
    "filter_cutoff": "difference__filter_cutoff_hz",
}


def load_with_overrides(args):
    """The scenario named by --scenario, with the command line's overrides applied."""
    from coop.scenario import load_scenario, with_overrides

    scenario = load_scenario(resolve_scenario_path(args.scenario))
    changes = dict(parse_set(item) for item in (getattr(args, "set", None) or []))
    changes.update({field: getattr(args, flag) for flag, field in OVERRIDES.items()
                    if getattr(args, flag, None) is not None})
    if getattr(args, "control_period", None) is not None and getattr(args, "physics_substeps", None) is None:
        # A new control period keeps the physics timestep: the contact model is tuned for it.
        changes["physics_substeps"] = max(1, round(args.control_period / scenario.physics_timestep_s))
    return with_overrides(scenario, **changes) if changes else scenario


def parse_set(item: str) -> tuple[str, object]:
    """``FIELD=VALUE`` of ``--set``: VALUE is a TOML value (``3``, ``0.5``, ``[40.0, 20.0, 40.0]``,
    ``"difference"``; a bare word is taken as a string)."""
    import tomllib

    field, eq, text = item.partition("=")
    if not eq or not field.strip():
        raise ConfigError("--set", item, "write FIELD=VALUE, e.g. --set robots[0].gains.k_d=10")
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    return field.strip(), value


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario", default="paper",
                   help="name of a bundled scenario (paper, short, three, ...) or path to a TOML file "
                        "(default: paper)")
    p.add_argument("--velocity", choices=("observer", "difference", "oracle"),
                   help="joint velocity source of the law (default: the scenario's)")
    p.add_argument("--control-period", type=float, metavar="S",
                   help="control period [s] (default: the scenario's, 0.001)")
    p.add_argument("--physics-substeps", type=int, metavar="N",
                   help="physics steps per control period (default: the scenario's; with "
                        "--control-period, as many as keep the scenario's physics timestep)")
    p.add_argument("--set", action="append", metavar="FIELD=VALUE",
                   help="change any scenario value, by its TOML field, e.g. "
                        "--set 'robots[0].gains.K_R=[40, 40, 40]' (repeatable)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="stop after S seconds of sim time (the scenario itself is unchanged)")
    p.add_argument("--quantize", type=float, metavar="COUNTS_PER_DEG",
                   help="encoder resolution, e.g. 200 as on the A255 (default: ideal)")
    p.add_argument("--noise", type=float, metavar="RAD", help="encoder noise std [rad]")
    p.add_argument("--seed", type=int, help="seed of the encoder noise")
    p.add_argument("--filter-cutoff", type=float, metavar="HZ",
                   help="difference variant: first-order filter cut-off [Hz] (0: none)")


def default_out_dir(scenario_name: str) -> Path:
    return Path("runs") / f"{scenario_name}-{time.strftime('%Y%m%d-%H%M%S')}"


class Progress:
    """A tqdm bar over sim time, with the real-time factor and the current phase."""

    def __init__(self, scenario, enabled: bool = True):
        from tqdm import tqdm

        self.scenario = scenario
        self.bar = tqdm(total=round(scenario.duration_s, 3), unit="s", disable=not enabled,
                        bar_format="{l_bar}{bar}| {n:.1f}/{total:.0f} s sim [{elapsed}<{remaining}{postfix}]")
        self.start = time.perf_counter()
        self.every = max(1, round(0.25 / scenario.control_period_s))

    def __call__(self, k: int, t: float) -> None:
        if k % self.every:
            return
        wall = time.perf_counter() - self.start
        self.bar.n = round(t, 3)
        self.bar.set_postfix_str(f"RTF {t / wall if wall > 0 else 0:.2f}, {self.scenario.phase_at(t).name}",
                                 refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.n = round(self.scenario.duration_s, 3)
        self.bar.close()


def cmd_run(args) -> int:
    scenario = load_with_overrides(args)
    out = Path(args.out) if args.out else default_out_dir(scenario.name)
    if scenario.velocity == "oracle" and args.transport != "inproc":
        raise ConfigError("--velocity", "oracle", "the oracle exists only with --transport inproc")
    if getattr(args, "viewer", None) and (args.transport == "inproc" or getattr(args, "no_dashboard", False)):
        raise ConfigError("--viewer", args.viewer, "the viewer is the dashboard's: it needs "
                                                   "--transport zenoh and no --no-dashboard")
    from coop import rt_priority

    rt_priority.requested(args)  # a bad --rt-priority stops here, before any process starts
    if args.transport != "inproc":
        from coop import launcher  # the distributed runtime

        return launcher.run_distributed(scenario, out, args)
    if args.mode != "lockstep":
        raise ConfigError("--mode", args.mode, "real time needs --transport zenoh")
    if any(getattr(args, f, 0) for f in ("net_loss", "net_delay_ms", "net_jitter_ms")):
        raise ConfigError("--net-loss/--net-delay-ms/--net-jitter-ms", "set", "network faults are "
                          "injected in the bus layer: they need --transport zenoh")
    if getattr(args, "access_control", False) or getattr(args, "tls", False):
        raise ConfigError("--access-control/--tls", True, "access control and TLS are the "
                                                          "bus's: they need --transport zenoh")
    from coop.experiment import run_inproc

    progress = Progress(scenario, enabled=not args.no_progress)
    try:
        metrics = run_inproc(scenario, out, progress=progress, stop_after_s=args.duration)
    finally:
        progress.close()
    print_summary(metrics, out)
    return 0


def _fmt(value, spec: str) -> str:
    # A run that lost the object has NaN errors, written as null in metrics.json.
    return "n/a" if value is None else format(value, spec)


def print_summary(metrics: dict, out: Path) -> None:
    print(f"run directory: {out}")
    print(f"  {_fmt(metrics['sim_time_s'], '.1f')} s simulated in {_fmt(metrics['wall_s'], '.1f')} s "
          f"(real-time factor {_fmt(metrics['real_time_factor'], '.2f')}); object held: "
          f"{metrics['object_held']}, slip {_fmt(metrics['object_slip_mm'], '.2f')} mm")
    for name, r in metrics["robots"].items():
        print(f"  {name}: force RMS error {_fmt(r['force_rms_err_N'], '.3f')} N (max {_fmt(r['force_max_err_N'], '.3f')}), "
              f"tracking RMS {_fmt(r['track_rms_mm'], '.3f')} mm (max {_fmt(r['track_max_mm'], '.3f')}), "
              f"velocity RMS error {_fmt(r['velocity_rms_err_rad_s'], '.4f')} rad/s")


class _VersionAction(argparse.Action):
    """``--version``: print coop.versions.version_text() to stdout and exit; the versions are
    looked up only when asked for."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, nargs=0,
                         help="print the versions of coop-control, zenoh, mujoco, pin and rerun, and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from coop.versions import version_text

        print(version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="coop", description=(
        "Decentralized control of cooperative robots without velocity-force measurements."))
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True)

    from coop import cpu_latency, rt_priority

    run = sub.add_parser("run", help="run an experiment and write its run directory")
    add_scenario_arguments(run)
    run.add_argument("--transport", choices=("inproc", "zenoh"), default="zenoh",
                     help="inproc: one process; zenoh (default): plant, agents and dashboard "
                          "as processes")
    run.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep",
                     help="lockstep: the plant waits for every torque; realtime: wall clock")
    run.add_argument("--out", metavar="DIR", help="run directory (default: runs/<scenario>-<time>)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_timing_arguments(run)
    rt_priority.add_argument(run)
    cpu_latency.add_argument(run)
    run.add_argument("--port", type=int, help="zenoh: TCP port of the plant on 127.0.0.1 (default: a free one)")
    run.add_argument("--no-dashboard", action="store_true", help="zenoh: do not start the dashboard")
    from coop.dashboard_role import add_viewer_argument

    add_viewer_argument(run)
    run.set_defaults(func=cmd_run)
    add_role_parsers(sub)
    from coop.access_cli import add_security_parsers

    add_security_parsers(sub)  # `coop access`, run's --access-control, the --net-* flags
    return parser


def add_timing_arguments(p: argparse.ArgumentParser) -> None:
    """The plant's exchange settings, shared by `coop run` and `coop plant`."""
    p.add_argument("--timeout", type=float, default=1.0, metavar="S",
                   help="lockstep: a torque missing after S s is a fault (default 1)")
    p.add_argument("--deadline", type=float, metavar="S",
                   help="realtime: torque k is due S s after step k starts (default: half a period)")
    p.add_argument("--truth-every", type=int, default=10, metavar="STEPS",
                   help="publish the truth for the dashboard every STEPS steps (default 10, 0: never)")


def add_role_parsers(sub) -> None:
    """`coop plant`, `coop agent` and `coop dashboard`: one process each (see coop.launcher)."""
    from coop import cpu_latency, rt_priority
    from coop.role_common import add_role_arguments

    plant = sub.add_parser("plant", help="the simulation; writes the run directory")
    add_scenario_arguments(plant)
    add_role_arguments(plant)
    plant.add_argument("--out", metavar="DIR", help="run directory (default: runs/<scenario>-<time>)")
    plant.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep",
                       help="lockstep: wait for every torque; realtime: wall clock, zero-order hold")
    add_timing_arguments(plant)
    rt_priority.add_argument(plant)
    cpu_latency.add_argument(plant)
    plant.set_defaults(func=_role("coop.plant_role", "cmd_plant"))

    agent = sub.add_parser("agent", help="one robot's controller-observer")
    add_scenario_arguments(agent)
    add_role_arguments(agent)
    agent.add_argument("--robot", required=True, help="name of the robot in the scenario, e.g. a465")
    agent.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep",
                       help="realtime: compute on the newest state only, skipping stale ones")
    agent.add_argument("--diag-every", type=int, default=10, metavar="STEPS",
                       help="publish a DiagMsg for the dashboard every STEPS steps (default 10, "
                            "the plant's --truth-every, with which they pair)")
    rt_priority.add_argument(agent)
    cpu_latency.add_argument(agent)
    agent.set_defaults(func=_role("coop.agent_role", "cmd_agent"))

    dash = sub.add_parser("dashboard", help="watches the truth and the diagnostics")
    add_scenario_arguments(dash)
    add_role_arguments(dash)
    from coop.dashboard_role import add_dashboard_arguments

    add_dashboard_arguments(dash)
    dash.set_defaults(func=_role("coop.dashboard_role", "cmd_dashboard"))

    report = sub.add_parser("report", help="figure1.png and report.md of a run directory")
    report.add_argument("dir", metavar="DIR", help="run directory (with truth.npz and metrics.json)")
    report.set_defaults(func=_role("coop.report", "cmd_report"))

    from coop.study import add_parser as add_study_parser

    add_study_parser(sub)


def _role(module: str, name: str):
    # Imported on use: `coop run --transport inproc` must not need zenoh at all.
    def call(args):
        import importlib

        return getattr(importlib.import_module(module), name)(args)

    return call


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    parser = build_parser()
    try:
        args = parser.parse_args(argv)  # inside: --version prints while parsing
        return args.func(args)
    except CoopError as error:
        print(f"coop: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("coop: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of our stdout went away (`coop --version | head -1`): stop quietly, as
        # the Python docs advise, without a second error when the interpreter flushes stdout.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())

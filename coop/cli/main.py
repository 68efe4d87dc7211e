"""The ``coop`` command.

    coop run [--scenario paper] [--transport inproc] [--velocity observer] [--out DIR] ...
    coop plant --run RUN_ID --scenario S --out DIR --listen tcp/0.0.0.0:7447 [--mode realtime]
    coop agent --run RUN_ID --scenario S --robot a465 --connect tcp/PLANT_HOST:7447
    coop dashboard --run RUN_ID --scenario S --connect tcp/PLANT_HOST:7447
    coop export RUN_DIR [--out PATH] [--every N] [--force]     (a rosbag2 bag, MCAP)
    coop --version          (also ``python -m coop ...``, see coop/__main__.py)

``coop run --transport zenoh`` (the default) starts the three roles as processes on this
host (:mod:`coop.launch.launcher`); each role can also be started by hand, on any host. Each
command turns its flags into typed options once (:mod:`coop.cli.args`) and hands them to its
entry point: :func:`plant.process.main`, :func:`agents.process.main`,
:func:`dashboards.process.main`, the launcher or the in-process runner.

A wrong argument or scenario value stops the program with one sentence naming the field and
the fix (exit status 2); it never ends in a traceback. ``coop run`` and ``coop plant`` end with
one of :data:`coop.results.outcome.EXIT_STATUSES` (3: the run completed but lost the object).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from pathlib import Path

from coop.analysis.study_variants import NUMERIC_STUDIES, ROBUSTNESS, STUDIES
from coop.cli import args as flags
from coop.cli.access import add_security_parsers
from coop.cli.versions import version_text
from coop.errors import ConfigError, CoopError, SimulationError
from coop.launch.progress import Progress, print_summary
from coop.options import RUN_TRUTH_EVERY, TRUTH_EVERY
from coop.results import outcome
from coop.results.faults import describe_fault
from coop.results.rosbag import BAG_DIR
from coop.results.rundir import TRUTH, check_out_dir, default_out_dir
from coop.scenario import load_scenario
from coop.scenario.overrides import load_with_overrides
from coop.scenarios import resolve_scenario_path

# Each command imports what it runs only when it runs: `coop --version`, `coop access` and
# `coop run --transport inproc` never load Zenoh, and the first two neither MuJoCo nor
# Pinocchio nor Rerun (the imports inside the cmd_* functions below).


def cmd_run(args: argparse.Namespace) -> int:
    """``coop run``; its exit status is one of coop.results.outcome.EXIT_STATUSES."""
    options = flags.run_options(args)
    scenario = load_with_overrides(options.scenario)
    out = Path(options.out) if options.out else default_out_dir(scenario.name)
    options.validate(scenario, out)  # every check, before anything starts or is written
    if args.rosbag and (out / BAG_DIR).exists():  # refused before the run, not after it
        raise ConfigError("--rosbag", str(out / BAG_DIR), "a bag is there already: give another --out")
    if options.transport != "inproc":
        from coop.launch import launcher  # heavy: the distributed runtime, zenoh

        status = launcher.run_distributed(scenario, out, options)
    else:
        status = _run_inproc(scenario, out, options)
    if args.rosbag and (out / TRUTH).is_file():  # a run that failed still has its truth to look at
        _export(out, None, every=1, force=False)
    return status


def _run_inproc(scenario, out: Path, options) -> int:
    """``coop run --transport inproc``; returns the exit status."""
    from coop.launch import inproc  # heavy: MuJoCo and Pinocchio

    inproc.check_all(scenario)  # every robot's controller, before the progress bar shows
    progress = Progress(scenario, enabled=not options.no_progress, stop_after_s=options.duration)
    try:
        metrics = inproc.run_inproc(
            scenario, out, progress=progress, stop_after_s=options.duration, checked=True
        )
    except SimulationError as error:  # a fault, as over Zenoh: metrics.json records it
        progress.close()
        if not options.no_dashboard:  # truth.npz holds the rows up to the failure: show them too
            inproc.record(scenario, out)
        print(describe_fault(out) or f"coop: error: {error}; run directory kept: {out}", file=sys.stderr)
        return 1
    finally:
        progress.close()  # closing twice is harmless
    print_summary(metrics, out)
    if not options.no_dashboard:
        print(f"  recording: {inproc.record(scenario, out)} (every step; open it with `rerun FILE`)")
    if outcome.object_lost(metrics):
        print(outcome.lost_sentence(metrics, out), file=sys.stderr)
    return outcome.status_of(metrics)


def _export(run_dir: Path, out: Path | None, every: int, force: bool) -> None:
    from coop.analysis.export import export_run  # heavy: rosbags, MuJoCo and Rerun

    start = time.perf_counter()
    bag = export_run(run_dir, out, every=every, force=force)
    print(
        f"wrote the bag {bag.path} ({bag.messages} messages, {bag.rows} rows, "
        f"{bag.size_bytes / 1e6:.1f} MB) in {time.perf_counter() - start:.1f} s"
    )


def cmd_export(args: argparse.Namespace) -> int:
    _export(Path(args.dir), Path(args.out) if args.out else None, every=args.every, force=args.force)
    return 0


def cmd_plant(args: argparse.Namespace) -> int:
    from agents.node import initial_poses  # heavy: Pinocchio (the agents' q_d(0))
    from plant import process  # heavy: MuJoCo and zenoh

    return process.main(flags.plant_options(args), initial_poses)


def cmd_agent(args: argparse.Namespace) -> int:
    from agents import process  # heavy: Pinocchio and zenoh

    return process.main(flags.agent_options(args))


def cmd_dashboard(args: argparse.Namespace) -> int:
    from dashboards import process  # heavy: Rerun, MuJoCo and zenoh

    return process.main(flags.dashboard_options(args))


def cmd_report(args: argparse.Namespace) -> int:
    from coop.analysis.report import write_report  # heavy: matplotlib

    fig, md = write_report(Path(args.dir))
    print(f"wrote {fig} and {md}", file=sys.stdout)
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from coop.analysis import study  # heavy: MuJoCo, Pinocchio and matplotlib
    from coop.analysis.written import describe_written, snapshot, written_since

    known = sorted(STUDIES) + list(NUMERIC_STUDIES) + [ROBUSTNESS]
    if args.name not in known:
        raise ConfigError("study", args.name, f"give one of {known}")
    if args.jobs < 1:
        raise ConfigError("--jobs", args.jobs, "give a positive whole number of processes")
    if args.draws < 1:
        raise ConfigError("--draws", args.draws, "give a positive whole number of draws")
    out = Path(args.out)
    check_out_dir(out)
    studies_md = Path(args.studies_md) if args.studies_md else out / study.STUDIES_MD
    if studies_md.is_dir():
        raise ConfigError(
            "--studies-md", args.studies_md, "it is a directory: give the path of a markdown file"
        )
    check_out_dir(studies_md.parent, "--studies-md")
    scenario_arg = args.scenario or ("short" if args.name == ROBUSTNESS else "paper")
    scenario = load_scenario(resolve_scenario_path(scenario_arg))
    where = f"--scheduler {args.scheduler}" if args.scheduler else f"--jobs {args.jobs}"
    command = f"coop study {args.name} --scenario {scenario_arg} {where} --out {args.out}"
    if args.studies_md:
        command += f" --studies-md {args.studies_md}"
    roots = (out, studies_md, studies_md.parent / "README.md")  # what a study may write
    before = snapshot(*roots)
    done = False
    try:
        if args.name == ROBUSTNESS:
            command = command.replace(" --out", f" --draws {args.draws} --seed {args.seed} --out")
            study.run_robustness(
                scenario,
                scenario_arg,
                out,
                args.draws,
                args.seed,
                args.jobs,
                command,
                args.scheduler,
                studies_md=studies_md,
                keep_rosbag=args.keep_rosbag,
            )
        else:
            study.run_study(
                args.name,
                scenario,
                out,
                jobs=args.jobs,
                command=command,
                keep_truth=args.keep_truth,
                keep_rosbag=args.keep_rosbag,
                scheduler=args.scheduler,
                studies_md=studies_md,
            )
        done = True
    finally:  # an interrupted study keeps the runs it finished: say which
        written = written_since(before, *roots)
        if done or written:
            print(f"coop study {args.name}: wrote {len(written)} files", flush=True)
            for line in describe_written(written):
                print(f"  {line}", flush=True)
    return 0


class _VersionAction(argparse.Action):
    """``--version``: print coop.cli.versions.version_text() to stdout and exit; the versions are
    looked up only when asked for."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(
            option_strings,
            dest=argparse.SUPPRESS,
            default=argparse.SUPPRESS,
            nargs=0,
            help="print the versions of coop-control, zenoh, mujoco, pin and rerun, and exit",
        )

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="coop",
        description=("Decentralized control of cooperative robots without velocity-force measurements."),
    )
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run an experiment and write its run directory")
    flags.add_scenario_arguments(run)
    run.add_argument(
        "--transport",
        choices=("inproc", "zenoh"),
        default="zenoh",
        help="inproc: one process; zenoh (default): plant, agents and dashboard as processes",
    )
    run.add_argument(
        "--mode",
        choices=flags.MODES,
        default="lockstep",
        help="lockstep: the plant waits for every torque; realtime: wall clock",
    )
    run.add_argument("--out", metavar="DIR", help="run directory (default: runs/<scenario>-<time>)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    flags.add_timing_arguments(run, truth_every=RUN_TRUTH_EVERY)
    flags.add_realtime_arguments(run)
    run.add_argument(
        "--port", type=int, help="zenoh: TCP port of the plant on 127.0.0.1 (default: a free one)"
    )
    run.add_argument(
        "--no-dashboard",
        action="store_true",
        help="no dashboard: no live view and no DIR/recording.rrd (zenoh: no dashboard process; "
        "inproc: no recording written from truth.npz at the end)",
    )
    flags.add_viewer_argument(run)
    run.add_argument(
        "--linger",
        type=float,
        default=0.0,
        metavar="S",
        help="--viewer web: keep serving the web viewer S s after the end of the run, for a "
        "browser opened late (default 0)",
    )
    run.add_argument(
        "--rosbag",
        action="store_true",
        help=f"at the end of the run, write its rosbag2 bag (MCAP) to DIR/{BAG_DIR}, as `coop export` does",
    )
    run.set_defaults(func=cmd_run)
    add_role_parsers(sub)
    add_security_parsers(sub)  # `coop access`, run's --access-control, the --net-* flags
    return parser


def add_role_parsers(sub) -> None:
    """`coop plant`, `coop agent` and `coop dashboard`: one process each (see coop.launch.launcher)."""
    plant = sub.add_parser("plant", help="the simulation; writes the run directory")
    flags.add_scenario_arguments(plant)
    flags.add_role_arguments(plant)
    plant.add_argument("--out", metavar="DIR", help="run directory (default: runs/<scenario>-<time>)")
    plant.add_argument(
        "--mode",
        choices=flags.MODES,
        default="lockstep",
        help="lockstep: wait for every torque; realtime: wall clock, zero-order hold",
    )
    flags.add_timing_arguments(plant, truth_every=TRUTH_EVERY)
    flags.add_realtime_arguments(plant)
    plant.add_argument(
        "--await-dashboard",
        type=float,
        default=0.0,
        metavar="S",
        help="before the first step, wait up to S s for a dashboard ready to record "
        "(default 0: do not wait; coop run sets it when it starts one)",
    )
    plant.set_defaults(func=cmd_plant)

    agent = sub.add_parser("agent", help="one robot's controller-observer")
    flags.add_scenario_arguments(agent)
    flags.add_role_arguments(agent)
    agent.add_argument("--robot", required=True, help="name of the robot in the scenario, e.g. a465")
    agent.add_argument(
        "--mode",
        choices=flags.MODES,
        default="lockstep",
        help="realtime: compute on the newest state only, skipping stale ones",
    )
    agent.add_argument(
        "--diag-every",
        type=int,
        default=10,
        metavar="STEPS",
        help="publish a DiagMsg for the dashboard every STEPS steps (default 10, "
        "the plant's --truth-every, with which they pair)",
    )
    flags.add_realtime_arguments(agent)
    agent.set_defaults(func=cmd_agent)

    dash = sub.add_parser("dashboard", help="watches the truth and the diagnostics")
    flags.add_scenario_arguments(dash)
    flags.add_role_arguments(dash)
    flags.add_dashboard_arguments(dash)
    dash.set_defaults(func=cmd_dashboard)

    report = sub.add_parser("report", help="figure1.png and report.md of a run directory")
    report.add_argument("dir", metavar="DIR", help="run directory (with truth.npz and metrics.json)")
    report.set_defaults(func=cmd_report)

    export = sub.add_parser("export", help="a run directory as a rosbag2 bag (MCAP) for ROS 2 tools")
    export.add_argument(
        "dir", metavar="RUN_DIR", help="run directory (with truth.npz, metrics.json, scenario.toml)"
    )
    export.add_argument("--out", metavar="PATH", help=f"the bag folder (default: RUN_DIR/{BAG_DIR})")
    export.add_argument(
        "--every",
        type=int,
        default=1,
        metavar="N",
        help="keep every N-th control step (default 1: every step)",
    )
    export.add_argument("--force", action="store_true", help="replace a bag that is there already")
    export.set_defaults(func=cmd_export)

    study = sub.add_parser("study", help="run a named grid of scenario variants; tables and figure")
    study.add_argument("name", help=f"one of {sorted(STUDIES) + list(NUMERIC_STUDIES) + [ROBUSTNESS]}")
    study.add_argument(
        "--scenario", default=None, help="scenario name or TOML file (default: paper; short for robustness)"
    )
    study.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes of the embedded Dask LocalCluster (default: the machine's cores)",
    )
    study.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on an existing Dask cluster (`dask scheduler`, `dask worker`) instead",
    )
    study.add_argument(
        "--out",
        default="studies",
        help="directory of the studies (default: studies); the study writes inside it only",
    )
    study.add_argument(
        "--studies-md",
        metavar="PATH",
        help="the markdown file that gets the study's section (default: OUT/STUDIES.md; "
        "--studies-md STUDIES.md in a checkout rewrites the tracked one, and the copies of the "
        "study's tables in the README.md beside it)",
    )
    study.add_argument("--keep-truth", action="store_true", help="keep each run's truth.npz")
    study.add_argument(
        "--keep-rosbag",
        action="store_true",
        help=f"keep each run's rosbag2 bag (RUNS/LABEL/{BAG_DIR}, every step)",
    )
    study.add_argument(
        "--draws", type=int, default=200, help="robustness: how many seeded draws (default: 200)"
    )
    study.add_argument("--seed", type=int, default=0, help="robustness: the draws' seed (default: 0)")
    study.set_defaults(func=cmd_study)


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

"""``coop run --transport zenoh``: plant, one agent per robot and the dashboard as processes.

The launcher
  - writes the resolved scenario to ``<out>/scenario.toml`` and hands that file to every
    child, so command-line overrides reach all of them identically;
  - picks a free TCP port on 127.0.0.1 and a fresh run id; the plant listens (router), the
    others connect (clients);
  - starts each child in its own process group (``sys.executable -m coop.cli <role> ...``,
    :mod:`coop.launch.commands`), so that a Ctrl-C in the terminal reaches the launcher only,
    which forwards SIGINT to its children and to nothing else (a SIGTERM to the launcher,
    as a service manager or ``timeout`` sends it, stops them the same way: exit 143);
  - shows the progress bar from the plant's TruthMsg (sim time, real-time factor, phase);
  - waits for every child, and fails with one sentence if any of them failed; a child that
    refuses its input (exit 2) before the run starts stops the others at once, and the run
    directory the launcher made for it is removed (:func:`_raise_if_refused`);
  - exits with the run's outcome (:mod:`coop.results.outcome`): 0 held, 3 lost, 1 a fault;
  - writes the children's real pids (``Popen.pid``) into metrics.json: "plant_pid", each
    robot's "pid", and "dashboard_pid".
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from bus_schema import BusSchemaError, TruthMsg, keys
from coop.errors import CoopError
from coop.launch.commands import LAUNCH_STARTUP_S, role_commands, secure_role_commands
from coop.launch.progress import Progress, print_summary
from coop.options import RunOptions
from coop.results import outcome, rundir
from coop.results.faults import describe_fault
from coop.results.summary import cpu_us_per_step
from coop.runtime.session import free_port, local_endpoint, make_config, open_session

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: After the plant exits, how long the others may take to leave before being stopped [s].
GRACE_S = 5.0
#: ... and the dashboard on top of that [s]: after the end it writes every step of the plant's
#: truth.npz into recording.rrd (the paper's 90 000 steps: 4.7 s of CPU, BENCHMARKS.md).
DASHBOARD_FINISH_S = 30.0
#: Polling period of the children and of the progress bar [s].
POLL_S = 0.1
#: One attempt of the launcher to connect to the plant [s] (:func:`_open_while`).
CONNECT_ATTEMPT_S = 0.5
#: ... and how long it tries while the plant lives, as long as the roles wait for it [s].
CONNECT_BOUND_S = LAUNCH_STARTUP_S
#: The exit status of a child that refused its input (coop.cli.main: one sentence, exit 2).
REFUSED = 2


class ChildFailed(CoopError):
    """A role process exited with a non-zero status."""


def _spawn(cmds: dict) -> dict[str, subprocess.Popen]:
    """Start every role in a session of its own (Ctrl-C reaches the launcher only).

    The commands start with ``sys.executable`` and the children inherit the environment and
    the working directory unchanged, so they import coop from the launcher's installation (a
    wheel or an editable install), never from a path into a checkout. As with any
    ``python -m``, a ``coop/`` folder in the working directory would come first.
    """
    return {name: subprocess.Popen(cmd, start_new_session=True) for name, cmd in cmds.items()}


def _signal_all(procs: dict, sig: int) -> None:
    for p in procs.values():
        if p.poll() is None:
            try:
                p.send_signal(sig)  # by Popen object: only the processes we started
            except ProcessLookupError:
                pass


def _stop_all(procs: dict, sig: int) -> list[str]:
    """Send ``sig`` to every child still running, wait :data:`GRACE_S` for them to stop on
    their own, and SIGKILL the ones still running; their names (the launcher says them)."""
    _signal_all(procs, sig)
    start = time.monotonic()
    late = []
    for name, p in procs.items():
        try:
            p.wait(timeout=max(0.0, start + GRACE_S - time.monotonic()))
        except subprocess.TimeoutExpired:
            late.append(name)
            _signal_all({name: p}, signal.SIGKILL)
    return late


def _wait_all(procs: dict, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    for p in procs.values():
        try:
            p.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            pass


class _TruthWatcher:
    """Latest (seq, sim time) of the run's TruthMsg, for the progress bar."""

    def __init__(self, session, run: str, robots):
        self.latest: tuple[int, float] | None = None
        key = keys.truth(run)

        def on_truth(sample) -> None:
            try:
                msg = TruthMsg.decode(sample.payload.to_bytes(), key=key, robots=robots)
            except BusSchemaError:
                return  # the bar just skips a bad sample; the dashboard counts them
            self.latest = (msg.seq, msg.sim_time_s)

        self.sub = session.declare_subscriber(key, on_truth)


def _dashboard_counters(out: Path) -> dict:
    """ "dashboard_dropped" (payloads the dashboard dropped), "dashboard_unpaired",
    "dashboard_lag_s" (p50/p99/max [s] from a truth's arrival to its send to Rerun) and
    "dashboard_loop_cpu_s" (the dashboard's CPU of every thread from its first TruthMsg to the
    EndMsg [s]) from ``out/dashboard.json``; None if the dashboard wrote no such file."""
    try:
        stats = json.loads((out / "dashboard.json").read_text())
        return {
            "dashboard_dropped": int(stats["dropped"]),
            "dashboard_unpaired": int(stats["unpaired"]),
            "dashboard_lag_s": stats.get("lag_s"),
            "dashboard_loop_cpu_s": stats.get("loop_cpu_s"),
        }
    except (OSError, ValueError, KeyError, TypeError):
        return {
            "dashboard_dropped": None,
            "dashboard_unpaired": None,
            "dashboard_lag_s": None,
            "dashboard_loop_cpu_s": None,
        }


class _Terminated(BaseException):
    """The launcher received SIGTERM: stop the children as on Ctrl-C.

    A BaseException, as KeyboardInterrupt is: the signal can arrive inside any call (such as
    a session still waiting for the plant to listen), and no ``except Exception`` there may
    take it for that call's own error.
    """


def _raise_terminated(signum, frame) -> None:
    raise _Terminated


class _Refused(Exception):
    """A child refused its input (exit :data:`REFUSED`) before the run started."""

    def __init__(self, role: str):
        super().__init__(role)
        self.role = role


def _raise_if_refused(procs: dict) -> None:
    """_Refused for the first child that exited with :data:`REFUSED` (it printed its own
    sentence). Called only before the run's first truth: a refusal is a start-up's."""
    role = next((name for name, p in procs.items() if p.poll() == REFUSED), None)
    if role is not None:
        raise _Refused(role)


def _failed_agents(procs: dict) -> list[str]:
    """The agents that have exited with a non-zero status."""
    return [n for n, p in procs.items() if n.startswith("agent ") and p.poll() not in (None, 0)]


def _open_while(
    plant: subprocess.Popen, zenoh_config, endpoint: str, scope: contextlib.ExitStack, procs=None
):
    """The launcher's session to the plant, or None if the plant ended before it could connect
    (or, of ``procs``, an agent failed: the run will not start); _Refused if one of ``procs``
    refused its input (exit :data:`REFUSED`: it said why).

    The session only feeds the progress bar, so a run that ends before the launcher gets on
    the bus is no failure: on a host shared with another run's SCHED_FIFO roles, a 500-step
    run's plant was done in 0.17 s while the launcher still waited to connect, and the
    launcher reported the endpoint as dead (2026-12-24, c045272). So it tries in short
    attempts, looking at the children in between, for as long as the plant lives, up to the
    roles' own start-up bound.
    """
    deadline = time.monotonic() + CONNECT_BOUND_S
    while True:
        if procs is not None:
            _raise_if_refused(procs)
        try:
            conf = make_config(zenoh_config, connect=[endpoint], connect_timeout_s=CONNECT_ATTEMPT_S)
            return scope.enter_context(open_session(conf))
        except CoopError:
            if procs is not None:
                _raise_if_refused(procs)
            if plant.poll() is not None or (procs is not None and _failed_agents(procs)):
                return None  # the run is over: metrics.json has everything the bar would show
            if time.monotonic() > deadline:
                raise


def check_controllers(scenario: Scenario) -> None:
    """The start-up check of every robot's controller (:mod:`agents.controller_loader`), here,
    before any process starts, so that a wrong choice fails at once (exit 2). A built-in's name
    is all there is to check; for those, Pinocchio stays out of the launcher."""
    from agents.builtin_controllers import BUILT_IN

    if any(r.controller not in BUILT_IN for r in scenario.robots):
        from agents.controller_loader import check_all  # heavy: the controllers' own imports

        check_all(scenario)


def run_distributed(scenario: Scenario, out: Path, options: RunOptions) -> int:
    """Run ``scenario`` as separate processes over Zenoh; returns the exit status.

    ``options`` were validated against ``scenario`` (:meth:`RunOptions.validate`).
    """
    check_controllers(scenario)
    net = options.net.faults(options.mode)
    out = Path(out).resolve()
    made_out = not out.exists()  # removed again if a child refuses its input before the start
    rundir.write_scenario(out, scenario)
    run = keys.new_run_id()
    endpoint = local_endpoint(options.port or free_port(), "tls" if options.tls else "tcp")
    cmds = role_commands(out / rundir.SCENARIO, out, run, endpoint, scenario.robot_names, options, net)
    cmds, access = secure_role_commands(cmds, scenario, run, options)  # --access-control, --tls
    procs = _spawn(cmds)
    progress = None
    status, failed, killed, refused = 0, [], [], None
    # Without a handler SIGTERM would end the launcher at once, skipping the finally below,
    # and its children would run on, orphaned.
    previous_term = signal.signal(signal.SIGTERM, _raise_terminated)
    # The session closes in the finally, after a stop was forwarded: a close that lingers
    # must not delay the children's SIGINT.
    session_scope = contextlib.ExitStack()
    try:
        session = _open_while(
            procs["plant"], access.launcher_config if access else None, endpoint, session_scope, procs
        )
        watcher = _TruthWatcher(session, run, scenario.robot_names) if session is not None else None
        plant_done_at = None
        grace = GRACE_S + options.linger  # a web viewer asked to linger is not late
        while any(p.poll() is None for p in procs.values()):
            if watcher is None or watcher.latest is None:  # not started yet: a refusal ends it
                _raise_if_refused(procs)
            # Once the plant is done the bar stops: its real-time factor would fall while the
            # dashboard writes the recording of every step (a few seconds on the paper).
            if watcher is not None and watcher.latest is not None and plant_done_at is None:
                if progress is None:  # start the RTF clock when the sim clock starts
                    progress = Progress(
                        scenario, enabled=not options.no_progress, stop_after_s=options.duration
                    )
                k, t = watcher.latest
                progress(k - k % progress.every, t)
            started = watcher is not None and watcher.latest is not None
            # (Without truths, --truth-every 0, the launcher cannot tell: the plant's own bound.)
            if (
                options.truth_every
                and not started
                and procs["plant"].poll() is None
                and _failed_agents(procs)
            ):
                # An agent died before the first step: the plant, which waits for it as long as
                # the roles start (LAUNCH_STARTUP_S), would wait in vain. From the first step
                # on, the plant sees an agent go (its token) and brakes, records, ends.
                _stop_all(procs, signal.SIGTERM)
                break
            if procs["plant"].poll() is not None:
                plant_done_at = plant_done_at or time.monotonic()
                late = time.monotonic() - plant_done_at
                for name, p in procs.items():
                    allowed = grace + (DASHBOARD_FINISH_S if name == "dashboard" else 0.0)
                    if late > allowed + GRACE_S:
                        _signal_all({name: p}, signal.SIGKILL)  # it ignored the SIGTERM too
                    elif late > allowed:
                        _signal_all({name: p}, signal.SIGTERM)  # a role that missed the end
            time.sleep(POLL_S)
        if watcher is None or watcher.latest is None:
            _raise_if_refused(procs)
    except _Refused as refusal:  # its sentence is said; the others have nothing to do
        refused = refusal.role
        _signal_all(procs, signal.SIGKILL)
    except (KeyboardInterrupt, _Terminated) as stop:
        killed = _stop_all(procs, signal.SIGINT)
        status = 143 if isinstance(stop, _Terminated) else 130
    finally:
        session_scope.close()
        signal.signal(signal.SIGTERM, previous_term)
        if progress is not None:
            progress.close()
        _wait_all(procs, GRACE_S)
        _signal_all(procs, signal.SIGKILL)  # nothing the launcher started outlives it
        _wait_all(procs, GRACE_S)
        if access is not None:
            access.remove()  # the credentials were for this run only
    if refused:
        if made_out and not (out / rundir.METRICS).exists():
            shutil.rmtree(out, ignore_errors=True)
        return REFUSED
    # A plant that lost the object exits OBJECT_LOST: the run itself completed.
    ok = {name: (0, outcome.OBJECT_LOST) if name == "plant" else (0,) for name in procs}
    failed = [f"{name} (status {p.returncode})" for name, p in procs.items() if p.returncode not in ok[name]]
    if status in (130, 143):
        how = "terminated" if status == 143 else "interrupted"
        if killed:
            print(f"coop: {', '.join(killed)} did not stop in time after the signal: killed", file=sys.stderr)
        print(f"coop: {how}; the children were stopped", file=sys.stderr)
        return status
    if failed:
        print(
            describe_fault(out)
            or f"coop: error: {', '.join(failed)} failed; see the messages above (run directory: {out})",
            file=sys.stderr,
        )
        return 1
    metrics = rundir.read_metrics(out)
    metrics["plant_pid"] = procs["plant"].pid
    for r in scenario.robot_names:
        metrics["robots"][r]["pid"] = procs[f"agent {r}"].pid
    if "dashboard" in procs:
        metrics["dashboard_pid"] = procs["dashboard"].pid
        metrics.update(_dashboard_counters(out))
        cpu = metrics.setdefault("cpu_us_per_step", {})
        cpu["dashboard"] = cpu_us_per_step(metrics.get("dashboard_loop_cpu_s"), metrics["steps"])
    metrics["launcher_pid"] = os.getpid()
    rundir.write_metrics(out, metrics)
    print_summary(metrics, out)
    if outcome.object_lost(metrics):
        print(outcome.lost_sentence(metrics, out), file=sys.stderr)
    return outcome.status_of(metrics)

"""The dashboard process (``coop dashboard``): it watches a run and records it with Rerun.

:func:`main` is its entry point: it takes :class:`coop.options.DashboardOptions` and parses
no flag (the ``coop`` command does, :mod:`coop.cli`).

It subscribes to the plant's TruthMsg and every agent's DiagMsg. During the run it sends a
thinned view to the chosen viewer (``--viewer spawn|web|none``, see :mod:`dashboards.viewer`;
none: no Rerun call at all) on the blueprint of :mod:`dashboards.blueprint`; when the run has
ended it writes every control step into ``DIR/recording.rrd``, from the plant's truth.npz
(:mod:`dashboards.truth_file`) or, where none comes, from the samples that came live. The
plant never depends on it: a dashboard may join late, leave early, or not run at all. It
declares its liveliness token (``alive/dashboard``) once its recording is ready, and a plant
started with ``--await-dashboard S`` (as ``coop run`` starts it) holds its first step until
then, at most S seconds, so that the view starts with the run; it drops the token at the end,
so the plant need not linger for it. The Zenoh callbacks only queue the payloads; decoding
and logging happen on a worker thread (:mod:`dashboards.live`), which drops and counts what
it cannot keep up with. At exit (unless the plant refused it: then it leaves nothing) it writes
``DIR/dashboard.json`` (counters: "dropped", "unpaired", "logged_samples", "rejected",
"received", "lag_s"; "recording_from": "truth" or "live"; CPU [s] of every thread,
:func:`cpu_stats`: "cpu_s", "loop_cpu_s", "finish_cpu_s"; "end_seen_unix_s", when it learned
the run's end, its EndMsg or the plant's departure [s since the epoch]: niced, its exit after
that may take seconds on a loaded host), which the launcher merges into metrics.json.

Before the run, and when it joins a run under way, the plant checks that the dashboard
runs what it runs (its digest queryable, :mod:`coop.runtime.agreement`).

Exit status: 0 after an EndMsg (whatever its reason but "refused": the dashboard itself
did not fail); 2 when the plant's check refused it, or after an EndMsg "refused"; 1 if no
EndMsg arrives and the plant disappears, or no plant appears within
``--startup-timeout``; 130 on Ctrl-C.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from bus_schema import BusSchemaError, EndMsg, keys, topology
from coop.options import DashboardOptions
from coop.results import rundir
from coop.results.rundir import default_out_dir
from coop.runtime import agreement
from coop.runtime.liveliness import RunMember, sigterm_as_interrupt
from coop.runtime.session import open_session
from coop.scenario.overrides import load_with_overrides
from coop.scenario.spec import DEFAULT_CONTROLLER
from dashboards.blueprint import build_blueprint
from dashboards.live import LiveDashboard
from dashboards.series import SeriesLogger, named_columns
from dashboards.truth_file import load_columns, wait_for_truth
from dashboards.viewer import RRD_NAME, open_file, open_viewer

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: The start of the line said when --linger begins: a browser still loading can fetch until it ends.
LINGER_LINE = "the web viewer stays up"

#: The dashboard's nice value: it yields the cores to the plant and the agents when they
#: want them. At 0 its Rerun flushes (about 12 ms of CPU every 0.1 s, BENCHMARKS.md) took a
#: core from the lockstep loop; niced, it runs in the loop's idle time. Real time needs no
#: nice, the roles run under SCHED_FIFO there, but it does no harm. Every thread inherits it,
#: so it is set before the first one starts.
NICE = 10

DASHBOARD_JSON = "dashboard.json"
#: Longest wait for the recording's sinks at exit [s]: a viewer that never came up (a spawn
#: without a working display) must not hold the dashboard forever.
FLUSH_TIMEOUT_S = 5.0


class DashboardProcess(RunMember):
    """Follows one run: its end, the plant's liveliness, and the data (see LiveDashboard)."""

    def __init__(self, session, run: str, scenario: Scenario, live: LiveDashboard, out=None, since_s=0.0):
        super().__init__(run)
        # The plant's run directory, if it is this dashboard's --out too (coop run), and the
        # dashboard's start [s since the epoch]: a metrics.json older than that is not this run's.
        self._out, self._since_s = out, since_s
        self.live = live
        self.rejects = live.rejects
        # Its row of the bus's topology table: truth, every diag and the end; the plant's token.
        bus = topology.role_keys(run, topology.DASHBOARD, scenario.robot_names)
        subs = bus.subscribes
        self.subs = [
            session.declare_subscriber(subs[keys.TRUTH][None], live.on_truth),
            session.declare_subscriber(subs[keys.END][None], self._on_end),
            session.liveliness().declare_subscriber(
                bus.watches[keys.ALIVE][None], self.on_plant, history=True
            ),
        ]
        for r, key in subs[keys.DIAG].items():
            self.subs.append(session.declare_subscriber(key, live.diag_callback(str(r))))
        # The plant's start-up check (coop.runtime.agreement), before the token: every robot.
        self._digest_q = agreement.serve(
            session,
            bus.serves[keys.RUN_DIGEST][None],
            agreement.dashboard_check(scenario),
            "the dashboard",
            lambda sentence: self.finish(2, sentence),
            self.rejects,
        )
        self._session, self._token_key = session, bus.holds[keys.ALIVE][None]
        self.token = None
        # This process's CPU at the first valid EndMsg [s]: where "loop_cpu_s" ends.
        self.end_cpu_s: float | None = None
        self.plant_gone = False  # its token went away (after the end: truth.npz is written)

    def on_plant(self, sample) -> None:
        import zenoh  # on use, as RunMember does

        if sample.kind == zenoh.SampleKind.DELETE and self.plant_seen:
            self.plant_gone = True
            self._ended_in_run_directory()
        super().on_plant(sample)

    def _ended_in_run_directory(self) -> None:
        """The plant went before its end message was read: on a host at load 40 the niced
        dashboard saw the token go first, though the plant had published its end and written
        the run directory. If that directory is this dashboard's, the run did end."""
        metrics = Path(self._out) / rundir.METRICS if self._out is not None else None
        if metrics is None or not metrics.is_file() or metrics.stat().st_mtime < self._since_s:
            return
        try:
            m = rundir.read_metrics(Path(self._out))
            reason, t = m["end_reason"], float(m["sim_time_s"])
        except (OSError, ValueError, KeyError, TypeError):
            return
        if self.end_cpu_s is None:
            self.end_cpu_s = time.process_time()
        self.finish(0, f"run ended ({reason}) at t = {t:.3f} s (its end read from {metrics})")

    def leave(self) -> None:
        """Drop the token: the plant lingers until the other roles left (LINGER_S)."""
        if self.token is not None:
            self.token.undeclare()
            self.token = None

    def ready(self) -> None:
        """Declare the dashboard's token: it records now. A plant started with
        ``--await-dashboard`` waits for it, so the view starts with the run, not seconds
        behind it (the recording's start-up, about 2 s of scene and styles, is over)."""
        self.token = self._session.liveliness().declare_token(self._token_key)

    @property
    def counts(self) -> dict:
        return self.live.counts

    def _on_end(self, sample) -> None:
        try:
            end = EndMsg.decode(sample.payload.to_bytes(), key=keys.end(self.run))
        except BusSchemaError as error:
            self.rejects.add(error)
            return
        if self.end_cpu_s is None:
            self.end_cpu_s = time.process_time()
        if end.reason == "refused":  # the run never started: a role runs something else
            self.finish(2, f"the plant refused the run: {end.detail}")
        else:
            self.finish(0, f"run ended ({end.reason}) at t = {end.sim_time_s:.3f} s")


class Recording:
    """The Rerun side: the file's stream and the live viewer's (dashboards.viewer), each with
    the static scene and styles; ``live`` is the viewer's SeriesLogger, or None (--viewer none)."""

    def __init__(self, scenario: Scenario, run: str, out: Path, viewer: str, web_port=None):
        # Imported here, after the subscriptions are declared: MuJoCo (the scene's geometry)
        # takes a while to load, and the dashboard must be on the bus before the first truth.
        from dashboards.scene3d import SceneGeometry

        self.scenario, self.out = scenario, out
        others = [r.name for r in scenario.robots if r.controller != DEFAULT_CONTROLLER]
        blueprint = build_blueprint(scenario.robot_names, diagnostics=others)
        self.geometry = SceneGeometry(scenario)
        self.n_joints = {r: len(a) for r, a in self.geometry.robot_qpos.items()}
        self.file = open_file(run, out, blueprint)
        self.live_rec, self.url = open_viewer(run, viewer, blueprint, web_port=web_port)
        self.live = None
        for rec in (self.file, self.live_rec):
            if rec is None:
                continue
            self.geometry.log_static(rec)
            logger = SeriesLogger(rec, scenario, self.geometry)
            logger.log_styles(self.n_joints)
            logger.log_arrow_styles()
            if rec is self.live_rec:
                self.live = logger
            # Encoded and written now, by Rerun's threads, not during the run's loop.
            rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        self.file_logger = SeriesLogger(self.file, scenario, self.geometry)

    def write(self, truth_path: Path | None, kept: list) -> str:
        """Every step into the file: from ``truth_path`` if readable, else the ``kept`` live
        samples; returns where from, "truth" or "live" (dashboard.json's "recording_from")."""
        if truth_path is not None:
            try:
                columns = load_columns(truth_path, self.scenario, self.n_joints)
            except (OSError, ValueError) as error:  # a foreign or damaged file: not this run's
                print(
                    f"coop dashboard: warning: {truth_path} unusable ({error}); recording what came live",
                    file=sys.stderr,
                )
            else:
                self.file_logger.send_columns(columns)
                # truth.npz has no controller's named diagnostics: those that came live
                self.file_logger.send_named(named_columns(kept, self.scenario.robot_names))
                return "truth"
        self.file_logger.send(kept)
        return "live"

    def close(self) -> None:
        """Flush both streams (the viewer's at most FLUSH_TIMEOUT_S: it may have gone away)."""
        for rec in (self.file, self.live_rec):
            if rec is None:
                continue
            try:
                rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            except RuntimeError as error:
                print(
                    f"coop dashboard: warning: the viewer did not take all the data ({error})",
                    file=sys.stderr,
                )


def cpu_stats(first_truth_cpu_s: float | None, end_cpu_s: float) -> dict:
    """dashboard.json's CPU fields [s], each of every thread of this process (time.process_time()):
    "cpu_s" in all, "loop_cpu_s" from the first TruthMsg to the EndMsg (the run's loop, the
    start-up and the end excluded; None if no TruthMsg came; without an EndMsg it ends when
    the dashboard stopped waiting), "finish_cpu_s" after it (draining, the recording, flushes)."""
    now = time.process_time()
    loop = None if first_truth_cpu_s is None else round(end_cpu_s - first_truth_cpu_s, 3)
    return {"cpu_s": round(now, 3), "loop_cpu_s": loop, "finish_cpu_s": round(now - end_cpu_s, 3)}


def _discard(recording: Recording | None, out: Path, created: bool) -> None:
    """A refused dashboard's files: its recording.rrd (the static scene only), and ``out``
    itself if this dashboard made it and nothing else is in it."""
    if recording is not None:
        for rec in (recording.file, recording.live_rec):
            if rec is not None:
                rec.disconnect()
    (out / RRD_NAME).unlink(missing_ok=True)
    if created:
        try:
            out.rmdir()
        except OSError:  # another role's files are in it (the plant's --out too)
            pass


def main(options: DashboardOptions) -> int:
    """Entry point of the dashboard process (``coop dashboard``); returns the exit status."""
    sigterm_as_interrupt()
    started_s = time.time()  # a truth.npz older than this is a previous run's
    scenario = load_with_overrides(options.scenario)
    viewer = options.validate(scenario)
    os.nice(NICE)
    run = options.run
    out = Path(options.out) if options.out else default_out_dir(scenario.name)
    created = not out.exists()  # a refused dashboard removes what it made (below)
    out.mkdir(parents=True, exist_ok=True)
    live = LiveDashboard(scenario, run)  # queues from the first sample on, logs once attached
    recording = dash = truth = end_cpu_s = None
    status = 130
    try:
        with open_session(options.endpoints.config(connect_timeout_s=options.startup_timeout)) as session:
            dash = DashboardProcess(session, run, scenario, live, out, started_s)  # subscribe first
            try:
                recording = Recording(scenario, run, out, viewer, options.web_port)
                live.attach(recording.live)
                if recording.url:
                    print(f"coop dashboard: web viewer at {recording.url}", flush=True)
                dash.ready()  # after the URL: a browser opened at once misses less of the run
                status = dash.wait(options.startup_timeout)
                time.sleep(0.2)  # the last truth may trail the end message
                end_cpu_s = dash.end_cpu_s if dash.end_cpu_s is not None else time.process_time()
                dash.leave()  # the plant need not linger for it
                live.close()
                if status == 0:  # the plant's truth.npz: here only if this is the plant's --out too
                    truth = wait_for_truth(out, started_s, lambda: dash.plant_gone)
            except KeyboardInterrupt:
                print("coop dashboard: interrupted", file=sys.stderr)
                status = 130
                if dash is not None:
                    dash.leave()  # the plant need not linger while the recording is written
    finally:
        if end_cpu_s is None:
            end_cpu_s = (
                dash.end_cpu_s if dash is not None and dash.end_cpu_s is not None else time.process_time()
            )
        live.close()
        if status == 2:  # refused: the run is not this dashboard's, it leaves nothing behind
            _discard(recording, out, created)
        else:
            stats: dict = {"recording_from": None}
            if recording is not None:
                stats["recording_from"] = recording.write(truth, live.kept)
                recording.close()
            stats.update(live.stats(), **cpu_stats(live.first_truth_cpu_s, end_cpu_s), nice=os.nice(0))
            stats["end_seen_unix_s"] = dash.finished_unix_s if dash is not None else None
            (out / DASHBOARD_JSON).write_text(json.dumps(stats, indent=2) + "\n")
    if status == 2:  # refused by the plant's start-up check: one sentence
        if dash is not None:
            print(f"coop dashboard: error: {dash.message}", file=sys.stderr)
        return status
    if recording is None or dash is None:
        return status
    if recording.url and status == 0 and options.linger > 0:
        try:  # a Ctrl-C ends the linger, not the run: the recording is already written
            print(f"coop dashboard: {LINGER_LINE} {options.linger:g} s more (Ctrl-C ends it)", flush=True)
            time.sleep(options.linger)
        except KeyboardInterrupt:
            pass
    for rec in (recording.file, recording.live_rec):
        if rec is not None:
            rec.disconnect()
    if status == 130:
        return status
    print(exit_line(dash.message, stats, out), file=sys.stderr if status else sys.stdout)
    return status


def exit_line(message: str, stats: dict, out: Path) -> str:
    """The dashboard's last line: every count is the dashboard.json entry ``stats`` holds
    ("received", "rejected", "dropped", "logged_samples", "live_samples", "recording_from")."""
    counts = ", ".join(f"{v} {k}" for k, v in stats["received"].items())
    return (
        f"coop dashboard: {message}; received {counts}; {stats['rejected']} payloads rejected, "
        f"{stats['dropped']} dropped; {stats['logged_samples']} samples logged, "
        f"{stats['live_samples']} of them sent to the live viewer; "
        f"{out / 'recording.rrd'} from the {stats['recording_from']}"
    )

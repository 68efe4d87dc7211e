"""Where a study's runs go: Dask distributed, on this machine or on a cluster.

    coop study NAME [--jobs N]                    # an embedded LocalCluster of N worker processes
    coop study NAME --scheduler tcp://HOST:PORT   # an existing cluster: `dask scheduler` and
                                                  # `dask worker tcp://HOST:PORT` processes

Every run is one task, :func:`run_variant`: it simulates one variant in process
(:func:`coop.launch.inproc.run_inproc`, lockstep) in a temporary folder of the worker, and
returns what the run left behind (metrics.json, scenario.toml, and truth.npz if asked) as data,
so that a worker on another host needs no shared disk. The client writes each run's files into
``OUT/NAME/runs/LABEL/`` as the result arrives: a study that is interrupted keeps every run it
finished.

A run that fails is a result, never a crash of the study: its row names the error. A worker
that dies while running a task has that task rescheduled by Dask's scheduler on another worker
(``distributed.scheduler.allowed-failures``, 3 by default); a task that killed that many
workers is a row whose error is Dask's KilledWorker. Ctrl-C cancels every outstanding task.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import socket
import sys
import tempfile
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

from coop.errors import ConfigError, SimulationError

#: How long a client waits for an existing scheduler to answer [s].
CONNECT_TIMEOUT_S = 10.0
#: Address of the embedded LocalCluster's dashboard: a free port on localhost.
DASHBOARD_ADDRESS = "127.0.0.1:0"


def run_variant(scenario, variant, keep_truth: bool = False, keep_rosbag: bool = False) -> dict:
    """Task: run one variant; returns {"label", "metrics", "scenario_toml", "truth", "rosbag",
    "error", "worker"}. metrics is None and error a sentence if the run could not be made at all; a run
    that stopped (SimulationError, e.g. a MuJoCo instability) still has its metrics, with
    run_complete False, as run_inproc writes them. ``keep_rosbag``: "rosbag" is the run's bag
    (:mod:`coop.analysis.export`, every step), {file name: bytes}, written on the worker."""
    from coop.launch.inproc import run_inproc
    from coop.results import rundir
    from coop.scenario import with_overrides

    out = _result(variant.label, worker=f"{socket.gethostname()}:{os.getpid()}")
    with tempfile.TemporaryDirectory(prefix="coop-study-") as tmp:
        run_dir = Path(tmp)
        try:
            sc = with_overrides(scenario, **variant.overrides) if variant.overrides else scenario
            try:
                metrics = run_inproc(sc, run_dir)
            except SimulationError:
                metrics = rundir.read_metrics(run_dir)  # written from the rows before the failure
        except Exception as error:  # noqa: BLE001 - any failure of one run is that run's row
            out["error"] = f"{type(error).__name__}: {error}"
            return out
        out["metrics"] = metrics
        out["scenario_toml"] = (run_dir / rundir.SCENARIO).read_text()
        if keep_truth and (run_dir / rundir.TRUTH).is_file():
            out["truth"] = (run_dir / rundir.TRUTH).read_bytes()
        if keep_rosbag and (run_dir / rundir.TRUTH).is_file():
            from coop.analysis.export import export_run

            bag = export_run(run_dir).path
            out["rosbag"] = {f.name: f.read_bytes() for f in sorted(bag.iterdir())}
    return out


def _result(label: str, worker: str | None = None, error: str | None = None) -> dict:
    """A run's result with nothing in it yet: what :func:`run_variant` fills, and what a task
    that never returned (e.g. Dask's KilledWorker) leaves."""
    return {
        "label": label,
        "metrics": None,
        "scenario_toml": None,
        "truth": None,
        "rosbag": None,
        "error": error,
        "worker": worker,
    }


def write_run(run_dir: Path, result: dict) -> None:
    """The files of one finished run, from :func:`run_variant`'s result."""
    from coop.results import rundir

    run_dir.mkdir(parents=True, exist_ok=True)
    if result["metrics"] is not None:
        rundir.write_metrics(run_dir, result["metrics"])
    if result["scenario_toml"] is not None:
        (run_dir / rundir.SCENARIO).write_text(result["scenario_toml"])
    if result["truth"] is not None:
        (run_dir / rundir.TRUTH).write_bytes(result["truth"])
    if result.get("rosbag") is not None:
        from coop.results.rosbag import BAG_DIR

        (run_dir / BAG_DIR).mkdir(exist_ok=True)
        for name, data in result["rosbag"].items():
            (run_dir / BAG_DIR / name).write_bytes(data)
    if result["error"] is not None:
        (run_dir / "error.txt").write_text(result["error"] + "\n")


@contextlib.contextmanager
def study_client(
    jobs: int, scheduler: str | None = None, say: Callable[[str], None] | None = None
) -> Iterator:
    """A dask.distributed Client: on ``scheduler`` if given, else on an embedded LocalCluster
    of ``jobs`` single-threaded worker processes. ``say`` gets one line with the dashboard's
    address. Raises ConfigError (one sentence) if the scheduler cannot be reached."""
    from dask.distributed import Client, LocalCluster

    if say is None:
        say = lambda line: print(line, file=sys.stderr)  # noqa: E731
    # Dask logs every worker's and the scheduler's start and stop at INFO; the bar and the
    # dashboard line are what a user of the study reads. Its warnings and errors still show.
    logging.getLogger("distributed").setLevel(logging.WARNING)
    if scheduler is not None:
        if "://" not in scheduler:
            raise ConfigError("--scheduler", scheduler, "write the scheduler's address as tcp://HOST:PORT")
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as error:
            raise ConfigError(
                "--scheduler",
                scheduler,
                f"no Dask scheduler answered there within {CONNECT_TIMEOUT_S:g} s ({type(error).__name__}): "
                "start one with `dask scheduler`, or give its address",
            ) from None
        cluster = None
    else:
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise ConfigError("--jobs", jobs, "give a positive whole number of worker processes")
        # Whatever LocalCluster's start prints stays off the study's stdout (the bar's line).
        with contextlib.redirect_stdout(io.StringIO()):
            cluster = LocalCluster(
                n_workers=jobs,
                threads_per_worker=1,
                processes=True,
                dashboard_address=DASHBOARD_ADDRESS,
                silence_logs=logging.WARNING,
            )
        client = Client(cluster)
    try:
        say(f"Dask: {len(client.scheduler_info()['workers'])} workers, dashboard {client.dashboard_link}")
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_on(
    client,
    scenario,
    variants,
    out_dir: Path,
    keep_truth: bool,
    on_result: Callable[[dict], None],
    keep_rosbag: bool = False,
) -> dict:
    """Submit every variant as a task; call ``on_result`` with each result as it arrives
    (its files already written under ``out_dir/runs/LABEL``). Returns {label: result}."""
    from dask.distributed import as_completed

    token = uuid.uuid4().hex[:8]  # keys unique on a shared scheduler, across studies
    futures = {
        client.submit(
            run_variant, scenario, v, keep_truth, keep_rosbag, key=f"coop-{token}-{v.label}", pure=False
        ): v.label
        for v in variants
    }
    results: dict = {}
    try:
        for future in as_completed(futures):
            label = futures[future]
            try:
                result = future.result()
            except Exception as error:  # noqa: BLE001 - e.g. KilledWorker: the row names it
                result = _result(label, error=f"{type(error).__name__}: {error}")
            write_run(Path(out_dir) / "runs" / label, result)
            results[label] = result
            on_result(result)
    except KeyboardInterrupt:
        client.cancel(list(futures), force=True)
        raise
    return results

"""`coop study` on Dask distributed (coop/analysis/cluster.py) and the robustness study
(coop/analysis/robustness.py), with real schedulers and workers.

- 4 robustness draws of the short scenario on the embedded LocalCluster equal the same draws
  run one after the other in this process, bit for bit, and the command printed for the worst
  draw reproduces it;
- the same study on a cluster of separate processes (a `dask scheduler` and two `dask worker`
  processes started here, on localhost) gives the same rows;
- a worker killed mid-study loses no run: Dask reschedules its task on the other worker;
- a scheduler that cannot be reached is one sentence and exit 2.
"""

from __future__ import annotations

import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coop.analysis import robustness
from coop.analysis.study import run_robustness
from coop.cli import main
from coop.launch.inproc import run_inproc
from coop.results import rundir
from coop.runtime.session import free_port
from coop.scenario import load_scenario, with_overrides
from coop.scenarios import bundled
from tests.processes import HANG_GUARD_S, wait_while

SHORT = load_scenario(bundled("short"))
DRAWS = 4
DASK = Path(sys.executable).parent / "dask"


def _comparable(m: dict) -> dict:
    """metrics.json without what differs between two runs of the same physics."""
    drop = {"wall_s", "loop_wall_s", "real_time_factor", "plant_pid", "cpu_us_per_step"}
    out = {k: v for k, v in m.items() if k not in drop}
    out["robots"] = {
        r: {k: v for k, v in rm.items() if not k.startswith("compute_us") and k != "pid"}
        for r, rm in m["robots"].items()
    }
    return out


@pytest.fixture(scope="module")
def local_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("robustness-local")
    res = run_robustness(
        SHORT, "short", out / "studies", DRAWS, seed=0, jobs=2, progress=False, studies_md=out / "STUDIES.md"
    )
    return out, res


def test_the_local_cluster_equals_one_process_bit_for_bit(local_study, tmp_path):
    out, res = local_study
    for v, m in zip(res["variants"], res["metrics"]):
        alone = run_inproc(with_overrides(SHORT, **v.overrides), tmp_path / v.label)
        assert _comparable(m) == _comparable(alone), v.label
        # and the run's files came back from the worker, written as it finished
        assert _comparable(
            rundir.read_metrics(out / "studies" / "robustness" / "runs" / v.label)
        ) == _comparable(m)


def test_the_summary_and_the_worst_draws_command(local_study, tmp_path, capsys):
    out, res = local_study
    s = res["summary"]
    assert s["draws"] == DRAWS and 0 <= s["held"] <= DRAWS and len(s["worst"]) == DRAWS
    text = (out / "STUDIES.md").read_text()
    assert "<!-- study:robustness -->" in text and "Held the object" in text
    assert (out / "studies" / "robustness" / "figure.png").stat().st_size > 0
    worst = res["variants"][s["worst"][0]]
    cmd = shlex.split(robustness.command("short", worst))
    assert cmd[:2] == ["coop", "run"]
    assert main([*cmd[1:], "--no-progress", "--out", str(tmp_path / "again")]) == 0
    again = rundir.read_metrics(tmp_path / "again")
    assert _comparable(again) == _comparable(res["metrics"][s["worst"][0]])


def test_draws_do_not_depend_on_how_many(local_study):
    _, res = local_study
    first = robustness.robustness_variants(SHORT, 2, seed=0)
    assert [v.overrides for v in first] == [v.overrides for v in res["variants"][:2]]
    assert robustness.robustness_variants(SHORT, 2, seed=1)[0].overrides != first[0].overrides


@pytest.fixture
def cluster():
    """A `dask scheduler` and two `dask worker` processes on localhost, each in its own session."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    procs = [
        subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            env=env,
        )
    ]
    for _ in range(2):
        procs.append(
            subprocess.Popen(
                [DASK, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
                env=env,
            )
        )
    from dask.distributed import Client

    with Client(address, timeout=60) as client:
        client.wait_for_workers(2, timeout=60)
    yield address, procs
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=30)


def test_a_cluster_of_separate_processes_gives_the_same_rows(local_study, cluster, tmp_path):
    _, local = local_study
    address, _ = cluster
    res = run_robustness(
        SHORT, "short", tmp_path / "studies", DRAWS, seed=0, scheduler=address, progress=False,
        studies_md=tmp_path / "STUDIES.md",
    )  # fmt: skip
    assert [_comparable(m) for m in res["metrics"]] == [_comparable(m) for m in local["metrics"]]


def test_a_worker_killed_mid_study_loses_no_run(cluster, tmp_path):
    """Kill one worker (its nanny and process) once the first run is back: its running task is
    rescheduled on the other worker, and every draw ends with its metrics."""
    address, procs = cluster
    from coop.analysis import cluster as engine

    variants = robustness.robustness_variants(SHORT, 6, seed=5)
    killed = []

    def kill_after_first(result):
        if not killed:
            os.killpg(procs[1].pid, signal.SIGKILL)
            killed.append(time.monotonic())

    with engine.study_client(1, address, say=lambda _: None) as client:
        results = engine.run_on(client, SHORT, variants, tmp_path, False, kill_after_first)
    assert killed and procs[1].wait(timeout=30) == -signal.SIGKILL
    assert sorted(results) == sorted(v.label for v in variants)
    assert all(r["error"] is None and r["metrics"]["steps"] == SHORT.n_steps for r in results.values())
    assert all((tmp_path / "runs" / v.label / rundir.METRICS).is_file() for v in variants)


def test_an_unreachable_scheduler_is_one_sentence_exit_2(tmp_path, capsys):
    port = free_port()  # nothing listens there
    code = main(
        [
            "study",
            "robustness",
            "--draws",
            "1",
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
            "--out",
            str(tmp_path),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and err.count("coop: error:") == 1 and "Traceback" not in err
    assert "--scheduler" in err and "dask scheduler" in err


def test_ctrl_c_cancels_the_study_keeps_its_finished_runs_and_exits_130(tmp_path):
    out = tmp_path / "studies"
    p = subprocess.Popen(
        [
            Path(sys.executable).parent / "coop",
            "study",
            "robustness",
            "--draws",
            "12",
            "--jobs",
            "1",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    runs = out / "robustness" / "runs"
    # As long as the study lives: its first run took more than 120 s on a host at load 12-18
    # (benchmarks/stress, 2026-12-24).
    wait_while(p, lambda: bool(list(runs.glob("*/metrics.json"))), "no run of the study finished", 0.2)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=HANG_GUARD_S)
    assert p.returncode == 130, err[-2000:]
    assert "interrupted" in err and "Traceback" not in err
    finished = list(runs.glob("*/metrics.json"))
    assert 1 <= len(finished) < 12  # what finished is kept; the rest was cancelled
    assert not (out / "robustness" / "table.md").exists()  # no table of a partial study

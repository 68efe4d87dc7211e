"""One pytest run under one condition: its outcomes (from :mod:`benchmarks.stress.record`),
its wall time and the host's load while it ran."""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

from benchmarks import procfs
from benchmarks.stress.conditions import REPO, condition, loadavg


def _outcomes(record: Path) -> dict:
    """Per test its worst outcome over setup, call and teardown, with the first failure's reason."""
    tests: dict = {}
    if not record.exists():
        return tests
    for line in record.read_text().splitlines():
        r = json.loads(line)
        t = tests.setdefault(r["nodeid"], {"outcome": "passed", "reason": "", "duration_s": 0.0})
        t["duration_s"] = round(t["duration_s"] + r["duration_s"], 3)
        if r["outcome"] == "failed" and t["outcome"] != "failed":
            t["outcome"] = "failed" if r["when"] == "call" else "error"
            t["reason"] = (f"[{r['when']}] " if r["when"] != "call" else "") + r["reason"]
        elif r["outcome"] == "skipped" and t["outcome"] == "passed":
            t["outcome"], t["reason"] = "skipped", r["reason"]
    return tests


class _LoadSampler:
    """The host's 1-minute load average every ``every_s`` while a run lasts."""

    def __init__(self, every_s: float = 10.0):
        self.samples: list[float] = [loadavg()]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(every_s,), daemon=True)
        self._thread.start()

    def _run(self, every_s: float) -> None:
        while not self._stop.wait(every_s):
            self.samples.append(loadavg())

    def close(self) -> dict:
        self._stop.set()
        self._thread.join()
        s = self.samples
        return {"median": round(statistics.median(s), 2), "min": round(min(s), 2), "max": round(max(s), 2)}


def run_pytest(name: str, pytest_args: list[str], work: Path, timeout_s: float) -> dict:
    """``python -m pytest PYTEST_ARGS`` under condition ``name``; its results.

    The pytest process gets its own process group, so a run that overruns ``timeout_s`` is
    stopped with everything it started in that group (SIGTERM, then SIGKILL).
    """
    work.mkdir(parents=True, exist_ok=True)
    record = work / "record.jsonl"
    record.unlink(missing_ok=True)
    argv = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "benchmarks.stress.record"]
    argv += pytest_args
    started = time.time()
    with condition(name) as setup:
        env = {**os.environ, **setup.env, "STRESS_RECORD": str(record)}
        cmd = setup.command(argv)
        load = _LoadSampler()
        t0 = time.monotonic()
        with open(work / "pytest.log", "w") as log:
            proc = subprocess.Popen(
                cmd, cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
            )
            timed_out = interrupted = False
            try:
                proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                timed_out = True
            except KeyboardInterrupt:  # the harness was stopped: keep what this run recorded
                interrupted = True
            finally:
                if proc.poll() is None:  # overran, or the harness was stopped
                    # the roles its tests started have sessions of their own: not in its group
                    below = procfs.descendants(proc.pid)
                    os.killpg(proc.pid, signal.SIGTERM)
                    try:
                        proc.wait(30)
                    except subprocess.TimeoutExpired:
                        os.killpg(proc.pid, signal.SIGKILL)
                        proc.wait()
                    setup.notes["suite_left_behind_killed"] = procfs.kill_left(below)
        wall_s = time.monotonic() - t0
        load_figures = load.close()
    tests = _outcomes(record)
    counts: dict = {}
    for t in tests.values():
        counts[t["outcome"]] = counts.get(t["outcome"], 0) + 1
    return {
        "condition": name,
        "command": cmd,
        "env": setup.env,
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
        "wall_s": round(wall_s, 1),
        "exit_status": proc.returncode,
        "timed_out": timed_out,
        "interrupted": interrupted,
        "load_1min": load_figures,
        "counts": counts,
        "failed": {k: t for k, t in tests.items() if t["outcome"] in ("failed", "error")},
        "durations_s": {k: t["duration_s"] for k, t in tests.items()},
        "notes": setup.notes,
        "log": str(work / "pytest.log"),
    }

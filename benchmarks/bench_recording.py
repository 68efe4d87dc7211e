"""The dashboard's end of run: every step of a run's truth.npz into a fresh recording.rrd.

    .venv/bin/python benchmarks/bench_recording.py RUN_DIR [--repeats 3]

RUN_DIR is a finished run's directory (``coop run --out RUN_DIR``: its scenario.toml and
truth.npz). Each repeat does what ``coop dashboard`` does once the run ended
(:class:`dashboards.process.Recording`): open the file stream with the static scene,
``load_columns`` the truth, ``send_columns`` every step, flush; it prints one JSON line of wall
and CPU seconds (every thread: Rerun encodes on its own) for each stage, and the poses alone
(``SceneGeometry.poses``). Compare two trees by running this with each on PYTHONPATH, in turn.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from coop.scenario import load_scenario
from dashboards.process import Recording
from dashboards.truth_file import load_columns


def _timed(f):
    wall, cpu = time.perf_counter(), time.process_time()
    out = f()
    return out, round(time.perf_counter() - wall, 3), round(time.process_time() - cpu, 3)


def once(run_dir: Path) -> dict:
    scenario = load_scenario(run_dir / "scenario.toml")
    with tempfile.TemporaryDirectory() as out:
        rec, open_wall, open_cpu = _timed(lambda: Recording(scenario, "bench", Path(out), "none"))
        cols, load_wall, load_cpu = _timed(
            lambda: load_columns(run_dir / "truth.npz", scenario, rec.n_joints)
        )
        _, send_wall, send_cpu = _timed(lambda: rec.file_logger.send_columns(cols))
        _, close_wall, close_cpu = _timed(rec.close)
        with np.load(run_dir / "truth.npz") as f:
            q = {r: f[f"{r}.q"] for r in scenario.robot_names}
            pos, quat = f["object.pos"], f["object.quat"]
        _, poses_wall, _ = _timed(lambda: rec.geometry.poses(q, pos, quat))
    return {
        "steps": len(pos),
        "open_s": [open_wall, open_cpu],
        "load_s": [load_wall, load_cpu],
        "send_s": [send_wall, send_cpu],
        "close_s": [close_wall, close_cpu],
        "poses_wall_s": poses_wall,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="a finished run's directory (scenario.toml, truth.npz)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    for _ in range(args.repeats):
        print(json.dumps(once(args.run_dir)), flush=True)


if __name__ == "__main__":
    main()

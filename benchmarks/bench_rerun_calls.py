"""What one Rerun `send_columns` call costs the dashboard, by archetype (rerun-sdk's own API).

    .venv/bin/python benchmarks/bench_rerun_calls.py

A recording stream saved to a temporary .rrd, 10 rows a call (one 0.1 s flush of 100 Hz
truth samples), 2000 calls each after 200 warm-up calls, wall time per call [µs]. The
dashboard makes 33 such calls a flush for two robots (dashboards/series.py and scene3d.py):
9 Scalars and 2 Arrows3D per robot, and 11 Transform3D geom poses (as quaternions since
f302807 and 9645458, 2026-12-17, the arms' bases no longer among them: the matrix row is there to compare).
"Scalars, 3 series" is one entity holding three series: a call costs the same whatever its
width.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import rerun as rr

ROWS, CALLS = 10, 2000


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        rec = rr.RecordingStream("bench_rerun_calls")
        rec.save(str(Path(tmp) / "bench.rrd"))
        idx = [rr.TimeColumn("sim_time", duration=np.arange(ROWS) * 1e-3)]
        v = np.random.default_rng(0).normal(size=(ROWS, 3))
        R = np.tile(np.eye(3), (ROWS, 1, 1))
        xyzw = np.tile([0.0, 0.0, 0.0, 1.0], (ROWS, 1))
        cells = {
            "Scalars": lambda i: rec.send_columns(
                f"a/{i % 20}", indexes=idx, columns=rr.Scalars.columns(scalars=v[:, 0])
            ),
            "Scalars, 3 series": lambda i: rec.send_columns(
                f"a3/{i % 20}", indexes=idx, columns=rr.Scalars.columns(scalars=v)
            ),
            "Arrows3D": lambda i: rec.send_columns(
                f"w/{i % 4}", indexes=idx, columns=rr.Arrows3D.columns(vectors=v, origins=v)
            ),
            "Transform3D (mat3x3)": lambda i: rec.send_columns(
                f"g/{i % 13}", indexes=idx, columns=rr.Transform3D.columns(translation=v, mat3x3=R)
            ),
            "Transform3D (quaternion)": lambda i: rec.send_columns(
                f"q/{i % 13}", indexes=idx, columns=rr.Transform3D.columns(translation=v, quaternion=xyzw)
            ),
        }
        print(f"send_columns, {ROWS} rows a call, wall per call [µs]")
        for name, call in cells.items():
            for i in range(200):
                call(i)
            start = time.perf_counter()
            for i in range(CALLS):
                call(i)
            print(f"  {name:26s} {(time.perf_counter() - start) / CALLS * 1e6:7.1f}")
        rec.flush()


if __name__ == "__main__":
    main()

"""The recording's every-step source: the plant's ``DIR/truth.npz``, read once the run ended.

The plant writes truth.npz (one row per control step, :mod:`coop.results.recording`) into its
``--out`` after it published the EndMsg (:mod:`plant.process`), through
:func:`coop.results.rundir.write_truth`: to a temporary name, renamed into place when
complete, so a truth.npz that exists is whole. A dashboard started by ``coop run`` shares that
directory and waits for the file (:func:`wait_for_truth`); one on another host (its own
``--out``) finds none and records what came live instead (dashboard.json's "recording_from").

The file is read as untrusted input all the same (it may be a stale or foreign one): an older
file than this dashboard is ignored, and :func:`load_columns` checks every array's dtype and
shape before anything is sent to Rerun.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from coop.results.rundir import TRUTH
from dashboards.series import Columns

#: Longest wait for truth.npz after the EndMsg [s]. The plant writes it after its summary: the
#: paper's 90 000 rows took about 2 s (compression) on a loaded 2-core host.
TRUTH_WAIT_S = 20.0
#: Once the plant's token is gone, the file is either there (it is renamed into place before
#: the plant leaves) or will not come; this margin covers the file system's order [s].
GONE_GRACE_S = 0.5
POLL_S = 0.05


def wait_for_truth(
    out: Path, since_s: float, plant_gone: Callable[[], bool], wait_s: float = TRUTH_WAIT_S
) -> Path | None:
    """``out/truth.npz`` once it exists and is this run's, or None.

    Args:
        out: the dashboard's run directory.
        since_s: wall clock (``time.time()``) when this dashboard started [s]: a file modified
            before is a previous run's, left in a reused ``--out``.
        plant_gone: whether the plant's liveliness token has gone (then stop GONE_GRACE_S later).
        wait_s: longest wait [s].
    """
    path = Path(out) / TRUTH
    deadline = time.monotonic() + wait_s
    gone_at = None
    while True:
        try:
            if path.stat().st_mtime >= since_s:
                return path
        except OSError:
            pass  # not there yet
        now = time.monotonic()
        if gone_at is None and plant_gone():
            gone_at = now
        if now > deadline or (gone_at is not None and now - gone_at > GONE_GRACE_S):
            return None
        time.sleep(POLL_S)


def _array(f, key: str, n_rows: int | None, width: int | None) -> np.ndarray:
    """Array ``key`` of the open npz ``f``: finite-sized floats of (n_rows,) or (n_rows, width)."""
    if key not in f.files:
        raise ValueError(f"truth.npz has no {key!r}")
    a = f[key]
    want = (n_rows,) if width is None else (n_rows, width)
    if a.dtype.kind != "f" or a.ndim != len(want) or (n_rows is not None and a.shape != want):
        raise ValueError(f"truth.npz {key!r}: {a.dtype} {a.shape}, expected float {want}")
    if width is not None and a.shape[1] != width:
        raise ValueError(f"truth.npz {key!r}: {a.shape}, expected {width} columns")
    return a.astype(float, copy=False)


def load_columns(path: Path, scenario, n_joints: dict[str, int]) -> Columns:
    """Every row of ``path`` as :class:`Columns` (world frame, SI units; torque row k at t_k,
    the observation error from "R.qdot_est" - "R.qdot"); ValueError if an array is missing or
    of the wrong dtype or shape, or the times do not increase."""
    with np.load(path, allow_pickle=False) as f:
        t = _array(f, "t", None, None)
        n = len(t)
        if n == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError(f"truth.npz 't': {n} rows, not finite and increasing")
        per = {}
        for r in scenario.robot_names:
            nj = n_joints[r]
            per[r] = {
                key: _array(f, f"{r}.{key}", n, width)
                for key, width in (("q", nj), ("qdot", nj), ("qdot_est", nj), ("tau", nj))
                + (("force_world", 3), ("tip_pos", 3))
            }
        object_pos = _array(f, "object.pos", n, 3)
        object_quat = _array(f, "object.quat", n, 4)
    starts = np.array([p.start_s for p in scenario.phases])
    names = [p.name for p in scenario.phases]
    # scenario.phase_at(t) for every row: the last phase started at or before t, else the first
    which = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(names) - 1)
    return Columns(
        t=t,
        phase=[names[i] for i in which],
        q={r: v["q"] for r, v in per.items()},
        qdot={r: v["qdot"] for r, v in per.items()},
        qdot_hat={r: v["qdot_est"] for r, v in per.items()},
        tau={r: v["tau"] for r, v in per.items()},
        tau_t=t,
        force_world={r: v["force_world"] for r, v in per.items()},
        tip_pos={r: v["tip_pos"] for r, v in per.items()},
        object_pos=object_pos,
        object_quat=object_quat,
    )

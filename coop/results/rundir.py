"""The run directory every later part reads: metrics.json, truth.npz and scenario.toml."""

from __future__ import annotations

import json
import math
import os
import time
import zipfile
from pathlib import Path

import numpy as np
import tomli_w

from coop.errors import ConfigError
from coop.scenario import scenario_to_dict

METRICS = "metrics.json"
TRUTH = "truth.npz"
SCENARIO = "scenario.toml"
#: zlib level of truth.npz's deflate (np.savez_compressed's is 6): see :func:`write_truth`.
TRUTH_ZLIB_LEVEL = 1


def default_out_dir(scenario_name: str) -> Path:
    """``runs/<scenario>-<time>``: the run directory when no ``--out`` is given."""
    return Path("runs") / f"{scenario_name}-{time.strftime('%Y%m%d-%H%M%S')}"


def check_out_dir(out: Path, flag: str = "--out") -> None:
    """ConfigError unless ``out`` can be a run directory: an existing directory, or one that
    can be made (its nearest existing parent is a directory this process may write). Checked
    before anything starts: a run must not find out at its end that it cannot write."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(flag, str(out), "it is a file: give a directory (an existing or a new one)")
    parent = out if out.exists() else next((p for p in out.absolute().parents if p.exists()), None)
    if parent is None or not parent.is_dir():
        raise ConfigError(flag, str(out), f"{parent} is a file, not a directory: give another path")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(flag, str(out), f"{parent} is not writable: give a directory you can write")


def _json_safe(value):
    """NaN and inf are not JSON: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def write_scenario(out_dir: Path, scenario) -> None:
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    (Path(out_dir) / SCENARIO).write_text(tomli_w.dumps(scenario_to_dict(scenario)))


def write_truth(out_dir: Path, truth: dict[str, np.ndarray]) -> None:
    """Write truth.npz atomically: a dashboard waits for it (dashboards.truth_file), and must
    never read a half-written file, so it is written under another name and renamed."""
    final = Path(out_dir) / TRUTH
    tmp = final.with_name(f".{TRUTH}.{os.getpid()}.tmp")
    # np.savez_compressed's layout (one "<name>.npy" per array, deflated, zip64) at zlib's
    # level 1 instead of its fixed 6: the paper's truth is 36.4 MB instead of 36.2 (float64
    # state barely compresses) and takes 1.3 instead of 1.9 s (BENCHMARKS.md); np.load reads both.
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=TRUTH_ZLIB_LEVEL) as zf:
        for name, array in truth.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(array), allow_pickle=False)
    os.replace(tmp, final)


def write_metrics(out_dir: Path, metrics: dict) -> None:
    (Path(out_dir) / METRICS).write_text(json.dumps(_json_safe(metrics), indent=2) + "\n")


def read_truth(out_dir: Path) -> dict[str, np.ndarray]:
    with np.load(Path(out_dir) / TRUTH) as f:
        return {k: f[k] for k in f.files}


def read_metrics(out_dir: Path) -> dict:
    return json.loads((Path(out_dir) / METRICS).read_text())

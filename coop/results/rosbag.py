"""A run directory as a rosbag2 bag with MCAP storage: what ROS 2 tools open.

    export_bag(RUN_DIR)            -> RUN_DIR/rosbag2/{metadata.yaml, rosbag2.mcap}
    export_bag(RUN_DIR, out=PATH, every=10, force=True)

The bag is written by ``rosbags`` (its rosbag2 Writer, MCAP storage with zstd chunks, rosbag2
metadata version 8: Iron and later read it) from its bundled ROS 2 Jazzy type store: standard
message types, CDR, each topic's type hash (RIHS01) in metadata.yaml. The topics, frames and
units are those of :mod:`coop.results.bag_topics`; the 3-D scene, if given, is a
:class:`coop.results.bag_scene.BagScene` (built from MuJoCo's model by the caller).

Time: every message's log time and header stamp is the sim time t of its row, on the epoch
t = 0 = 0 ns, the run's start (a stamp reads as seconds since the start of the run, shown by
tools as 1970-01-01); stamp [ns] = round(t [s] * 1e9). Every control step is a row unless
``every`` = N > 1 keeps rows 0, N, 2N, ... The bag's ``custom_data`` (metadata.yaml, and the
MCAP file's "rosbag2" metadata record) holds ``coop.every``, ``coop.epoch``, ``coop.rows``,
``coop.control_period_s``, ``coop.metrics_json`` (metrics.json) and ``coop.scenario_toml``
(the resolved scenario).

The bag is written under a temporary name beside ``out`` and renamed to it when complete; on
any failure the temporary folder is removed, so ``out`` is either absent or a whole bag. Bad
input (not a run directory, no truth.npz, an unwritable or existing ``out`` without ``force``,
``every`` < 1) is a :class:`coop.errors.ConfigError` naming the path and the fix.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from coop.errors import ConfigError
from coop.results import bag_serialize, rundir
from coop.results.bag_scene import BagScene, markers
from coop.results.bag_topics import TopicBuilder
from coop.scenario import load_scenario

#: The default bag folder inside a run directory.
BAG_DIR = "rosbag2"
#: rosbag2 metadata version: 8 is Iron's and is read by Iron, Jazzy, Kilted and later (9, which
#: rosbags writes by default, changed the QoS format, and Iron cannot read it).
BAG_VERSION: Literal[8] = 8

#: (scenario, truth cut to the exported rows) -> the scene drawn in the bag, or None.
SceneFactory = Callable[[object, dict[str, np.ndarray]], BagScene | None]


@dataclass(frozen=True)
class BagSummary:
    """What :func:`export_bag` wrote: the bag folder, its rows, messages and bytes."""

    path: Path
    rows: int
    messages: int
    size_bytes: int


def stamps_ns(t_s: np.ndarray) -> np.ndarray:
    """Stamps [ns] of sim times ``t_s`` [s] on the epoch t = 0 = 0 ns (module docstring)."""
    return np.rint(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)


def _check_run(run_dir: Path) -> None:
    if not run_dir.is_dir():
        raise ConfigError(
            "RUN_DIR", str(run_dir), "give a run directory written by `coop run` (this is not a folder)"
        )
    for name in (rundir.SCENARIO, rundir.METRICS):
        if not (run_dir / name).is_file():
            raise ConfigError(
                "RUN_DIR",
                str(run_dir),
                f"give a run directory written by `coop run` (this folder has no {name})",
            )
    if not (run_dir / rundir.TRUTH).is_file():
        raise ConfigError(
            "RUN_DIR",
            str(run_dir),
            f"this run has no {rundir.TRUTH} to export: run it again "
            "(a study keeps each run's truth with --keep-truth, or its bag with --keep-rosbag)",
        )


def _check_out(out: Path, force: bool) -> None:
    if out.exists() and not force:
        raise ConfigError(
            "--out", str(out), "it exists already: give --force to replace it, or another --out"
        )
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", str(out), "it is a file, not a bag: remove it or give another --out")
    parent = out.parent
    if not parent.is_dir():
        raise ConfigError(
            "--out", str(out), f"its folder {parent} does not exist: create it or give another --out"
        )
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(
            "--out", str(out), f"its folder {parent} is not writable: give an --out you can write to"
        )


#: The arrays of truth.npz a bag is made of (coop.results.recording), per robot and of the object.
ROBOT_ARRAYS = (
    "q",
    "qdot",
    "tau",
    "q_measured",
    "qdot_est",
    "force_world",
    "force_desired",
    "tip_pos",
    "tip_pos_desired",
)
OBJECT_ARRAYS = ("t", "object.pos", "object.quat")


def _check_truth(run_dir: Path, scenario, truth: dict[str, np.ndarray]) -> None:
    needed = list(OBJECT_ARRAYS) + [f"{r}.{a}" for r in scenario.robot_names for a in ROBOT_ARRAYS]
    missing = [k for k in needed if k not in truth]
    if missing:
        raise ConfigError(
            "RUN_DIR",
            str(run_dir),
            f"its {rundir.TRUTH} has no array {missing[0]!r}: run it again with this version",
        )
    if len(truth["t"]) == 0:
        raise ConfigError(
            "RUN_DIR", str(run_dir), f"its {rundir.TRUTH} has no rows: run it for at least one step"
        )


def export_bag(
    run_dir: Path,
    out: Path | None = None,
    every: int = 1,
    force: bool = False,
    scene: SceneFactory | None = None,
    workers: int | None = None,
) -> BagSummary:
    """Write the bag of ``run_dir`` to ``out`` (default ``run_dir/rosbag2``); module docstring.
    ``workers``: processes that serialize the messages (:mod:`coop.results.bag_serialize`;
    None: its worker_count(), none on 2 cores; 0: none beside this one)."""
    run_dir = Path(run_dir)
    out = Path(out) if out is not None else run_dir / BAG_DIR
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ConfigError("--every", every, "give a positive whole number of steps (1: every step)")
    _check_run(run_dir)
    _check_out(out, force)
    scenario = load_scenario(run_dir / rundir.SCENARIO)
    truth = {k: v[::every] for k, v in rundir.read_truth(run_dir).items()}
    _check_truth(run_dir, scenario, truth)
    built = scene(scenario, truth) if scene is not None else None
    custom = {
        "coop.every": str(every),
        "coop.rows": str(len(truth["t"])),
        "coop.control_period_s": repr(float(scenario.control_period_s)),
        "coop.epoch": "t = 0 s of the run is stamp 0 ns; stamp [ns] = round(t [s] * 1e9)",
        "coop.metrics_json": (run_dir / rundir.METRICS).read_text(),
        "coop.scenario_toml": (run_dir / rundir.SCENARIO).read_text(),
    }
    tmp = out.parent / f".{out.name}.{os.getpid()}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)  # a folder left by a killed export of this pid
    try:
        try:
            tmp.mkdir()
        except OSError as error:
            raise ConfigError(
                "--out",
                str(out),
                f"cannot write beside it ({error.strerror}): give an --out you can write to",
            ) from None
        messages = _write(tmp / out.name, scenario, truth, built, custom, workers)
        _replace(tmp / out.name, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    size = sum(f.stat().st_size for f in out.iterdir())
    return BagSummary(out, len(truth["t"]), messages, size)


def _replace(new: Path, out: Path) -> None:
    """Move the complete bag ``new`` to ``out``; an old bag there goes only once the new one is in."""
    if out.exists():
        old = out.parent / f".{out.name}.{os.getpid()}.old"
        os.replace(out, old)
        os.replace(new, out)
        shutil.rmtree(old)
    else:
        os.replace(new, out)


def _write(
    path: Path,
    scenario,
    truth: dict[str, np.ndarray],
    scene: BagScene | None,
    custom: dict,
    workers: int | None,
) -> int:
    """Write the bag folder ``path`` (which must not exist); returns its message count."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

    store = bag_serialize.typestore()
    builder = TopicBuilder(scenario, truth, scene, store)
    ns = stamps_ns(truth["t"]).tolist()
    first = bag_serialize.stamp_of(store, ns[0])
    forever = QosTime(2**31 - 1, 2**32 - 1)  # rosbag2's "infinite" duration
    latched_qos = Qos(
        QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
        forever, forever, QosLiveliness.AUTOMATIC, forever, False,
    )  # fmt: skip
    writer = Writer(path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    for key, value in custom.items():
        writer.set_custom_data(key, value)
    serialize, count = store.serialize_cdr, 0
    writer.open()
    try:
        once = [("/tf_static", "tf2_msgs/msg/TFMessage", builder.tf_static(first))]
        if scene is not None:
            once.append(
                ("/scene/markers", "visualization_msgs/msg/MarkerArray", markers(scene, store, first))
            )
        for topic, msgtype, message in once:
            conn = writer.add_connection(topic, msgtype, typestore=store, offered_qos_profiles=[latched_qos])
            writer.write(conn, ns[0], serialize(message, msgtype))
            count += 1
        conns = [writer.add_connection(t.name, t.msgtype, typestore=store) for t in builder.row_topics()]
        phases = dict(builder.phase_changes())
        phase_conn = writer.add_connection("/phase", "std_msgs/msg/String", typestore=store)
        String, write = store.types["std_msgs/msg/String"], writer.write
        for i, messages in bag_serialize.serialized_rows(builder, ns, workers):
            t_ns = ns[i]
            if i in phases:
                write(phase_conn, t_ns, serialize(String(data=phases[i]), "std_msgs/msg/String"))
                count += 1
            for conn, data in zip(conns, messages):
                write(conn, t_ns, data)
            count += len(messages)
        writer.close()
    except BaseException:
        writer.abort()  # closes the file; the caller removes the folder
        raise
    return count

"""`coop export`: a run's rosbag2 bag (MCAP), and the two writer libraries against each other.

    .venv/bin/python benchmarks/bench_export.py RUN_DIR [--repeats 3] [--compare] [--rows N]

RUN_DIR is a finished run's directory (``coop run --scenario paper --transport inproc
--no-dashboard --out RUN_DIR``: 90 000 steps). Each repeat is a whole ``coop export RUN_DIR``
(:func:`coop.analysis.export.export_run`, every step, into a fresh folder) with the default
worker processes and with none (``workers=0``: one process), alternated; it prints one JSON
line per repeat (wall, this process's CPU and its workers' CPU seconds, messages, the bag's
bytes) and the medians.

``--compare`` then times the libraries on the same messages, each in one process, over the
first ``--rows`` rows (default: all), in CPU seconds: ``rosbags`` (``Typestore.serialize_cdr`` and its rosbag2
``Writer``, MCAP storage, zstd chunks) against ``mcap`` with ``mcap-ros2-support``
(``mcap_ros2.writer.Writer.write_message``: its serializer and MCAP writer, zstd chunks),
given the messages as the dicts it takes. Only the library calls count, not the building of
the messages; mcap's figure leaves out the metadata.yaml it would also need.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from coop.analysis.export import export_run, mujoco_scene
from coop.results import bag_serialize, rundir
from coop.results.bag_topics import TopicBuilder
from coop.results.rosbag import stamps_ns
from coop.scenario import load_scenario


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _export(run_dir: Path, workers: int | None) -> dict:
    with tempfile.TemporaryDirectory(dir=run_dir.parent) as tmp:
        wall, cpu, children = time.perf_counter(), time.process_time(), _children_cpu_s()
        bag = export_run(run_dir, Path(tmp) / "bag", workers=workers)
        return {
            "workers": "default" if workers is None else workers,
            "wall_s": round(time.perf_counter() - wall, 2),
            "cpu_s": round(time.process_time() - cpu, 2),
            "workers_cpu_s": round(_children_cpu_s() - children, 2),
            "messages": bag.messages,
            "bytes": bag.size_bytes,
        }


def _as_dict(msg):
    """A rosbags message as the nested dict mcap_ros2 takes (arrays as lists)."""
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if isinstance(msg, list):
        return [_as_dict(m) for m in msg]
    if dataclasses.is_dataclass(msg):
        return {f.name: _as_dict(getattr(msg, f.name)) for f in dataclasses.fields(msg)}
    return msg


def _cpu(loop) -> float:
    start = time.process_time()
    loop()
    return time.process_time() - start


def compare(run_dir: Path, rows: int | None) -> dict:
    """CPU seconds in each library's calls for the same rows' messages (module docstring): each
    loop's CPU time less that of the same loop building its messages and calling nothing (CPU
    time, not wall: a loaded host's preemptions fall on the wall clock of whichever call runs)."""
    from mcap_ros2.writer import Writer as McapRos2Writer
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

    scenario = load_scenario(run_dir / rundir.SCENARIO)
    truth = {k: v[:rows] for k, v in rundir.read_truth(run_dir).items()}
    store = bag_serialize.typestore()
    builder = TopicBuilder(scenario, truth, mujoco_scene(scenario, truth), store)
    topics = builder.row_topics()
    ns = stamps_ns(truth["t"]).tolist()
    stamps = [bag_serialize.stamp_of(store, t_ns) for t_ns in ns]

    def each(call, as_dict: bool = False) -> None:
        for i, t_ns in enumerate(ns):
            for j, t in enumerate(topics):
                msg = t.build(i, stamps[i])
                call(j, t_ns, _as_dict(msg) if as_dict else msg)

    with tempfile.TemporaryDirectory(dir=run_dir.parent) as tmp:
        w = Writer(Path(tmp) / "rosbags", version=8, storage_plugin=StoragePlugin.MCAP)
        w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        w.open()
        conns = [w.add_connection(t.name, t.msgtype, typestore=store) for t in topics]

        def rosbags_call(j, t_ns, msg):
            w.write(conns[j], t_ns, store.serialize_cdr(msg, topics[j].msgtype))

        rosbags_s = _cpu(lambda: each(rosbags_call)) + _cpu(w.close) - _cpu(lambda: each(lambda *a: None))

        with open(Path(tmp) / "mcap.mcap", "wb") as f:
            m = McapRos2Writer(f)
            defs = {t.msgtype: store.generate_msgdef(t.msgtype, ros_version=2)[0] for t in topics}
            schemas = {k: m.register_msgdef(k, v) for k, v in defs.items()}

            def mcap_call(j, t_ns, msg):
                m.write_message(
                    topics[j].name, schemas[topics[j].msgtype], msg, log_time=t_ns, publish_time=t_ns
                )

            mcap_s = (
                _cpu(lambda: each(mcap_call, as_dict=True))
                + _cpu(m.finish)
                - _cpu(lambda: each(lambda *a: None, as_dict=True))
            )
    return {
        "rows": len(ns),
        "messages": len(ns) * len(topics),
        "rosbags_cpu_s": round(rosbags_s, 2),
        "mcap_ros2_cpu_s": round(mcap_s, 2),
        "mcap_over_rosbags": round(mcap_s / rosbags_s, 2),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="a finished run's directory (scenario.toml, truth.npz)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--compare", action="store_true", help="also time rosbags against mcap + mcap-ros2-support"
    )
    ap.add_argument("--rows", type=int, default=None, help="--compare: the first ROWS rows only")
    args = ap.parse_args()
    results: dict[str, list[dict]] = {"default": [], "0": []}
    for _ in range(args.repeats):  # alternated, so that a change of the host's load hits both
        for workers in (None, 0):
            r = _export(args.run_dir, workers)
            results[str(r["workers"])].append(r)
            print(json.dumps(r), flush=True)
    for key, rs in results.items():
        if not rs:  # --repeats 0: the comparison alone
            continue
        print(
            json.dumps(
                {
                    "workers": key,
                    "median_wall_s": statistics.median(r["wall_s"] for r in rs),
                    "median_cpu_s": statistics.median(r["cpu_s"] for r in rs),
                    "bytes": rs[0]["bytes"],
                    "messages": rs[0]["messages"],
                }
            )
        )
    if args.compare:
        print(json.dumps(compare(args.run_dir, args.rows)), flush=True)
    sys.exit(0)


if __name__ == "__main__":
    main()

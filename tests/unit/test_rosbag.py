"""The pure parts of `coop export` (coop/results/rosbag.py, bag_topics.py, bag_scene.py): stamps,
markers, phase changes, and the bad inputs refused before anything is written (no simulation)."""

from __future__ import annotations

import numpy as np
import pytest

from coop.cli.main import main
from coop.errors import ConfigError
from coop.results import rundir
from coop.results.bag_scene import BagScene, Shape, markers
from coop.results.bag_topics import TopicBuilder
from coop.results.rosbag import export_bag, stamps_ns
from coop.scenario import load_scenario
from coop.scenarios import bundled


@pytest.fixture(scope="module")
def typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def test_stamps_are_the_sim_time_in_whole_nanoseconds():
    t = np.arange(90_000) * 0.001  # the paper's rows, as the Recorder makes them
    assert np.array_equal(stamps_ns(t), np.arange(90_000, dtype=np.int64) * 1_000_000)
    assert np.array_equal(stamps_ns(np.arange(5) * 0.0005), [0, 500_000, 1_000_000, 1_500_000, 2_000_000])


def test_a_capsule_is_a_cylinder_and_two_spheres_and_scales_are_full_sizes(typestore):
    stamp = typestore.types["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    scene = BagScene(
        shapes=[
            Shape("geom/arm", "capsule", (0.05, 0.15), (1.0, 0.0, 0.0, 1.0)),
            Shape("geom/box", "box", (0.1, 0.2, 0.3), (0.0, 1.0, 0.0, 1.0), center_m=(0.3, 0.0, -0.001)),
            Shape(
                "geom/prism", "mesh", (), (0.0, 0.0, 1.0, 1.0), triangles_m=np.arange(18.0).reshape(2, 3, 3)
            ),
        ]
    )
    m = markers(scene, typestore, stamp).markers
    Marker = typestore.types["visualization_msgs/msg/Marker"]
    assert [(x.header.frame_id, x.type) for x in m] == [
        ("geom/arm", Marker.CYLINDER),
        ("geom/arm", Marker.SPHERE),
        ("geom/arm", Marker.SPHERE),
        ("geom/box", Marker.CUBE),
        ("geom/prism", Marker.TRIANGLE_LIST),
    ]
    assert (m[0].scale.x, m[0].scale.y, m[0].scale.z) == (0.1, 0.1, 0.3)
    assert [x.pose.position.z for x in m[1:3]] == [-0.15, 0.15] and m[1].scale.x == 0.1
    assert (m[3].scale.x, m[3].scale.y, m[3].scale.z) == (0.2, 0.4, 0.6)
    assert (m[3].pose.position.x, m[3].pose.position.z) == (0.3, -0.001)
    assert [(p.x, p.y, p.z) for p in m[4].points] == [tuple(v) for v in np.arange(18.0).reshape(6, 3)]
    assert all(x.frame_locked and x.lifetime.sec == 0 and x.action == Marker.ADD for x in m)
    assert len({(x.ns, x.id) for x in m}) == len(m)  # every marker its own (ns, id)


@pytest.mark.parametrize("every", [1, 10])
def test_the_phase_is_sent_at_the_first_row_and_where_it_changes(typestore, every):
    scenario = load_scenario(bundled("short"))
    t = (np.arange(6000) * scenario.control_period_s)[::every]
    changes = TopicBuilder(scenario, {"t": t}, None, typestore).phase_changes()
    # short.toml: approach 0 s, lift 2 s, circles 3 s, put_down 4 s, return 5 s
    assert changes == [
        (0, "approach"),
        (2000 // every, "lift"),
        (3000 // every, "circles"),
        (4000 // every, "put_down"),
        (5000 // every, "return"),
    ]


def test_the_tf_static_places_each_base_at_its_pose(typestore):
    scenario = load_scenario(bundled("paper"))
    stamp = typestore.types["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    tf = TopicBuilder(scenario, {"t": np.zeros(1)}, None, typestore).tf_static(stamp)
    by_frame = {x.child_frame_id: x.transform for x in tf.transforms}
    for spec in scenario.robots:
        tr = by_frame[f"{spec.name}/base"]
        assert [tr.translation.x, tr.translation.y, tr.translation.z] == list(spec.base_pos_in_world_m)
        q = np.array([tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w])
        yaw = 2 * np.arctan2(q[2], q[3])
        assert q[0] == q[1] == 0.0 and np.isclose(np.degrees(yaw), spec.base_yaw_deg, atol=1e-12)


def _assert_refused(run_dir, out, capsys, *needles):
    """`coop export` stops with one sentence naming the path, exit 2, and writes nothing."""
    before = sorted(p.name for p in out.parent.iterdir()) if out.parent.exists() else None
    assert main(["export", str(run_dir), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("coop: error: ")
    for needle in needles:
        assert needle in err, err
    assert (sorted(p.name for p in out.parent.iterdir()) if out.parent.exists() else None) == before
    return err


def test_a_folder_that_does_not_exist_is_refused(tmp_path, capsys):
    _assert_refused(tmp_path / "nowhere", tmp_path / "bag", capsys, str(tmp_path / "nowhere"), "not a folder")


def test_a_folder_that_is_not_a_run_is_refused(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("no run here")
    _assert_refused(tmp_path, tmp_path / "bag", capsys, str(tmp_path), rundir.SCENARIO, "coop run")


def test_a_run_without_truth_is_refused(tmp_path, capsys):
    rundir.write_scenario(tmp_path, load_scenario(bundled("short")))
    rundir.write_metrics(tmp_path, {"scenario": "short"})
    _assert_refused(tmp_path, tmp_path / "bag", capsys, str(tmp_path), rundir.TRUTH, "--keep-truth")


@pytest.mark.parametrize("every", [0, -3, True])
def test_every_must_be_a_positive_whole_number(tmp_path, every):
    with pytest.raises(ConfigError, match="--every"):
        export_bag(tmp_path, every=every)
    assert list(tmp_path.iterdir()) == []


def _field_type(typestore, msgtype: str, path: list[str]) -> str:
    """The type at ``path`` (field names) inside ``msgtype``, walking the rosbags dataclasses."""
    import dataclasses

    cls = typestore.types[msgtype]
    for name in path:
        (f,) = [f for f in dataclasses.fields(cls) if f.name == name]
        if path[-1] == name:
            return str(f.type)
        cls = typestore.types[str(f.type).replace("__", "/")]
    return msgtype


def test_the_foxglove_layout_plots_only_topics_and_fields_of_the_paper_bag(typestore):
    import json
    from pathlib import Path

    from coop.results.recording import Recorder

    layout = json.loads((Path(__file__).resolve().parents[2] / "docs" / "foxglove_layout.json").read_text())
    scenario = load_scenario(bundled("paper"))
    truth = Recorder(scenario, {r: 3 for r in scenario.robot_names}).truth()  # 0 rows: the names only
    topics = {t.name: t.msgtype for t in TopicBuilder(scenario, truth, None, typestore).row_topics()}
    topics["/phase"] = "std_msgs/msg/String"
    paths = [p["value"] for c in layout["configById"].values() for p in c.get("paths", [])]
    assert len(paths) == 2 * 3 * 2 + 2 * 3 + 1  # Figure 1's 12 force series, 6 tracking errors, the phase
    for path in paths:
        topic, *fields = path.split(".")
        assert topic in topics, path
        assert _field_type(typestore, topics[topic], fields) in ("float", "str"), path
    shown = layout["configById"]["3D!scene"]["topics"]
    assert shown["/scene/markers"]["visible"] and set(shown) <= set(topics) | {"/scene/markers"}


def test_a_truth_without_an_array_of_the_bag_is_refused(tmp_path, capsys):
    rundir.write_scenario(tmp_path, load_scenario(bundled("short")))
    rundir.write_metrics(tmp_path, {"scenario": "short"})
    rundir.write_truth(tmp_path, {"t": np.arange(3) * 1e-3})  # a truth.npz of another version
    _assert_refused(tmp_path, tmp_path / "bag", capsys, str(tmp_path), "'object.pos'")

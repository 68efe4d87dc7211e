"""`coop export` and `coop run --rosbag` (issue 34): a run directory as a rosbag2 bag (MCAP).

Each bag is written by ``rosbags`` and read back by ``mcap`` with ``mcap-ros2-support``
(tests/bag_reader.py): every topic with its standard type, one message a row, the truth's
numbers bit for bit, stamps and log times the sim time; metadata.yaml names every topic with
its type and count. Runs of 0.5 s (0.2 s for the three arms and the Pandas) keep it short.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop.analysis.export import export_run, mujoco_scene
from coop.cli.main import main
from coop.results import rundir
from coop.results.bag_scene import BagScene
from coop.results.rosbag import BAG_DIR, export_bag
from coop.scenario import load_scenario
from tests.bag_reader import bits, read_bag, stamp_ns

PER_ROBOT = {
    "joint_states": "sensor_msgs/msg/JointState",
    "agent/joint_states": "sensor_msgs/msg/JointState",
    "contact_force": "geometry_msgs/msg/WrenchStamped",
    "contact_force_desired": "geometry_msgs/msg/WrenchStamped",
    "tip": "geometry_msgs/msg/PointStamped",
    "tip_desired": "geometry_msgs/msg/PointStamped",
    "tip_error": "geometry_msgs/msg/Vector3Stamped",
}
WORLD = {
    "/object/pose": "geometry_msgs/msg/PoseStamped",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/scene/markers": "visualization_msgs/msg/MarkerArray",
    "/phase": "std_msgs/msg/String",
}


def _run(tmp_path_factory, scenario: str, duration: str, *extra: str):
    out = tmp_path_factory.mktemp(f"bag-{scenario}") / "run"
    argv = ["run", "--scenario", scenario, "--transport", "inproc", "--duration", duration, "--no-progress"]
    assert main([*argv, "--out", str(out), *extra]) == 0
    return out


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """`coop run --rosbag` of 0.5 s of the short scenario in process: the run and its bag."""
    return _run(tmp_path_factory, "short", "0.5", "--rosbag")


@pytest.fixture(scope="module")
def short_bag(short_run):
    """(scenario, truth, bag read back) of the short run's bag, checked by check_bag."""
    return check_bag(short_run, short_run / BAG_DIR)


def expected_topics(robots) -> dict[str, str]:
    return {f"/{r}/{k}": v for r in robots for k, v in PER_ROBOT.items()} | WORLD


def check_bag(run_dir, bag_dir, every: int = 1):
    """The checks every bag must pass; returns the bag read back."""
    scenario = load_scenario(run_dir / rundir.SCENARIO)
    truth = {k: v[::every] for k, v in rundir.read_truth(run_dir).items()}
    rows = len(truth["t"])
    bag = read_bag(bag_dir)
    assert bag.types == expected_topics(scenario.robot_names)
    ns = np.rint(truth["t"] * 1e9).astype(np.int64)
    for topic in bag.types:
        if topic in ("/tf_static", "/scene/markers", "/phase"):
            continue
        assert len(bag.messages[topic]) == rows, topic
        assert np.array_equal(bag.log_times(topic), ns), topic
        assert np.array_equal([stamp_ns(m) for m in bag.msgs(topic)], ns), topic
    for spec in scenario.robots:
        R = spec.name
        js, agent = bag.msgs(f"/{R}/joint_states"), bag.msgs(f"/{R}/agent/joint_states")
        n = truth[f"{R}.q"].shape[1]
        assert all(len(m.name) == n for m in js + agent)
        for key, field in (("q", "position"), ("qdot", "velocity"), ("tau", "effort")):
            assert np.array_equal(bits([getattr(m, field) for m in js]), bits(truth[f"{R}.{key}"])), key
        assert np.array_equal(bits([m.position for m in agent]), bits(truth[f"{R}.q_measured"]))
        assert np.array_equal(bits([m.velocity for m in agent]), bits(truth[f"{R}.qdot_est"]))
        force = [
            [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in bag.msgs(f"/{R}/contact_force")
        ]
        assert np.array_equal(bits(force), bits(truth[f"{R}.force_world"]))
        for topic, key in (("tip", "tip_pos"), ("tip_desired", "tip_pos_desired")):
            points = [[m.point.x, m.point.y, m.point.z] for m in bag.msgs(f"/{R}/{topic}")]
            assert np.array_equal(bits(points), bits(truth[f"{R}.{key}"])), topic
    pose = bag.msgs("/object/pose")
    assert np.array_equal(
        bits([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in pose]),
        bits(truth["object.pos"]),
    )
    quat = [
        [m.pose.orientation.w, m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z] for m in pose
    ]
    assert np.array_equal(bits(quat), bits(truth["object.quat"]))
    return scenario, truth, bag


def test_run_rosbag_writes_a_bag_of_every_topic_and_the_truth_bit_for_bit(short_bag):
    scenario, truth, bag = short_bag
    assert len(truth["t"]) == 500  # 0.5 s at 1 kHz
    assert bag.metadata["custom_data"]["coop.every"] == "1"


def test_metadata_yaml_names_every_topic_with_its_type_and_count(short_run, short_bag):
    _, _, bag = short_bag
    listed = {
        t["topic_metadata"]["name"]: (t["topic_metadata"]["type"], t["message_count"])
        for t in bag.metadata["topics_with_message_count"]
    }
    assert listed == {topic: (bag.types[topic], len(bag.messages[topic])) for topic in bag.types}
    assert bag.metadata["message_count"] == sum(len(v) for v in bag.messages.values())
    assert bag.metadata["storage_identifier"] == "mcap" and bag.metadata["version"] == 8
    custom = bag.metadata["custom_data"]
    assert custom["coop.metrics_json"] == (short_run / rundir.METRICS).read_text()
    assert custom["coop.scenario_toml"] == (short_run / rundir.SCENARIO).read_text()
    # the same custom_data in the MCAP file's own "rosbag2" metadata record
    assert "coop.every" in bag.mcap_metadata["rosbag2"]["serialized_metadata"]


def test_every_n_keeps_every_nth_step_and_says_so(short_run, tmp_path):
    summary = export_run(short_run, tmp_path / "thin", every=7)
    _, truth, bag = check_bag(short_run, tmp_path / "thin", every=7)
    assert summary.rows == len(truth["t"]) == math.ceil(500 / 7) == 72
    assert bag.metadata["custom_data"]["coop.every"] == "7"


def test_desired_force_phase_and_tracking_error(short_bag):
    scenario, truth, bag = short_bag
    for spec in scenario.robots:
        R, n = spec.name, np.asarray(spec.push_direction_in_world)
        desired = [
            [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
            for m in bag.msgs(f"/{R}/contact_force_desired")
        ]
        # short: force.tangential = "zero", so f_d = lambda_d n
        assert np.array_equal(np.asarray(desired), truth[f"{R}.force_desired"][:, None] * n)
        error = [[m.vector.x, m.vector.y, m.vector.z] for m in bag.msgs(f"/{R}/tip_error")]
        assert np.array_equal(np.asarray(error), truth[f"{R}.tip_pos"] - truth[f"{R}.tip_pos_desired"])
    assert [(t, m.data) for t, m in bag.messages["/phase"]] == [(0, "approach")]  # 0.5 s: one phase


def test_the_markers_sit_on_frames_of_tf_and_the_fingertips_on_the_tips(short_bag):
    scenario, truth, bag = short_bag
    (array,) = bag.msgs("/scene/markers")
    (static,) = bag.msgs("/tf_static")
    moving = bag.msgs("/tf")
    frames = {t.child_frame_id for t in static.transforms} | {t.child_frame_id for t in moving[0].transforms}
    assert {f"{r}/base" for r in scenario.robot_names} | {"object"} <= frames
    assert array.markers and {m.header.frame_id for m in array.markers} <= frames
    assert all(m.frame_locked for m in array.markers)
    # The fingertip geom's frame, from MuJoCo's kinematics of the recorded q, is the tip the
    # plant recorded (its site at the sphere's centre): an independent check of the poses. The
    # plant's tip is site_xpos after mj_step, the kinematics at the start of the last 0.5 ms
    # substep, so the two differ by the tip's motion over that substep.
    for r in scenario.robot_names:
        i = [t.child_frame_id for t in moving[0].transforms].index(f"geom/{r}/fingertip")
        xyz = np.array([[m.transforms[i].transform.translation.x, m.transforms[i].transform.translation.y,
                         m.transforms[i].transform.translation.z] for m in moving])  # fmt: skip
        assert np.abs(xyz[0] - truth[f"{r}.tip_pos"][0]).max() == 0.0  # at rest: the same point
        assert np.abs(xyz - truth[f"{r}.tip_pos"]).max() < 1.6e-5  # measured 1.25e-5 m (2026-12-24)


def test_worker_processes_write_the_bag_a_single_process_writes(short_run, tmp_path, monkeypatch):
    from coop.results import bag_serialize

    monkeypatch.setattr(bag_serialize, "BLOCK_ROWS", 64)  # 8 blocks of the 500 rows, not one
    (tmp_path / "one").mkdir(), (tmp_path / "two").mkdir()
    export_run(short_run, tmp_path / "one" / "bag", workers=0)
    export_run(short_run, tmp_path / "two" / "bag", workers=2)
    for name in ("bag.mcap", "metadata.yaml"):
        assert (tmp_path / "one" / "bag" / name).read_bytes() == (
            tmp_path / "two" / "bag" / name
        ).read_bytes()


def test_an_existing_bag_is_refused_and_replaced_with_force(short_run, short_bag, capsys):
    bag = short_run / BAG_DIR
    before = (bag / "metadata.yaml").stat().st_mtime_ns
    assert main(["export", str(short_run)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(bag) in err and "--force" in err and len(err.splitlines()) == 1
    assert (bag / "metadata.yaml").stat().st_mtime_ns == before
    assert main(["export", str(short_run), "--force", "--every", "50"]) == 0
    assert read_bag(bag).metadata["custom_data"]["coop.every"] == "50"
    assert sorted(p.name for p in short_run.iterdir() if p.name.startswith(".")) == []


def test_an_unwritable_output_is_refused_and_nothing_is_left(short_run, tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    out = blocker / "bag"
    assert main(["export", str(short_run), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert str(out) in err and len(err.splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_a_failure_while_writing_leaves_nothing_behind(short_run, tmp_path):
    def broken_scene(scenario, truth) -> BagScene:  # poses for one row only: row 1 fails
        return BagScene(
            shapes=[],
            moving_frames=["x"],
            moving_pos_m=np.zeros((1, 1, 3)),
            moving_quat_xyzw=np.zeros((1, 1, 4)),
        )

    with pytest.raises(IndexError):
        export_bag(short_run, tmp_path / "bag", scene=broken_scene)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("scenario", "joints"),
    [
        ("three_short", {"a465": 3, "a255_left": 3, "a255_right": 3}),
        ("panda_short", {"panda_1": 7, "panda_2": 7}),
    ],
)
def test_three_arms_and_pandas_export_too(tmp_path_factory, scenario, joints):
    run = _run(tmp_path_factory, scenario, "0.2")
    assert main(["export", str(run)]) == 0
    sc, truth, bag = check_bag(run, run / BAG_DIR)
    assert {r: len(bag.msgs(f"/{r}/joint_states")[0].name) for r in sc.robot_names} == joints
    assert len(truth["t"]) == 200
    if scenario == "panda_short":
        assert bag.msgs("/panda_1/joint_states")[0].name == [f"joint{i}" for i in range(1, 8)]
    assert len(mujoco_scene(sc, truth).moving_frames) == len(bag.msgs("/tf")[0].transforms) - 1

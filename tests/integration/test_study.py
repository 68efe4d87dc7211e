"""coop/analysis/study.py: a tiny study of two variants of the short scenario, run on 2 processes.

Checks the files it writes (table.md, table.csv, figure.png, STUDIES.md's section), that the
table's figures are the runs' metrics.json, and the one-sentence errors of `coop study`; and,
without running them, that every study's variants have unique labels and overrides that apply
to the paper scenario (the delay grid keeps the 0.5 ms physics timestep).
"""

import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from coop.analysis.study import STUDIES, Variant, run_study, run_variants, table_rows, update_studies_md
from coop.cli import main
from coop.errors import ConfigError
from coop.scenario import load_scenario, scenario_to_dict, with_overrides
from coop.scenarios import bundled
from tests.processes import ENV

SHORT = load_scenario(bundled("short"))


def test_tiny_study_writes_its_files_and_rows(tmp_path, capsys):
    """... and, into a file (capsys: not a terminal), a line a run, no carriage return."""
    variants = [
        Variant("observer", {"velocity": "observer"}, {"velocity": "observer"}),
        Variant(
            "difference-q200",
            {"velocity": "difference, 200 counts/deg"},
            {"velocity": "difference", "sensing__encoder_counts_per_deg": 200.0},
        ),
    ]
    md_path = tmp_path / "STUDIES.md"
    res = run_study(
        "tiny",
        SHORT,
        tmp_path / "studies",
        jobs=2,
        variants=variants,
        progress=True,
        studies_md=md_path,
        command="coop study tiny",
    )
    err = capsys.readouterr().err
    assert "\r" not in err
    done = [line for line in err.splitlines() if line.startswith("  tiny: ")]
    assert [re.sub(r" in \d+ s, last .*", "", line) for line in done] == [
        "  tiny: 1/2 runs (50 %)",
        "  tiny: 2/2 runs (100 %)",
    ], err
    d = tmp_path / "studies" / "tiny"
    for f in ("table.md", "table.csv", "figure.png"):
        assert (d / f).stat().st_size > 0, f
    with open(d / "table.csv") as f:
        rows = list(csv.reader(f))
    assert len(rows) == 3 and rows[0][0] == "velocity" and rows[0][-1] == "object_held"
    assert [r[0] for r in rows[1:]] == ["observer", "difference, 200 counts/deg"]
    assert len(rows[0]) == 1 + 4 * len(SHORT.robot_names) + 1
    for v, row in zip(variants, rows[1:]):
        m = json.loads((d / "runs" / v.label / "metrics.json").read_text())
        assert not (d / "runs" / v.label / "truth.npz").exists()
        a465 = m["robots"]["a465"]
        assert float(row[1]) == pytest.approx(a465["force_rms_err_N"], abs=1e-3)
        assert float(row[4]) == pytest.approx(a465["torque_chatter_Nm_s"], abs=0.1)
        assert row[-1] == str(m["object_held"]) == "True"
    # quantized differences chatter far more than the observer
    assert float(rows[2][4]) > 10 * float(rows[1][4])
    text = md_path.read_text()
    assert text.count("<!-- study:tiny -->") == 1 and "coop study tiny" in text
    assert res["rows"] == rows[1:]


def test_studies_md_section_is_replaced_not_duplicated(tmp_path):
    p = tmp_path / "STUDIES.md"
    update_studies_md(p, "a", "first")
    update_studies_md(p, "b", "other")
    update_studies_md(p, "a", "second")
    text = p.read_text()
    assert text.count("<!-- study:a -->") == 1 and "second" in text and "first" not in text
    assert text.index("<!-- study:a -->") < text.index("<!-- study:b -->")


def test_a_new_study_goes_above_the_conclusions(tmp_path):
    p = tmp_path / "STUDIES.md"
    update_studies_md(p, "a", "first")
    p.write_text(p.read_text() + "\n## Conclusions (by hand)\n\n- kept\n")
    update_studies_md(p, "b", "other")
    text = p.read_text()
    assert text.index("<!-- study:a -->") < text.index("<!-- study:b -->") < text.index("## Conclusions")
    assert text.rstrip().endswith("- kept")


def test_hand_written_findings_survive_a_rerun(tmp_path):
    p = tmp_path / "STUDIES.md"
    update_studies_md(p, "a", "table v1")
    p.write_text(
        p.read_text().replace("table v1", "table v1\n\n<!-- findings:a -->\nIt slips.\n<!-- /findings:a -->")
    )
    update_studies_md(p, "a", "table v2")
    update_studies_md(p, "b", "other")
    text = p.read_text()
    assert "table v2" in text and "table v1" not in text and text.count("It slips.") == 1
    assert text.index("table v2") < text.index("It slips.") < text.index("<!-- /study:a -->")


def test_wrong_arguments_are_one_sentence_exit_2(tmp_path, capsys):
    assert main(["study", "nonsense", "--out", str(tmp_path)]) == 2
    assert main(["study", "velocity", "--jobs", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("coop: error:") == 2 and "Traceback" not in err
    with pytest.raises(ConfigError):
        run_variants(SHORT, [Variant("x", {}), Variant("x", {})], tmp_path)


PAPER = load_scenario(bundled("paper"))


@pytest.mark.parametrize("name", sorted(STUDIES))
def test_variant_lists_have_unique_labels_and_valid_overrides(name):
    variants = STUDIES[name](PAPER)
    labels = [v.label for v in variants]
    assert len(set(labels)) == len(labels) and all(re.fullmatch(r"[A-Za-z0-9.-]+", x) for x in labels)
    assert len({tuple(v.params.values()) for v in variants}) == len(variants)  # rows tell apart
    for v in variants:
        assert list(v.params) == list(variants[0].params)
        with_overrides(PAPER, **v.overrides)  # raises ConfigError on a wrong override


def test_delay_grid_keeps_the_physics_timestep():
    variants = STUDIES["delay"](PAPER)
    assert len(variants) == 12
    seen = set()
    for v in variants:
        sc = with_overrides(PAPER, **v.overrides)
        assert sc.physics_timestep_s == pytest.approx(0.0005, rel=1e-12)
        seen.add((sc.control_period_s, sc.torque_delay_periods))
    assert seen == {(T, d) for T in (0.001, 0.002, 0.005) for d in (0, 1, 2, 5)}


def test_delay_gains_grid_scales_every_k_r_at_4_ms():
    variants = STUDIES["delay-gains"](PAPER)
    seen = set()
    for v in variants:
        sc = with_overrides(PAPER, **v.overrides)
        assert sc.control_period_s == 0.004 and sc.physics_timestep_s == pytest.approx(0.0005, rel=1e-12)
        scales = {
            k / k0 for r, r0 in zip(sc.robots, PAPER.robots) for k, k0 in zip(r.gains.K_R, r0.gains.K_R)
        }
        assert len(scales) == 1  # one scale for every joint of every robot
        seen.add((scales.pop(), sc.torque_delay_periods))
    assert seen == {(s, d) for s in (1.0, 0.5, 0.25) for d in (0, 1, 2, 3)}


def test_mismatch_grid_changes_only_the_agents_belief():
    variants = STUDIES["mismatch"](PAPER)
    got = set()
    for v in variants:
        sc = with_overrides(PAPER, **v.overrides)
        errs = {r.model_error for r in sc.robots}
        assert len(errs) == 1  # both arms alike
        (e,) = errs
        got.add((e.mass_scale, e.damping_scale))
        assert scenario_to_dict(
            with_overrides(
                sc,
                **{f"robots[{i}].model_error": {"mass_scale": 1.0, "damping_scale": 1.0} for i in range(2)},
            )
        ) == scenario_to_dict(PAPER)
    assert got == {(m, 1.0) for m in (0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.2)} | {
        (1.0, d) for d in (0.0, 0.5, 2.0)
    }


def test_table_cells_of_a_lost_object_and_missing_figures():
    from coop.analysis.study_variants import LOSS_COLUMNS, ROBUSTNESS_COLUMNS

    v = [Variant("a", {"p": 1})]
    robot = {key: None for key, _, _ in ROBUSTNESS_COLUMNS}
    m = {
        "robots": {r: robot for r in SHORT.robot_names},
        "object_held": False,
        "object_slip_mm": None,
        "object_creep_max_mm": 12.345,
        "object_lost_s": 2.5,
        "sim_time_s": 17.5,
        "run_complete": False,
    }
    header, rows = table_rows(SHORT, v, [m], ROBUSTNESS_COLUMNS, LOSS_COLUMNS)
    assert len(header) == len(rows[0]) == 1 + 2 * len(ROBUSTNESS_COLUMNS) + len(LOSS_COLUMNS) + 1
    assert rows[0][-6:] == ["-", "12.35", "2.500", "17.50", "False", "False"]


def test_a_run_that_cannot_be_made_is_a_row_naming_its_error(tmp_path):
    """A variant whose override is refused (a negative mass) does not stop the study: its row
    has no figures and names the error, and the other run's row is whole."""
    variants = [
        Variant("good", {"mass": "0.1 kg"}, {}),
        Variant("bad", {"mass": "-1 kg"}, {"object.mass_kg": -1.0}),
    ]
    metrics = run_variants(SHORT, variants, tmp_path, jobs=2, progress=False)
    assert "error" not in metrics[0] and metrics[0]["object_held"] is True
    assert metrics[1]["error"].startswith("ConfigError: object.mass_kg")
    header, rows = table_rows(SHORT, variants, metrics)
    assert header[-1] == "error" and rows[0][-1] == "" and rows[1][-1].startswith("ConfigError")
    assert (tmp_path / "runs" / "bad" / "error.txt").read_text().startswith("ConfigError")


def _study(cwd: Path, *argv: str) -> list[str]:
    """``coop study ARGV`` run in ``cwd``; the lines it printed after its first."""
    p = subprocess.run(
        [sys.executable, "-m", "coop.cli", "study", *argv], cwd=cwd, env=ENV, capture_output=True, text=True
    )
    assert p.returncode == 0, p.stderr[-3000:]
    lines = p.stdout.splitlines()
    assert lines[0] == f"coop study {argv[0]}: wrote {len(lines) - 1} files", p.stdout
    return [line.strip() for line in lines[1:]]


def test_the_command_writes_inside_out_only_and_lists_every_file(tmp_path):
    """`coop study` in a folder that holds a STUDIES.md and a README.md (a checkout) leaves
    them alone: its section goes to OUT/STUDIES.md, and the console names every file it wrote.
    With --studies-md the section goes where it says. The gains study: no simulation, 6 s."""
    tracked = {name: f"# {name}, tracked\n" for name in ("STUDIES.md", "README.md")}
    for name, text in tracked.items():
        (tmp_path / name).write_text(text)
    listed = _study(tmp_path, "gains", "--scenario", "short", "--out", "out")
    files = sorted(str(p.relative_to(tmp_path)) for p in (tmp_path / "out").rglob("*") if p.is_file())
    assert (
        listed
        == files
        == ["out/STUDIES.md", "out/gains/figure.png", "out/gains/table.csv", "out/gains/table.md"]
    )
    assert {name: (tmp_path / name).read_text() for name in tracked} == tracked
    section = (tmp_path / "out" / "STUDIES.md").read_text()
    assert "<!-- study:gains -->" in section and "(gains/figure.png)" in section  # beside it

    listed = _study(tmp_path, "gains", "--scenario", "short", "--out", "out", "--studies-md", "STUDIES.md")
    assert listed == ["STUDIES.md", "out/gains/figure.png", "out/gains/table.csv", "out/gains/table.md"]
    text = (tmp_path / "STUDIES.md").read_text()
    assert text.startswith(tracked["STUDIES.md"]) and "(out/gains/figure.png)" in text
    assert "--studies-md STUDIES.md" in text  # the command that made the section
    assert (tmp_path / "README.md").read_text() == tracked["README.md"]  # it has no table of this study


def test_keep_rosbag_writes_each_runs_bag_beside_its_metrics(tmp_path):
    """`coop study --keep-rosbag`: the bag is made on the worker (a Dask worker process, which
    may not start children: coop.results.bag_serialize serializes in it) and written beside
    the run's metrics.json; its metadata.yaml counts one JointState a step of the run."""
    import yaml

    (metrics,) = run_variants(
        SHORT, [Variant("base", {"x": 0}, {})], tmp_path, jobs=1, progress=False, keep_rosbag=True
    )
    bag = tmp_path / "runs" / "base" / "rosbag2"
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "rosbag2.mcap"]
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts["/a465/joint_states"] == counts["/a255/tip"] == metrics["steps"] == 6000
    assert not (tmp_path / "runs" / "base" / "truth.npz").exists()  # the bag, not the truth

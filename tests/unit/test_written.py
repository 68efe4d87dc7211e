"""coop/analysis/written.py: what `coop study` says it wrote (tests/integration/test_study.py
runs the command and compares its list with the files on disk)."""

import os

from coop.analysis.written import describe_written, snapshot, written_since


def test_every_run_of_a_study_is_listed_by_its_runs_folder(tmp_path):
    paths = [
        tmp_path / "velocity" / "runs" / f"r{i}" / n
        for i in range(3)
        for n in ("metrics.json", "scenario.toml")
    ]
    paths += [tmp_path / "velocity" / "runs" / "r1" / "error.txt", tmp_path / "velocity" / "table.md"]
    assert describe_written(sorted(paths)) == [
        str(tmp_path / "velocity" / "table.md"),
        f"{tmp_path / 'velocity' / 'runs'}/*/: 1 x error.txt, 3 x metrics.json, 3 x scenario.toml",
    ]


def test_written_since_sees_new_and_rewritten_files_only(tmp_path):
    old, kept = tmp_path / "old.md", tmp_path / "kept.md"
    old.write_text("1")
    kept.write_text("1")
    before = snapshot(tmp_path, tmp_path / "absent.md")
    new = tmp_path / "sub" / "new.md"
    new.parent.mkdir()
    new.write_text("2")
    old.write_text("2")
    os.utime(old, ns=(before[old] + 1_000_000, before[old] + 1_000_000))  # a rewrite in the same clock tick
    assert written_since(before, tmp_path) == [old, new]  # kept.md: untouched

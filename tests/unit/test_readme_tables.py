"""The README's tables of figures are the studies' outputs (coop/analysis/readme_tables.py), not copies
made by hand: the committed README matches studies/*/table.csv and its timing table
benchmarks/timings.json, and the rewrite replaces exactly the marked section."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from coop.analysis.readme_tables import (
    README_TABLES,
    TIMINGS,
    TIMINGS_FILE,
    main,
    render,
    render_timings,
    update_readme,
    updated,
)
from coop.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]


def test_the_readme_tables_match_the_studies():
    text = (REPO / "README.md").read_text()
    for name in README_TABLES:
        assert text.count(f"<!-- table:{name} -->") == 1, name
        assert f"<!-- table:{name} -->\n{render(name, REPO / 'studies')}<!-- /table:{name} -->" in text
    assert updated(text, REPO / "studies") == text
    assert main(["--check"]) == 0


def test_every_row_is_a_row_of_the_study_csv():
    rows = render("velocity", REPO / "studies").splitlines()[2:]
    csv_lines = (REPO / "studies/velocity/table.csv").read_text().splitlines()[1:]
    assert len(rows) == 6
    for row in rows:  # velocity, sensing, then a465 force, track, vel. err as in the csv
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert any(line.split(",")[:5] == cells[:5] for line in csv_lines), row


def test_the_rewrite_replaces_only_the_marked_section(tmp_path):
    studies = tmp_path / "studies"
    shutil.copytree(
        REPO / "studies" / "velocity", studies / "velocity", ignore=shutil.ignore_patterns("*.png", "runs")
    )
    readme = tmp_path / "README.md"
    readme.write_text(
        "intro\n\n<!-- table:velocity -->\n| stale | table |\n<!-- /table:velocity -->\n\nafter\n"
    )
    assert update_readme(readme, studies) is True
    text = readme.read_text()
    assert text.startswith("intro\n\n<!-- table:velocity -->\n| velocity | encoders |")
    assert text.endswith("<!-- /table:velocity -->\n\nafter\n") and "stale" not in text
    assert update_readme(readme, studies) is False  # idempotent
    # A changed figure in the study shows up in the README on the next rewrite.
    csv = studies / "velocity" / "table.csv"
    csv.write_text(csv.read_text().replace("observer,ideal,0.242", "observer,ideal,9.999", 1))
    assert update_readme(readme, studies) is True and "| observer | ideal | 9.999 |" in readme.read_text()
    # A row the README needs that the study lacks is a one-sentence error.
    csv.write_text(
        "\n".join(line for line in csv.read_text().splitlines() if not line.startswith("oracle,ideal"))
    )
    with pytest.raises(ConfigError, match="oracle / ideal"):
        update_readme(readme, studies)


def test_the_readme_timing_table_matches_the_timings_file():
    text = (REPO / "README.md").read_text()
    timings = REPO / TIMINGS_FILE
    assert text.count(f"<!-- table:{TIMINGS} -->") == 1
    assert f"<!-- table:{TIMINGS} -->\n{render_timings(timings)}<!-- /table:{TIMINGS} -->" in text
    assert updated(text, REPO / "studies", timings=timings) == text


def test_every_timing_is_dated_and_recorded_in_benchmarks_md():
    rows = json.loads((REPO / TIMINGS_FILE).read_text())["rows"]
    headings = {line.lstrip("#").strip() for line in (REPO / "BENCHMARKS.md").read_text().splitlines()}
    commits = subprocess.run(
        ["git", "-C", str(REPO), "log", "--format=%h %ad", "--date=short"], capture_output=True, text=True
    )
    for row in rows:
        assert re.fullmatch(r"\d{4}-\d{2}-\d{2}", row["date"]), row
        assert row["section"] in headings, f"{row['section']!r} is not a heading of BENCHMARKS.md"
        if commits.returncode == 0 and commits.stdout:  # a checkout with its history
            dated = dict(line.split() for line in commits.stdout.splitlines())
            full = [h for h in dated if h.startswith(row["commit"])]
            assert full, f"{row['commit']} is not a commit of this history"
            assert dated[full[0]] <= row["date"], row  # measured at or after the commit


def test_the_timing_rewrite_replaces_only_its_section(tmp_path):
    timings = tmp_path / "timings.json"
    row = {
        "command": "coop run",
        "what": "x",
        "wall_s": 97.0,
        "note": "",
        "date": "2026-12-17",
        "commit": "abc",
    }
    timings.write_text(json.dumps({"rows": [row, {**row, "wall_s": [700, 760], "note": "n"}]}))
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- table:timings -->\nstale\n<!-- /table:timings -->\nb\n")
    assert update_readme(readme, tmp_path / "studies", timings=timings) is True
    text = readme.read_text()
    assert "| `coop run` | x | 97.0 s | 2026-12-17 | abc |" in text
    assert "| 700-760 s = 11.7-12.7 min (n) |" in text
    assert text.startswith("a\n<!-- table:timings -->\n| command |") and text.endswith("-->\nb\n")
    assert "stale" not in text and update_readme(readme, tmp_path / "studies", timings=timings) is False
    timings.write_text(json.dumps({"rows": [{**row, "date": "yesterday"}]}))
    with pytest.raises(ConfigError, match="YYYY-MM-DD"):
        update_readme(readme, tmp_path / "studies", timings=timings)


def test_the_readme_prose_quotes_the_studies_tables(tmp_path):
    """Each figure the README's prose copies from a study is the table's cell, and a changed
    cell is rewritten in the prose, in the README's words and line breaks."""
    from coop.analysis.readme_quotes import README_QUOTES, quoted

    text = (REPO / "README.md").read_text()
    assert quoted(text, REPO / "studies") == text
    for quote in README_QUOTES:
        assert len(quote.pattern().findall(text)) == 1, quote.text
    studies = tmp_path / "studies"
    shutil.copytree(REPO / "studies", studies, ignore=shutil.ignore_patterns("*.png", "runs"))
    csv = studies / "delay" / "table.csv"
    lines = csv.read_text().splitlines()
    slip = lines[0].split(",").index("slip [mm]")
    row = lines[1].split(",")  # T = 1 ms, no delay
    assert row[:2] == ["1", "0"]
    was, row[slip] = row[slip], "9.876"
    csv.write_text("\n".join([lines[0], ",".join(row), *lines[2:]]) + "\n")
    new = quoted(text, studies)
    assert f"circles, {was} mm in the observer run" in text.replace("\n", " ")
    assert "circles, 9.876 mm in the observer run" in new.replace("\n", " ")
    assert new.count("\n") == text.count("\n") and len(new) == len(text) - len(was) + 5
    # A quote whose words were edited in the README is an error, not a silent skip...
    with pytest.raises(ConfigError, match="README quote"):
        quoted(text.replace("in the observer run", "in the observer's run"), studies)
    # ...while a README with none of the quotes (not this project's) is left alone.
    assert quoted("a README\n", studies) == "a README\n"

"""The README's tables of figures are the studies' outputs (coop/analysis/readme_tables.py), not copies
made by hand: the committed README matches studies/*/table.csv, and the rewrite replaces
exactly the marked section."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from coop.analysis.readme_tables import README_TABLES, main, render, update_readme, updated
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

"""A study's table: written as Markdown and CSV next to its runs (and into STUDIES.md), and
its rows read back from the CSV."""

from __future__ import annotations

import csv
from pathlib import Path

from coop.errors import ConfigError


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_table(study_dir: Path, header, rows) -> str:
    """table.md and table.csv in ``study_dir``; returns the Markdown."""
    study_dir.mkdir(parents=True, exist_ok=True)
    md = markdown_table(header, rows)
    (study_dir / "table.md").write_text(md)
    with open(study_dir / "table.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return md


def _study_rows(study: str, studies_dir: Path, key_columns: list[str] | None, width: int) -> dict:
    """The rows of ``studies_dir/study/table.csv`` by the values of ``key_columns`` (None: the
    table's first ``width`` columns)."""
    path = Path(studies_dir) / study / "table.csv"
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        table = list(reader)
    columns = key_columns or list(reader.fieldnames or [])[:width]
    return {tuple(row[c] for c in columns): row for row in table}


def study_row(
    study: str, studies_dir: Path, key: tuple[str, ...], key_columns: list[str] | None = None
) -> dict:
    """The row of ``studies_dir/study/table.csv`` whose ``key_columns`` (None: its first
    columns) hold ``key``; ConfigError naming the rows there are if none does."""
    by_key = _study_rows(study, studies_dir, key_columns, len(key))
    if key not in by_key:
        path = Path(studies_dir) / study / "table.csv"
        raise ConfigError(f"{path} row", " / ".join(key), f"the study has {sorted(by_key)}")
    return by_key[key]

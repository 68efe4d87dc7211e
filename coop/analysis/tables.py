"""A study's table as Markdown: written next to its runs and into STUDIES.md."""

from __future__ import annotations

import csv
from pathlib import Path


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

"""The README's tables of figures, made from the studies' outputs, never by hand.

A table of the README sits between ``<!-- table:NAME -->`` and ``<!-- /table:NAME -->``; its
rows and columns are chosen from ``studies/STUDY/table.csv`` (written by ``coop study STUDY``)
by :data:`README_TABLES`. ``coop study STUDY`` rewrites the README's tables of that study
(the README next to STUDIES.md); by hand, after editing a table.csv or this module:

    python -m coop.analysis.readme_tables            # rewrite README.md from studies/
    python -m coop.analysis.readme_tables --check    # exit 1 if README.md differs (tests do this)
"""

from __future__ import annotations

import csv
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from coop.errors import ConfigError


@dataclass(frozen=True)
class ReadmeTable:
    """One README table: the study it copies, its rows (by the values of the study's first
    columns, in README order) and its columns (README heading -> the study's column)."""

    study: str
    rows: tuple[tuple[str, ...], ...]
    columns: tuple[tuple[str, str], ...]


_ROBOT = (
    ("force RMS [N]", "force RMS err [N]"),
    ("track RMS [mm]", "track RMS [mm]"),
    ("vel. err [rad/s]", "vel. est. RMS err [rad/s]"),
)

#: The README's tables, by marker name.
README_TABLES = {
    "velocity": ReadmeTable(
        study="velocity",
        rows=tuple((v, s) for v in ("observer", "difference", "oracle") for s in ("ideal", "200 counts/deg")),
        columns=(
            ("velocity", "velocity"),
            ("encoders", "sensing"),
            *((f"{r} {head}", f"{r} {col}") for r in ("a465", "a255") for head, col in _ROBOT),
            ("object held", "object_held"),
        ),
    ),
}


def render(name: str, studies_dir: Path) -> str:
    """The markdown table ``name`` of :data:`README_TABLES` from ``studies_dir``'s table.csv."""
    spec = README_TABLES[name]
    path = Path(studies_dir) / spec.study / "table.csv"
    with open(path, newline="") as fh:
        table = list(csv.DictReader(fh))
    key_columns = [col for _, col in spec.columns[: len(spec.rows[0])]]
    by_key = {tuple(row[c] for c in key_columns): row for row in table}
    lines = ["| " + " | ".join(head for head, _ in spec.columns) + " |", "|" + "---|" * len(spec.columns)]
    for key in spec.rows:
        if key not in by_key:
            raise ConfigError(f"{path} row", " / ".join(key), f"the study has {sorted(by_key)}")
        lines.append("| " + " | ".join(by_key[key][col] for _, col in spec.columns) + " |")
    return "\n".join(lines) + "\n"


def updated(text: str, studies_dir: Path, study: str | None = None) -> str:
    """``text`` (a README) with its marked tables rewritten (only those of ``study`` if given)."""
    for name, spec in README_TABLES.items():
        if study is not None and spec.study != study:
            continue
        start, end = f"<!-- table:{name} -->", f"<!-- /table:{name} -->"
        pattern = re.compile(re.escape(start) + r"\n.*?" + re.escape(end), re.S)
        if not pattern.search(text):
            continue  # a README without this table
        table = render(name, studies_dir)
        text = pattern.sub(lambda _: f"{start}\n{table}{end}", text)  # noqa: B023 (called by sub, at once)
    return text


def update_readme(readme: Path, studies_dir: Path, study: str | None = None) -> bool:
    """Rewrite the marked tables of ``readme``; True if it changed."""
    readme = Path(readme)
    if not readme.is_file():
        return False
    old = readme.read_text()
    new = updated(old, studies_dir, study)
    if new != old:
        readme.write_text(new)
    return new != old


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(__file__).resolve().parents[2]  # coop/analysis/ -> the checkout
    readme, studies = root / "README.md", root / "studies"
    if "--check" in argv:
        if updated(readme.read_text(), studies) != readme.read_text():
            print(
                f"{readme}: its tables differ from {studies}; run python -m coop.analysis.readme_tables",
                file=sys.stderr,
            )
            return 1
        return 0
    print(f"{readme}: {'rewritten' if update_readme(readme, studies) else 'already up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The README's tables of figures, made from the studies' outputs, never by hand.

A table of the README sits between ``<!-- table:NAME -->`` and ``<!-- /table:NAME -->``; its
rows and columns are chosen from ``studies/STUDY/table.csv`` (written by ``coop study STUDY``)
by :data:`README_TABLES`. ``coop study STUDY`` rewrites the README's tables of that study
(the README next to STUDIES.md). The timing table (``<!-- table:timings -->``) is made from
``benchmarks/timings.json``: measured wall times, each with its date, commit and BENCHMARKS.md
section (:func:`render_timings`). The figures the README's prose copies from a study's table
are :mod:`coop.analysis.readme_quotes`: each is rewritten in place, in its words, from the table.
By hand, after editing a table.csv, timings.json or this module:

    python -m coop.analysis.readme_tables            # rewrite README.md from studies/ and timings.json
    python -m coop.analysis.readme_tables --check    # exit 1 if README.md differs (tests do this)
"""

from __future__ import annotations

import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path

from coop.analysis.readme_quotes import quoted
from coop.analysis.tables import study_row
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


def _velocity_table(study: str, robots: tuple[str, ...], robot_columns) -> ReadmeTable:
    """A velocity study's README table: each estimator with ideal and 200 counts/deg encoders."""
    return ReadmeTable(
        study=study,
        rows=tuple((v, s) for v in ("observer", "difference", "oracle") for s in ("ideal", "200 counts/deg")),
        columns=(
            ("velocity", "velocity"),
            ("encoders", "sensing"),
            *((f"{r} {head}", f"{r} {col}") for r in robots for head, col in robot_columns),
            ("object held", "object_held"),
        ),
    )


def _baselines_table() -> ReadmeTable:
    """The baselines study's README table: every controller under every condition, the force
    and tracking errors' RMS and max per robot."""
    from coop.analysis.study_variants import BASELINE_COLUMNS, BASELINE_CONDITIONS, BASELINE_CONTROLLERS

    heads = {"force_rms_err_N": "force RMS [N]", "force_max_err_N": "force max [N]",
             "track_rms_mm": "track RMS [mm]", "track_max_mm": "track max [mm]"}  # fmt: skip
    return ReadmeTable(
        study="baselines",
        rows=tuple((c, condition) for c in BASELINE_CONTROLLERS for condition, _ in BASELINE_CONDITIONS),
        columns=(
            ("controller", "controller"),
            ("condition", "condition"),
            *(
                (f"{r} {heads[key]}", f"{r} {col}")
                for r in ("a465", "a255")
                for key, col, _ in BASELINE_COLUMNS
            ),
            ("object held", "object_held"),
        ),
    )


#: The README's tables, by marker name.
README_TABLES = {
    "velocity": _velocity_table("velocity", ("a465", "a255"), _ROBOT),
    # the Panda pair (coop study velocity --scenario panda): its figures in process, lockstep
    "velocity-panda": _velocity_table("velocity-panda", ("panda_1", "panda_2"), _ROBOT[:2]),
    # the paper's controller against the two baselines (coop study baselines)
    "baselines": _baselines_table(),
    # heavier boxes on the paper's path (coop study mass --scenario heavy)
    "mass-heavy": ReadmeTable(
        study="mass-heavy",
        rows=(
            *((m, "dynamics_share") for m in ("0.1", "0.5", "1.0", "2.0")),
            ("2.0", "weight_share"),
            ("2.0", "zero"),
        ),
        columns=(
            ("mass [kg]", "mass [kg]"),
            ("force.tangential", "force.tangential"),
            *((f"{r} {head}", f"{r} {col}") for r in ("a465", "a255") for head, col in _ROBOT[:2]),
            ("object held", "object_held"),
        ),
    ),
}


def render(name: str, studies_dir: Path) -> str:
    """The markdown table ``name`` of :data:`README_TABLES` from ``studies_dir``'s table.csv."""
    spec = README_TABLES[name]
    key_columns = [col for _, col in spec.columns[: len(spec.rows[0])]]
    lines = ["| " + " | ".join(head for head, _ in spec.columns) + " |", "|" + "---|" * len(spec.columns)]
    for key in spec.rows:
        row = study_row(spec.study, studies_dir, key, key_columns)
        lines.append("| " + " | ".join(row[col] for _, col in spec.columns) + " |")
    return "\n".join(lines) + "\n"


#: The marker name of the timing table, and its file in the checkout.
TIMINGS = "timings"
TIMINGS_FILE = Path("benchmarks") / "timings.json"
_TIMING_KEYS = ("command", "what", "wall_s", "note", "date", "commit")


def _seconds(wall: float | list[float]) -> str:
    """``97.0`` -> ``97.0 s``; ``[14.1, 16.1]`` -> ``14.1-16.1 s``; from 10 min on also in
    minutes: ``755`` -> ``755 s = 12.6 min``."""
    values = wall if isinstance(wall, list) else [wall]
    text = "-".join(str(v) for v in values) + " s"
    if min(values) >= 600:
        text += " = " + "-".join(f"{v / 60:.1f}" for v in values) + " min"
    return text


def render_timings(path: Path) -> str:
    """The README's timing table from ``path`` (benchmarks/timings.json): one row per command,
    its wall time on the 2-core machine, the date and the commit it was measured at."""
    path = Path(path)
    rows = json.loads(path.read_text())["rows"]
    lines = ["| command | what it runs | wall time, 2 cores | date | commit |", "|---|---|---|---|---|"]
    for i, row in enumerate(rows):
        missing = [k for k in _TIMING_KEYS if k not in row]
        if missing:
            raise ConfigError(f"{path} row {i}", row.get("command", "?"), f"give {', '.join(missing)}")
        if not re.fullmatch(r"\d{4}-\d{2}-\d{2}", row["date"]):
            raise ConfigError(f"{path} row {i} date", row["date"], "give YYYY-MM-DD")
        wall = f"{_seconds(row['wall_s'])} ({row['note']})" if row["note"] else _seconds(row["wall_s"])
        lines.append(f"| `{row['command']}` | {row['what']} | {wall} | {row['date']} | {row['commit']} |")
    return "\n".join(lines) + "\n"


def _replace(text: str, name: str, table: str) -> str:
    start, end = f"<!-- table:{name} -->", f"<!-- /table:{name} -->"
    pattern = re.compile(re.escape(start) + r"\n.*?" + re.escape(end), re.S)
    return pattern.sub(lambda _: f"{start}\n{table}{end}", text)


def updated(text: str, studies_dir: Path, study: str | None = None, timings: Path | None = None) -> str:
    """``text`` (a README) with its marked tables rewritten (only those of ``study`` if given),
    its figures quoted in the prose (:data:`coop.analysis.readme_quotes.README_QUOTES`, those of
    ``study`` only if given), and its timing table from ``timings`` if given."""
    if timings is not None and f"<!-- table:{TIMINGS} -->" in text:
        text = _replace(text, TIMINGS, render_timings(timings))
    for name, spec in README_TABLES.items():
        if study is not None and spec.study != study:
            continue
        start, end = f"<!-- table:{name} -->", f"<!-- /table:{name} -->"
        pattern = re.compile(re.escape(start) + r"\n.*?" + re.escape(end), re.S)
        if not pattern.search(text):
            continue  # a README without this table
        table = render(name, studies_dir)
        text = pattern.sub(lambda _: f"{start}\n{table}{end}", text)  # noqa: B023 (called by sub, at once)
    return quoted(text, studies_dir, study)


def update_readme(
    readme: Path, studies_dir: Path, study: str | None = None, timings: Path | None = None
) -> bool:
    """Rewrite the marked tables of ``readme``; True if it changed."""
    readme = Path(readme)
    if not readme.is_file():
        return False
    old = readme.read_text()
    new = updated(old, studies_dir, study, timings)
    if new != old:
        readme.write_text(new)
    return new != old


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = Path(__file__).resolve().parents[2]  # coop/analysis/ -> the checkout
    readme, studies, timings = root / "README.md", root / "studies", root / TIMINGS_FILE
    if "--check" in argv:
        if updated(readme.read_text(), studies, timings=timings) != readme.read_text():
            print(
                f"{readme}: its tables differ from {studies} or {timings};"
                " run python -m coop.analysis.readme_tables",
                file=sys.stderr,
            )
            return 1
        return 0
    changed = update_readme(readme, studies, timings=timings)
    print(f"{readme}: {'rewritten' if changed else 'already up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Whether a study's committed table is still what the code computes: some of its rows, rerun.

A study's table (``studies/KEY/table.csv``, written by ``coop study``) is a generated file, and
only ``coop study`` rewrites it: when the code changes a figure, the table goes stale until the
study runs again. :func:`row_spec` finds a row's variant (the scenario, and the robustness
study's seed, read from the command that made the table, in its section of STUDIES.md);
:func:`recompute_rows` runs it in process, as ``coop study`` does
(:func:`coop.analysis.cluster.run_variant`), and formats it as the study formats its rows
(:func:`row_of`); :func:`committed_row` reads the row of the same parameters from the table;
:func:`differences` names the cells that differ.

In process, lockstep, a run is deterministic: on one machine the cells are equal. The
tolerance is the table's own rounding: a number may differ by one unit of its last printed
digit (0.001 in "0.242"), so that a value on a rounding edge, whose last bit another CPU's
floating point may flip, is not a difference; any other cell (True, "-", a label) must be equal.

    python -m coop.analysis.table_check velocity observer-ideal delay T1ms-d0   # exit 1 if one is stale
"""

from __future__ import annotations

import csv
import re
import sys
from dataclasses import dataclass
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import TYPE_CHECKING

from coop.analysis.study_variants import COLUMNS, NUMERIC_STUDIES, ROBOT_COLUMNS, ROBUSTNESS, STUDIES, Variant
from coop.errors import ConfigError

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: The checkout's studies/ and STUDIES.md (the committed tables and the commands that made them).
ROOT = Path(__file__).resolve().parents[2]


def study_command(key: str, studies_md: Path) -> dict[str, str]:
    """The ``coop study`` command of section ``key`` of ``studies_md``: {"name", and each flag
    without its dashes, e.g. "scenario"}."""
    text = Path(studies_md).read_text()
    section = re.search(rf"<!-- study:{re.escape(key)} -->(.*?)<!-- /study:{re.escape(key)} -->", text, re.S)
    if section is None:
        raise ConfigError("study", key, f"{studies_md} has no section <!-- study:{key} -->")
    line = re.search(r"^coop study (\S+)((?: --\S+ \S+)*)\s*$", section.group(1), re.M)
    if line is None:
        raise ConfigError(f"{studies_md} section {key}", "command", "give its `coop study NAME ...` line")
    flags = dict(re.findall(r"--(\S+) (\S+)", line.group(2)))
    return {"name": line.group(1), **flags}


@dataclass(frozen=True)
class RowSpec:
    """Row ``label`` of study ``key``: the study's ``name``, the ``scenario`` of its command
    and the ``variant`` of the row (None for the numeric ``gains``, whose rows are robots)."""

    key: str
    label: str
    name: str
    scenario: Scenario
    variant: Variant | None

    def run_scenario(self) -> Scenario:
        """The scenario the row's run simulates (the variant's changes applied)."""
        from coop.scenario import with_overrides

        if self.variant is None or not self.variant.overrides:
            return self.scenario
        return with_overrides(self.scenario, **self.variant.overrides)


@dataclass(frozen=True)
class Row:
    """One row of a study's table: its cells by column header, and the columns that name the
    row (the variant's parameters; for ``gains``, the robot) rather than measure it."""

    cells: dict[str, str]
    params: tuple[str, ...]


def row_spec(key: str, label: str, studies_md: Path = ROOT / "STUDIES.md") -> RowSpec:
    """Row ``label`` (a variant's label, e.g. "observer-ideal", "draw-0000"; for ``gains``, the
    robot) of study ``key`` (a directory of studies/, e.g. "velocity-panda")."""
    from coop.analysis import robustness
    from coop.scenario import load_scenario
    from coop.scenarios import resolve_scenario_path

    command = study_command(key, studies_md)
    name = command["name"]
    scenario = load_scenario(resolve_scenario_path(command.get("scenario", "paper")))
    if name in NUMERIC_STUDIES:
        if label not in scenario.robot_names:
            raise ConfigError(f"study {key} row", label, f"give one of {scenario.robot_names}")
        return RowSpec(key, label, name, scenario, None)
    if name == ROBUSTNESS:
        draw = int(label.removeprefix("draw-"))
        variants = robustness.robustness_variants(scenario, draw + 1, int(command.get("seed", 0)))
        return RowSpec(key, label, name, scenario, variants[draw])
    if name not in STUDIES:
        raise ConfigError("study", name, f"give one of {sorted(STUDIES) + [ROBUSTNESS]}")
    by_label = {v.label: v for v in STUDIES[name](scenario)}
    if label not in by_label:
        raise ConfigError(f"study {name} row", label, f"give one of {list(by_label)}")
    return RowSpec(key, label, name, scenario, by_label[label])


def row_of(spec: RowSpec, metrics: dict) -> Row:
    """The row the study writes for a run of ``spec.run_scenario()`` that gave ``metrics``
    (metrics.json's dict, e.g. :func:`coop.launch.inproc.run_inproc`'s)."""
    from coop.analysis import robustness
    from coop.analysis.study import table_rows

    assert spec.variant is not None, "the gains study has no runs"
    if spec.name == ROBUSTNESS:
        header, rows = robustness.table([spec.variant], [metrics], robustness.summary([metrics]))
    else:
        robot_columns, object_columns = COLUMNS.get(spec.name, (ROBOT_COLUMNS, ()))
        header, rows = table_rows(spec.scenario, [spec.variant], [metrics], robot_columns, object_columns)
    return Row(dict(zip(header, rows[0])), tuple(spec.variant.params))


def recompute_rows(specs: list[RowSpec]) -> list[Row]:
    """Each row of ``specs`` computed now: a run in process (lockstep) per distinct scenario,
    as ``coop study`` runs a variant (:func:`coop.analysis.cluster.run_variant`), shared by the
    rows whose variants simulate the same scenario (the paper's own run is a row of velocity,
    delay and mismatch); the gains study's rows are computed without a run."""
    from coop.analysis import cluster
    from coop.analysis.gains_study import gains_rows

    runs: list[tuple[Scenario, dict]] = []
    gains: list[tuple[Scenario, dict]] = []  # the gains study's rows by robot, per scenario
    out = []
    for spec in specs:
        if spec.variant is None:
            by_robot = next((g for s, g in gains if s == spec.scenario), None)
            if by_robot is None:
                header, rows, _ = gains_rows(spec.scenario)
                by_robot = {r[0]: dict(zip(header, r)) for r in rows}
                gains.append((spec.scenario, by_robot))
            out.append(Row(by_robot[spec.label], ("robot",)))
            continue
        sc = spec.run_scenario()
        metrics = next((m for s, m in runs if s == sc), None)
        if metrics is None:
            result = cluster.run_variant(sc, Variant(spec.label, {}))
            if result["metrics"] is None:
                raise ConfigError(f"study {spec.key} row", spec.label, f"the run failed: {result['error']}")
            metrics = result["metrics"]
            runs.append((sc, metrics))
        out.append(row_of(spec, metrics))
    return out


def committed_row(key: str, row: Row, studies_dir: Path = ROOT / "studies") -> dict[str, str]:
    """The row of ``studies_dir/key/table.csv`` whose parameter cells equal ``row``'s."""
    path = Path(studies_dir) / key / "table.csv"
    with open(path, newline="") as fh:
        table = list(csv.DictReader(fh))
    found = [r for r in table if all(r.get(c) == row.cells[c] for c in row.params)]
    if len(found) != 1:
        named = " / ".join(row.cells[c] for c in row.params)
        raise ConfigError(f"{path} row", named, f"give a table with exactly one such row, not {len(found)}")
    return found[0]


def _last_digit(cell: str) -> Decimal | None:
    """One unit of ``cell``'s last printed digit, or None if it is no plain decimal number."""
    try:
        value = Decimal(cell)
    except InvalidOperation:
        return None
    if not value.is_finite() or "e" in cell.lower():
        return None
    return Decimal(1).scaleb(value.as_tuple().exponent)  # type: ignore[arg-type]


def differences(committed: dict[str, str], computed: dict[str, str]) -> list[str]:
    """The cells of ``computed`` that ``committed`` does not have: a number more than one unit
    of its last printed digit away, any other cell not equal, a column missing."""
    out = []
    for column, now in computed.items():
        if column == "error":
            continue
        then = committed.get(column)
        if then is None:
            out.append(f"{column}: not in the table")
            continue
        unit = _last_digit(then)
        if unit is not None and _last_digit(now) is not None:
            if abs(Decimal(now) - Decimal(then)) > unit:
                out.append(f"{column}: table {then}, code {now}")
        elif then != now:
            out.append(f"{column}: table {then!r}, code {now!r}")
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m coop.analysis.table_check KEY LABEL [KEY LABEL ...]``: exit 1 if a row differs."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or len(argv) % 2:
        print("usage: python -m coop.analysis.table_check STUDY_KEY ROW_LABEL [STUDY_KEY ROW_LABEL ...]")
        return 2
    specs = [row_spec(key, label) for key, label in zip(argv[::2], argv[1::2])]
    stale = 0
    for spec, row in zip(specs, recompute_rows(specs)):
        diff = differences(committed_row(spec.key, row), row.cells)
        stale += bool(diff)
        for line in diff or ["the table's row is what the code computes"]:
            print(f"{spec.key} {spec.label}: {line}")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())

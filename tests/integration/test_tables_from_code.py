"""The studies' committed tables are what today's code computes: the cheapest row of each,
rerun in process (coop/analysis/table_check.py), against studies/KEY/table.csv (which the
README's generated tables and STUDIES.md copy; tests/unit/test_readme_tables.py checks those
copies against the files).

Tolerance (table_check.differences): a number may differ from the table by one unit of its last
printed digit (the table's rounding: 0.001 in "0.242"), any other cell must be equal. The runs
are deterministic (in process, lockstep), so on one machine the cells are equal; the unit only
covers a value on a rounding edge.

Not slow: the rows on the 6 s short scenario (one run each, about 3 s), and the gains study's
(no simulation). Slow (``slow``: 90 s scenarios, about 15-40 s each on 2 cores): one row of each
study of a 90 s scenario that no other slow test runs already; the paper's own run, a row of
the velocity, delay and mismatch studies, is checked on tests/integration/test_paper_inproc.py's
runs.
"""

from __future__ import annotations

import pytest

from coop.analysis import table_check

#: (study key, row label): the cheapest row of each table of a study on the short scenario.
SHORT_ROWS = [
    ("mass", "m0.1kg-zero"),  # short itself
    ("gains-sweep", "kd12-lambda20"),  # short with the a465's Lambda 21 -> 20
    ("robustness", "draw-0000"),
]
#: ... and of the studies of a 90 s scenario other than the paper itself (their runs are
#: as long as any other row's, except delay-gains, at T = 4 ms: a quarter of the agents' steps).
LONG_ROWS = [
    ("delay-gains", "kr1-d0"),
    ("mass-heavy", "m0.1kg-zero"),
    ("velocity-panda", "observer-ideal"),
]


def check(rows: list[tuple[str, str]]) -> dict[str, list[str]]:
    specs = [table_check.row_spec(key, label) for key, label in rows]
    stale = {}
    for spec, row in zip(specs, table_check.recompute_rows(specs)):
        diff = table_check.differences(table_check.committed_row(spec.key, row), row.cells)
        if diff:
            stale[f"{spec.key} {spec.label}"] = diff
    return stale


def test_the_short_scenario_tables_are_what_the_code_computes():
    assert check(SHORT_ROWS) == {}, "rerun `coop study` for these tables (STUDIES.md has the commands)"


def test_the_gains_table_is_what_the_code_computes():
    assert check([("gains", "a465"), ("gains", "a255")]) == {}  # one computation for both rows


@pytest.mark.slow
@pytest.mark.parametrize("key, label", LONG_ROWS)
def test_the_long_scenario_tables_are_what_the_code_computes(key, label):
    assert check([(key, label)]) == {}, f"rerun `coop study` for {key} (STUDIES.md has the command)"


def test_a_stale_cell_is_a_difference_and_the_rounding_is_not():
    committed = {"velocity": "observer", "a465 force RMS err [N]": "0.242", "object_held": "True"}
    assert table_check.differences(committed, {**committed, "a465 force RMS err [N]": "0.243"}) == []
    assert table_check.differences(committed, {**committed, "a465 force RMS err [N]": "0.244"}) == [
        "a465 force RMS err [N]: table 0.242, code 0.244"
    ]
    assert table_check.differences(committed, {**committed, "object_held": "False"}) == [
        "object_held: table 'True', code 'False'"
    ]
    # "-" (an object never lost) against a number, and a value in the table's exponent form
    assert table_check.differences({"x": "-", "n": "1.653e-06"}, {"x": "0.5", "n": "1.654e-06"}) == [
        "x: table '-', code '0.5'",
        "n: table '1.653e-06', code '1.654e-06'",
    ]


def test_rows_of_the_same_scenario_share_one_run():
    """The paper's own run is a row of three studies: their variants simulate equal scenarios."""
    specs = [
        table_check.row_spec("velocity", "observer-ideal"),
        table_check.row_spec("delay", "T1ms-d0"),
        table_check.row_spec("mismatch", "mass1-damping1"),
    ]
    assert specs[0].run_scenario() == specs[1].run_scenario() == specs[2].run_scenario()
    assert specs[0].run_scenario() != table_check.row_spec("delay", "T1ms-d1").run_scenario()

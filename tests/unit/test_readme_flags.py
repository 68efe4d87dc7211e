"""The README's flag table ("What `coop run` takes") and `coop run --help` name the same flags.

The flags are read from argparse's own parser (:func:`coop.cli.main.build_parser`), not from
scraped help text; the help is then checked to show each of them (none is suppressed). Every
flag of the parser is in the table's first column, and every flag the table names anywhere
(its meanings refer to others, e.g. `--timeout`) is one of the parser's.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from coop.cli.main import build_parser

README = Path(__file__).resolve().parents[2] / "README.md"
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")


def run_parser() -> argparse.ArgumentParser:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices["run"]


def parser_flags(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """Every long option of ``parser`` but --help, with its action."""
    return {o: a for a in parser._actions for o in a.option_strings if o.startswith("--") and o != "--help"}


def flag_table(text: str) -> list[list[str]]:
    """The cells of each row of the table under "## What `coop run` takes", header left out."""
    section = text.split("## What `coop run` takes", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("|")]
    assert rows[0].startswith("| flag | meaning |") and set(rows[1]) <= set("|-"), rows[:2]
    # a cell may hold an escaped pipe (`zenoh\|inproc`): split on the others only
    return [re.split(r"(?<!\\)\|", row.strip().strip("|")) for row in rows[2:]]


def test_every_flag_of_coop_run_is_in_the_readme_table_and_back():
    flags = parser_flags(run_parser())
    table = flag_table(README.read_text())
    first_column = {f for row in table for f in FLAG.findall(row[0])}
    anywhere = {f for row in table for cell in row for f in FLAG.findall(cell)}
    assert sorted(set(flags) - first_column) == [], "flags of `coop run --help` missing from the README table"
    assert sorted(anywhere - set(flags)) == [], "flags in the README table that `coop run` does not take"
    assert len(flags) >= 30  # 31 on 2026-12-24: the check sees them all


def test_coop_run_help_shows_every_flag():
    parser = run_parser()
    text = parser.format_help()
    for flag, action in parser_flags(parser).items():
        assert action.help not in (None, argparse.SUPPRESS), flag
        assert re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", text), flag


def test_the_table_reader_sees_a_missing_flag():
    """The check can fail: a table without the --deadline row names it."""
    text = README.read_text().replace("`--deadline S`", "")
    table = flag_table(text)
    assert "--deadline" not in {f for row in table for f in FLAG.findall(row[0])}

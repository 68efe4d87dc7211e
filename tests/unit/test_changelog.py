"""CHANGELOG.md (Keep a Changelog) and ``coop --version`` name the same version: its top entry is
``## [X] - YYYY-MM-DD`` (under an optional ``## [Unreleased]``), and X is pyproject.toml's version
and the first line of ``coop --version``."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from coop.cli.main import main

REPO = Path(__file__).resolve().parents[2]
ENTRY = re.compile(r"^## \[(?P<version>[^\]]+)\] - (?P<date>\d{4}-\d{2}-\d{2})$", re.M)


#: Keep a Changelog's heading for what is merged but not yet released: only at the top.
UNRELEASED = "## [Unreleased]"


def top_entry() -> tuple[str, str]:
    """The newest released entry: the first heading, or the second under ``## [Unreleased]``."""
    text = (REPO / "CHANGELOG.md").read_text()
    headings = re.findall(r"^## .*$", text, re.M)
    assert headings, "CHANGELOG.md has no entry"
    assert UNRELEASED not in headings[1:], "## [Unreleased] may only be the first heading"
    first = headings[1] if headings[0] == UNRELEASED and len(headings) > 1 else headings[0]
    match = ENTRY.match(first)
    assert match is not None, f"CHANGELOG.md's top entry is not '## [X] - YYYY-MM-DD': {first!r}"
    return match["version"], match["date"]


def test_the_top_entry_is_pyprojects_version():
    version, _ = top_entry()
    assert version == tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["version"]


def test_coop_version_prints_the_top_entry(capsys):
    version, _ = top_entry()
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.splitlines()[0] == f"coop-control {version}"


def test_entries_are_newest_first():
    dates = [m["date"] for m in ENTRY.finditer((REPO / "CHANGELOG.md").read_text())]
    assert dates and dates == sorted(dates, reverse=True)

"""CHANGELOG.md (Keep a Changelog) and ``coop --version`` name the same version: its top entry is
``## [X] - YYYY-MM-DD``, and X is pyproject.toml's version and the first line of ``coop --version``."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from coop.cli.main import main

REPO = Path(__file__).resolve().parents[2]
ENTRY = re.compile(r"^## \[(?P<version>[^\]]+)\] - (?P<date>\d{4}-\d{2}-\d{2})$", re.M)


UNRELEASED = "## [Unreleased]"


def top_entry() -> tuple[str, str]:
    """The newest released entry (an "Unreleased" section above it holds what comes next)."""
    text = (REPO / "CHANGELOG.md").read_text()
    first = re.search(r"^## (?!\[Unreleased\]$).*$", text, re.M)
    assert first is not None, "CHANGELOG.md has no entry"
    match = ENTRY.match(first.group(0))
    assert match is not None, f"CHANGELOG.md's top entry is not '## [X] - YYYY-MM-DD': {first.group(0)!r}"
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


def test_unreleased_if_any_is_the_first_section():
    headings = re.findall(r"^## .*$", (REPO / "CHANGELOG.md").read_text(), re.M)
    assert UNRELEASED not in headings[1:]


def test_entries_are_newest_first():
    dates = [m["date"] for m in ENTRY.finditer((REPO / "CHANGELOG.md").read_text())]
    assert dates and dates == sorted(dates, reverse=True)

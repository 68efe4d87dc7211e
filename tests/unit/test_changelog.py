"""CHANGELOG.md (Keep a Changelog) and ``coop --version`` name the same version: its top released
entry is ``## [X] - YYYY-MM-DD``, and X is pyproject.toml's version and the first line of
``coop --version``. Above it may stand one ``## [Unreleased]`` section (Keep a Changelog's), for
changes not yet in a version."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from coop.cli.main import main

REPO = Path(__file__).resolve().parents[2]
UNRELEASED = "## [Unreleased]"
ENTRY = re.compile(r"^## \[(?P<version>[^\]]+)\] - (?P<date>\d{4}-\d{2}-\d{2})$", re.M)


def top_entry() -> tuple[str, str]:
    text = (REPO / "CHANGELOG.md").read_text()
    headings = re.findall(r"^## .*$", text, re.M)
    if headings and headings[0] == UNRELEASED:
        headings = headings[1:]
    assert headings, "CHANGELOG.md has no entry"
    match = ENTRY.match(headings[0])
    assert match is not None, f"CHANGELOG.md's top entry is not '## [X] - YYYY-MM-DD': {headings[0]!r}"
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


def test_only_the_top_section_may_be_unreleased():
    headings = re.findall(r"^## .*$", (REPO / "CHANGELOG.md").read_text(), re.M)
    assert UNRELEASED not in headings[1:], "one [Unreleased] section, at the top"

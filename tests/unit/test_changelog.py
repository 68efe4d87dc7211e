"""CHANGELOG.md (Keep a Changelog) and ``coop --version`` name the same version: its top released
entry is ``## [X] - YYYY-MM-DD``, and X is pyproject.toml's version and the first line of
``coop --version``. Above it there may be one ``## [Unreleased]`` section (Keep a Changelog's name
for the changes not yet in a version), and nowhere else."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from coop.cli.main import main

REPO = Path(__file__).resolve().parents[2]
ENTRY = re.compile(r"^## \[(?P<version>[^\]]+)\] - (?P<date>\d{4}-\d{2}-\d{2})$", re.M)
UNRELEASED = "## [Unreleased]"


def headings() -> list[str]:
    return re.findall(r"^## .*$", (REPO / "CHANGELOG.md").read_text(), re.M)


def top_entry() -> tuple[str, str]:
    released = [h for h in headings() if h != UNRELEASED]
    assert released, "CHANGELOG.md has no entry"
    match = ENTRY.match(released[0])
    assert match is not None, f"CHANGELOG.md's top entry is not '## [X] - YYYY-MM-DD': {released[0]!r}"
    return match["version"], match["date"]


def test_unreleased_is_the_top_section_if_there_is_one():
    assert UNRELEASED not in headings()[1:]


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

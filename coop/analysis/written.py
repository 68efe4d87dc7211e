"""The files a command wrote, to list them on the console (``coop study``).

A snapshot of the modification times before the command and one after: a file is written if
it is new or its time changed. The times are the file system's own, so nothing relies on the
writer saying what it wrote.
"""

from __future__ import annotations

from pathlib import Path


def snapshot(*roots: Path) -> dict[Path, int]:
    """Every file under ``roots`` (or a root that is a file) and its modification time [ns]."""
    files: dict[Path, int] = {}
    for root in map(Path, roots):
        paths = [root] if root.is_file() else (root.rglob("*") if root.is_dir() else [])
        files.update({p: p.stat().st_mtime_ns for p in paths if p.is_file()})
    return files


def written_since(before: dict[Path, int], *roots: Path) -> list[Path]:
    """The files under ``roots`` that are new or rewritten since the snapshot ``before``."""
    return sorted(p for p, mtime in snapshot(*roots).items() if before.get(p) != mtime)


def describe_written(paths: list[Path]) -> list[str]:
    """One line per file written, but one per study's ``runs/`` folder (a robustness study
    writes two files for each of its hundreds of draws): the folder, and how many of each name."""
    runs: dict[Path, dict[str, int]] = {}
    lines = []
    for p in paths:
        if p.parent.parent.name == "runs":
            names = runs.setdefault(p.parent.parent, {})
            names[p.name] = names.get(p.name, 0) + 1
        else:
            lines.append(str(p))
    for d, names in sorted(runs.items()):
        lines.append(f"{d}/*/: " + ", ".join(f"{n} x {name}" for name, n in sorted(names.items())))
    return lines

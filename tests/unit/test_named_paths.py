"""Every repository path that a reader is pointed to exists: in README.md, SAFETY.md and
STUDIES.md, in the bundled scenarios (which the README tells users to copy, comments and all),
and in the docstrings of every module, class and function of the packages, the benchmarks and
the tests.

A path is a run of ``name/`` parts that begins at a top-level entry of the checkout (``coop/``,
``tests/``, ``docs/``, ...) and ends in a file with one of EXTENSIONS, or a folder written with
its trailing slash (``coop/scenario/``). Left out, and why:

- a part in capitals or in angle brackets is a placeholder the text defines
  (``coop/models/NAME.xml``, ``studies/STUDY/table.csv``, ``coop/<run>/``);
- what a run writes (``runs/``, ``DIR/recording.rrd``) does not begin at a top-level entry that
  is in the checkout, and is not a repository path.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
EXTENSIONS = ("py", "toml", "xml", "md", "json", "json5", "png", "csv", "sh", "txt", "html")
DOCUMENTS = ("README.md", "SAFETY.md", "STUDIES.md")
PACKAGES = ("coop", "agents", "plant", "bus_schema", "dashboards", "benchmarks", "tests")
_PART = r"[A-Za-z0-9_.-]+"
FILE = re.compile(rf"(?<![\w./<>{{}}-])((?:{_PART}/)+{_PART}\.(?:{'|'.join(EXTENSIONS)}))\b")
FOLDER = re.compile(r"(?<![\w./<>{}-])((?:[a-z0-9_.-]+/)+)(?![\w<{])")


def top_level() -> set[str]:
    """The checkout's top-level entries, less the folders .gitignore names (``runs/``, which
    README command (a) writes, ``.venv/``, ``mutants/``, ...): they are no repository paths.
    With ``runs/`` counted, the README's two commands in one fresh clone failed here."""
    ignored = {
        line.strip().strip("/")
        for line in (REPO / ".gitignore").read_text().splitlines()
        if line.strip().endswith("/") and "*" not in line
    }
    return {p.name for p in REPO.iterdir() if p.name not in ignored | {".git"}}


def missing(text: str, tops: set[str]) -> list[str]:
    """The repository paths ``text`` names that do not exist."""
    out = []
    for pattern in (FILE, FOLDER):
        for m in pattern.finditer(text):
            path = m.group(1)
            parts = path.rstrip("/").split("/")
            if parts[0] not in tops or any(p.split(".")[0].isupper() for p in parts):
                continue
            if not (REPO / path).exists():
                out.append(path)
    return out


def docstrings(path: Path):
    """(line, docstring) of the module and of every class and function of ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            text = ast.get_docstring(node, clean=False)
            if text:
                yield getattr(node, "lineno", 1), text


def test_every_path_in_the_documents_exists():
    tops = top_level()
    bad = {doc: missing((REPO / doc).read_text(), tops) for doc in DOCUMENTS}
    assert {doc: paths for doc, paths in bad.items() if paths} == {}


def test_every_path_in_the_bundled_scenarios_exists():
    tops = top_level()
    scenarios = sorted((REPO / "coop" / "scenarios").glob("*.toml"))
    assert len(scenarios) >= 11  # 11 on 2026-12-24
    bad = {p.name: missing(p.read_text(), tops) for p in scenarios}
    assert {name: paths for name, paths in bad.items() if paths} == {}


def test_every_path_in_a_docstring_exists():
    tops = top_level()
    bad = []
    files = [f for pkg in PACKAGES for f in sorted((REPO / pkg).rglob("*.py"))]
    assert len(files) > 150  # every module of the packages, benchmarks and tests
    for f in files:
        for line, text in docstrings(f):
            bad += [f"{f.relative_to(REPO)}:{line}: {p}" for p in missing(text, tops)]
    assert bad == []


def test_a_moved_module_is_seen():
    """The check can fail: the scenarios' old path of the task path, and a stale folder."""
    tops = top_level()
    assert missing("the blends (see coop/task_path.py) and coop/scenario/task_path.py", tops) == [
        "coop/task_path.py"
    ]
    assert missing("in `coop/scenarioz/` and coop/models/NAME.xml, coop/<run>/", tops) == ["coop/scenarioz/"]

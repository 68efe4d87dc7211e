"""The package as a user installs it: a wheel in a fresh venv, run from a folder outside the checkout.

The wheel is built (``pip wheel --no-deps``) from a copy of the files pyproject.toml names, so
the build writes nothing into the checkout. The build backend comes from the package index,
as pyproject's [build-system] asks: a venv's own setuptools may be too old or lack ``wheel``.

The fresh venv gets coop-control from the wheel alone (``pip install --no-deps``) and its
dependencies from the test venv: one .pth file lists the test venv's site-packages and repeats
the lines of its .pth files, except the editable install's (``__editable__*``, or a path into
this checkout outside the venv), which would bring the checkout back and prove nothing.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

from coop.results import rundir

REPO = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())
BUNDLED = {
    "paper",
    "short",
    "three",
    "three_short",
    "four_short",
    "panda",
    "panda_short",
    "panda_a465",
    "panda_a465_short",
    "heavy",
    "heavy_short",
}
MODELS = {"a465", "a255", "panda"}
TOP_LEVEL = ("coop", "agents", "plant", "bus_schema", "dashboards")


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    """Run cmd; on failure, fail the test with its output."""
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if res.returncode != 0:
        pytest.fail(f"{' '.join(map(str, cmd))} exited {res.returncode}\n{res.stdout}\n{res.stderr}")
    return res


def _source_copy(dst: Path) -> Path:
    """pyproject.toml, its readme and the packages it finds, copied to ``dst``."""
    dst.mkdir()
    shutil.copy2(REPO / "pyproject.toml", dst)
    shutil.copy2(REPO / PYPROJECT["project"]["readme"], dst)
    # [tool.setuptools.packages.find] include: "coop*", "agents*", ... (each top-level package).
    include = PYPROJECT["tool"]["setuptools"]["packages"]["find"]["include"]
    for top in sorted({p.split(".")[0].rstrip("*") for p in include}):
        shutil.copytree(REPO / top, dst / top, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    return dst


def _dependency_pth() -> str:
    """The test venv's site-packages and its .pth lines, minus anything of the editable install."""
    dirs = list(dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib")))
    prefix = Path(sys.prefix).resolve()
    lines = list(dirs)
    for d in dirs:
        for pth in sorted(Path(d).glob("*.pth")):
            if pth.name.startswith("__editable__"):
                continue
            for line in pth.read_text().splitlines():
                if line.startswith(("import ", "import\t")):
                    if "__editable__" not in line:
                        lines.append(line)
                elif line.strip() and not line.startswith("#"):
                    path = (Path(d) / line.strip()).resolve()  # relative to its own site dir
                    if not path.is_relative_to(REPO) or path.is_relative_to(prefix):
                        lines.append(str(path))  # not a path into the checkout (a legacy editable)
    return "\n".join(lines) + "\n"


def _clean_env() -> dict:
    """This environment without anything that points Python at the checkout."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV")
    }
    env["PYTHONNOUSERSITE"] = "1"
    return env


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel, venv python, venv coop script, a working folder outside the checkout)."""
    root = tmp_path_factory.mktemp("wheel")
    assert not root.resolve().is_relative_to(REPO), "the temporary folder must be outside the checkout"
    dist = root / "dist"
    _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--quiet",
            "-w",
            dist,
            _source_copy(root / "src"),
        ],
        env=_clean_env(),
        timeout=300,
    )
    (wheel,) = dist.glob("coop_control-*.whl")
    venv = root / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], env=_clean_env(), timeout=120)
    python = venv / "bin" / "python"
    # The wheel first, and only then the dependencies' .pth: pip must not see the test venv's
    # coop-control, or it would try to replace it.
    _run(
        [sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--quiet", wheel],
        env=_clean_env(),
        timeout=300,
    )
    purelib = _run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], env=_clean_env()
    ).stdout.strip()
    (Path(purelib) / "00-coop-test-dependencies.pth").write_text(_dependency_pth())
    elsewhere = root / "elsewhere"
    elsewhere.mkdir()
    return wheel, python, venv / "bin" / "coop", elsewhere


def test_the_wheel_holds_the_packages_and_the_bundled_scenarios(installed):
    wheel = installed[0]
    names = zipfile.ZipFile(wheel).namelist()
    assert {Path(n).stem for n in names if n.startswith("coop/scenarios/") and n.endswith(".toml")} == BUNDLED
    assert {Path(n).stem for n in names if n.startswith("coop/models/") and n.endswith(".xml")} == MODELS
    assert {n.split("/")[0] for n in names if not n.startswith("coop_control-")} == set(TOP_LEVEL)


def test_the_installed_package_is_imported_from_the_new_venv(installed):
    _, python, _, elsewhere = installed
    code = (
        "import importlib, json, sys; import coop.scenarios as s; "
        "w = {m: importlib.import_module(m).__file__ for m in sys.argv[1:]}; "
        "w['coop/scenarios'] = str(s.scenarios_dir()); print(json.dumps(w))"
    )
    where = json.loads(_run([python, "-c", code, *TOP_LEVEL], cwd=elsewhere, env=_clean_env()).stdout)
    venv = python.parent.parent.resolve()
    for name, path in where.items():
        assert Path(path).resolve().is_relative_to(venv), f"{name} imported from {path}"
        assert not Path(path).resolve().is_relative_to(REPO), f"{name} imported from the checkout"


def test_python_m_coop_prints_the_versions(installed):
    _, python, _, elsewhere = installed
    out = _run([python, "-m", "coop", "--version"], cwd=elsewhere, env=_clean_env()).stdout
    first, *libraries = out.splitlines()
    assert first == f"coop-control {PYPROJECT['project']['version']}"
    assert [line.split()[0] for line in libraries] == ["zenoh", "mujoco", "pin", "rerun", "python"]
    assert "not installed" not in out


@pytest.mark.parametrize("scenario", ["short", "panda_short"])
def test_coop_run_short_inproc_from_a_folder_outside_the_checkout(installed, scenario):
    """The CRS pair and the Panda pair (its model file read from the installed package)."""
    _, _, coop, elsewhere = installed
    res = _run(
        [
            coop,
            "run",
            "--scenario",
            scenario,
            "--transport",
            "inproc",
            "--no-dashboard",
            "--no-progress",
            "--out",
            f"run-{scenario}",
        ],
        cwd=elsewhere,
        env=_clean_env(),
        timeout=300,
    )
    out = elsewhere / f"run-{scenario}"
    assert f"run directory: run-{scenario}" in res.stdout
    for name in (rundir.METRICS, rundir.TRUTH, rundir.SCENARIO):
        assert (out / name).is_file(), f"{name} missing from the run directory"
    metrics = rundir.read_metrics(out)
    assert metrics["sim_time_s"] == pytest.approx(6.0, abs=0.01)
    assert metrics["object_held"] is True
    assert set(rundir.read_truth(out)) >= {"t", "object.pos"}

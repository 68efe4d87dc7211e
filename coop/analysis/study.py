"""``coop study NAME``: a named grid of scenario variants, run in process in parallel, tabulated.

    coop study velocity [--scenario paper] [--jobs 2] [--out studies]
    coop study gains    [--scenario paper] [--out studies]
    coop study delay    [--scenario paper] [--jobs 2] [--out studies]
    coop study mismatch [--scenario paper] [--jobs 2] [--out studies]
    coop study mass     [--scenario short] [--jobs 1] [--out studies]

A simulation study is a list of :class:`Variant` (a label, the table's parameter columns and the
:func:`coop.scenario.with_overrides` changes). Each variant runs with :func:`coop.launch.inproc.
run_inproc` (lockstep, bit-identical to a Zenoh run) as one Dask task (:mod:`coop.analysis.cluster`:
``jobs`` local worker processes, or a cluster's workers with ``--scheduler``), into
``OUT/NAME/runs/LABEL/`` (``OUT/NAME-SCENARIO/`` for a scenario other than paper and short,
:func:`study_key`; metrics.json and scenario.toml; truth.npz is deleted once measured
unless ``keep_truth``; ``keep_rosbag`` adds the run's rosbag2 bag, ``rosbag2/``). Every
figure of the table is one of metrics.json, computed from the recorded truth by
:mod:`coop.results.metrics`. The study writes ``OUT/NAME/table.md``, ``table.csv``,
``figure.png``, and replaces its section of a STUDIES.md with the command and table: by default
``OUT/STUDIES.md``, so that a study writes inside OUT only (a plain run in a checkout leaves the
tracked STUDIES.md alone); ``--studies-md PATH`` puts it in PATH instead (``--studies-md
STUDIES.md`` in a checkout), and then also rewrites the README.md beside PATH's copies of the
study's tables, if it has any (:mod:`coop.analysis.readme_tables`). The command lists every
file it wrote (:mod:`coop.analysis.written`).
A variant whose simulation fails (:class:`coop.errors.SimulationError`: a MuJoCo instability, or
an agent's non-finite torque when its loop diverged) is still a row: its metrics cover the rows
recorded up to the failure, with ``run_complete`` False.
The variants and each study's columns are in :mod:`coop.analysis.study_variants`.

The ``gains`` study is numeric (no simulation): see :mod:`coop.analysis.gains_study`.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import numpy as np
from tqdm import tqdm

from coop.analysis.gains_study import gains_study
from coop.analysis.readme_tables import update_readme

# The variants and the table columns of each study live in coop.analysis.study_variants.
from coop.analysis.study_variants import (
    COLUMNS,
    NUMERIC_STUDIES,
    ROBOT_COLUMNS,
    ROBUSTNESS,
    STUDIES,
    Variant,  # noqa: F401 (re-exported)
)
from coop.analysis.tables import markdown_table, write_table  # noqa: F401 (re-exported)
from coop.errors import ConfigError
from coop.launch.progress import RunsProgress


def run_variants(
    scenario,
    variants: list[Variant],
    out_dir: Path,
    jobs: int = 2,
    keep_truth: bool = False,
    progress: bool = True,
    scheduler: str | None = None,
    keep_rosbag: bool = False,
) -> list[dict]:
    """Run every variant as a Dask task (:mod:`coop.analysis.cluster`: ``jobs`` local worker
    processes, or the cluster at ``scheduler``), the runs done shown as
    :class:`coop.launch.progress.RunsProgress` shows them (a bar on a terminal, lines in a
    file); metrics in variant order. A run that could not be made at all is
    ``{"error": sentence}``. ``keep_rosbag``: each run's folder also gets its rosbag2 bag
    (``rosbag2/``, :mod:`coop.analysis.export`)."""
    from coop.analysis import cluster

    labels = [v.label for v in variants]
    if len(set(labels)) != len(labels):
        raise ConfigError("variants", labels, "give every variant of a study its own label")
    say = tqdm.write if progress else (lambda _: None)
    with cluster.study_client(min(jobs, len(variants)), scheduler, say=say) as client:
        # the bar starts once the cluster answers: a wrong address prints no empty bar
        with RunsProgress(len(variants), Path(out_dir).name, enabled=progress) as done:
            results = cluster.run_on(
                client,
                scenario,
                variants,
                out_dir,
                keep_truth,
                lambda r: done(r.get("label", "")),
                keep_rosbag,
            )
    return [
        results[v.label]["metrics"]
        if results[v.label]["metrics"] is not None
        else {"error": results[v.label]["error"]}
        for v in variants
    ]


def _cell(fmt: str, value) -> str:
    return "-" if value is None else fmt.format(value)  # None: e.g. an object never lost


def table_rows(
    scenario, variants: list[Variant], metrics: list[dict], robot_columns=ROBOT_COLUMNS, object_columns=()
) -> tuple[list[str], list[list[str]]]:
    """Header and rows: the parameter columns, per robot ``robot_columns``, then
    ``object_columns`` (top-level metrics.json keys), then object_held."""
    header = list(variants[0].params)
    for r in scenario.robot_names:
        header += [f"{r} {h}" for _, h, _ in robot_columns]
    header += [h for _, h, _ in object_columns] + ["object_held"]
    failed = any("error" in m for m in metrics)
    if failed:  # a run that could not be made names its error in a last column
        header.append("error")
    rows = []
    for v, m in zip(variants, metrics):
        row = [str(v.params[k]) for k in variants[0].params]
        if "error" in m:
            width = len(scenario.robot_names) * len(robot_columns) + len(object_columns) + 1
            rows.append(row + ["-"] * width + [m["error"].replace("|", "/")])
            continue
        for r in scenario.robot_names:
            row += [_cell(fmt, m["robots"][r][key]) for key, _, fmt in robot_columns]
        row += [_cell(fmt, m.get(key)) for key, _, fmt in object_columns]
        row.append(str(m["object_held"]))
        rows.append(row + ([""] if failed else []))
    return header, rows


def write_figure(
    study_dir: Path, scenario, variants: list[Variant], metrics: list[dict], robot_columns=ROBOT_COLUMNS
) -> None:
    """figure.png: one panel per robot column metric, one bar per variant and robot (log y)."""
    # Here, not at the top: the headless backend must be chosen before pyplot is imported.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = scenario.robot_names
    x = np.arange(len(variants))
    width = 0.8 / len(names)
    fig, axes = plt.subplots(
        len(robot_columns), 1, figsize=(max(8, 0.55 * len(variants) + 3), 11), sharex=True
    )
    for ax, (key, head, _) in zip(axes, robot_columns):
        for j, r in enumerate(names):
            vals = [
                np.nan if "error" in m or m["robots"][r][key] is None else m["robots"][r][key]
                for m in metrics
            ]
            ax.bar(x + (j - (len(names) - 1) / 2) * width, vals, width, label=r)
        ax.set_ylabel(head, fontsize=8)
        shown = [m["robots"][r][key] for m in metrics if "error" not in m for r in names]
        shown = [v for v in shown if v is not None and np.isfinite(v)]  # a stopped run has none
        if shown and all(v > 0 for v in shown):
            ax.set_yscale("log")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend()
    axes[-1].set_xticks(
        x,
        [" / ".join(str(p) for p in v.params.values()) for v in variants],
        rotation=60,
        ha="right",
        fontsize=7,
    )
    axes[-1].set_xlabel(" / ".join(variants[0].params), fontsize=8)
    fig.suptitle(f"study {study_dir.name} ({scenario.name} scenario)")
    fig.tight_layout()
    fig.savefig(study_dir / "figure.png", dpi=110)
    plt.close(fig)


#: The scenarios whose studies keep the study's bare name (``OUT/NAME/``, section NAME): the
#: CRS pair of the paper. A study of any other scenario is ``NAME-SCENARIO`` (for example
#: ``velocity-panda``), so that the same study of another arm pair sits beside it.
BARE_NAME_SCENARIOS = ("paper", "short")


def study_key(name: str, scenario_name: str) -> str:
    """The directory and STUDIES.md section of study ``name`` on scenario ``scenario_name``."""
    return name if scenario_name in BARE_NAME_SCENARIOS else f"{name}-{scenario_name}"


#: A study's section goes into this file of OUT unless --studies-md names another.
STUDIES_MD = "STUDIES.md"

#: The hand-written heading that closes STUDIES.md: new study sections go above it.
CONCLUSIONS = "## Conclusions"


def update_studies_md(path: Path, name: str, body: str) -> None:
    """Replace (or append) the section of study ``name`` in STUDIES.md, between its markers.

    A hand-written block between ``<!-- findings:NAME -->`` and ``<!-- /findings:NAME -->``
    inside the old section is kept, at the end of the new one."""
    start, end = f"<!-- study:{name} -->", f"<!-- /study:{name} -->"
    text = (
        path.read_text()
        if path.exists()
        else "# Studies\n\nMade by `coop study NAME` (coop/analysis/study.py).\n\n"
    )
    pattern = re.compile(re.escape(start) + r".*?" + re.escape(end) + r"\n?", re.S)
    old = pattern.search(text)
    kept = (
        re.search(
            rf"<!-- findings:{re.escape(name)} -->.*?<!-- /findings:{re.escape(name)} -->", old.group(0), re.S
        )
        if old
        else None
    )
    body = body.rstrip() + (f"\n\n{kept.group(0)}" if kept else "")
    section = f"{start}\n## {name}\n\n{body}\n{end}\n"
    if old:
        text = pattern.sub(lambda _: section, text)
    elif CONCLUSIONS in text:  # a new study goes before the hand-written conclusions
        i = text.index(CONCLUSIONS)
        text = text[:i] + section + "\n" + text[i:]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    path.write_text(text)


def run_study(
    name: str,
    scenario,
    out: Path,
    jobs: int = 2,
    command: str | None = None,
    variants: list[Variant] | None = None,
    keep_truth: bool = False,
    progress: bool = True,
    studies_md: Path | None = None,
    scheduler: str | None = None,
    keep_rosbag: bool = False,
) -> dict:
    """Run study ``name`` (or the given ``variants``) and write its files; returns a summary
    {"dir", "header", "rows", "metrics"}. STUDIES.md defaults to ``out/STUDIES.md``."""
    out = Path(out)
    study_dir = out / study_key(name, scenario.name)
    command = command or f"coop study {name} --scenario {scenario.name} --jobs {jobs} --out {out}"
    studies_md = Path(studies_md or out / STUDIES_MD)
    if name in NUMERIC_STUDIES and variants is None:
        md = gains_study(scenario, study_dir, _link(study_dir / "figure.png", studies_md))
        update_studies_md(studies_md, study_key(name, scenario.name), f"```bash\n{command}\n```\n\n{md}")
        return {"dir": study_dir, "markdown": md}
    if variants is None:
        if name not in STUDIES:
            raise ConfigError("study", name, f"give one of {sorted(STUDIES) + list(NUMERIC_STUDIES)}")
        variants = STUDIES[name](scenario)
    if not variants:
        raise ConfigError("variants", variants, "give a study at least one variant")
    if study_dir.exists():
        shutil.rmtree(study_dir / "runs", ignore_errors=True)
    metrics = run_variants(
        scenario,
        variants,
        study_dir,
        jobs=jobs,
        keep_truth=keep_truth,
        progress=progress,
        scheduler=scheduler,
        keep_rosbag=keep_rosbag,
    )
    return write_study_files(name, scenario, variants, metrics, out, command, studies_md)


def run_robustness(
    scenario,
    scenario_arg: str,
    out: Path,
    draws: int,
    seed: int,
    jobs: int = 2,
    command: str | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    studies_md: Path | None = None,
    keep_rosbag: bool = False,
) -> dict:
    """``coop study robustness`` (:mod:`coop.analysis.robustness`): N seeded draws, their
    summary in STUDIES.md; returns {"dir", "summary", "metrics", "variants"}."""
    from coop.analysis import robustness

    out = Path(out)
    key = study_key(ROBUSTNESS, scenario.name)
    study_dir = out / key
    command = command or f"coop study robustness --scenario {scenario_arg} --draws {draws} --seed {seed}"
    studies_md = Path(studies_md or out / STUDIES_MD)
    variants = robustness.robustness_variants(scenario, draws, seed)
    if study_dir.exists():
        shutil.rmtree(study_dir / "runs", ignore_errors=True)
    metrics = run_variants(
        scenario,
        variants,
        study_dir,
        jobs=jobs,
        progress=progress,
        scheduler=scheduler,
        keep_rosbag=keep_rosbag,
    )
    s, md = robustness.write_files(study_dir, scenario, scenario_arg, variants, metrics)
    body = (
        f"```bash\n{command}\n```\n\nScenario `{scenario.name}`, {draws} seeded draws in process "
        f"(lockstep) from its `[robustness]` intervals. Figure: "
        f"[{key}/figure.png]({_link(study_dir / 'figure.png', studies_md)}); every draw: "
        f"[{key}/table.csv]({_link(study_dir / 'table.csv', studies_md)}).\n\n{md}"
    )
    update_studies_md(studies_md, key, body)
    return {"dir": study_dir, "summary": s, "metrics": metrics, "variants": variants}


def write_study_files(
    name: str,
    scenario,
    variants: list[Variant],
    metrics: list[dict],
    out: Path,
    command: str,
    studies_md: Path,
) -> dict:
    """table.md, table.csv, figure.png and the STUDIES.md section of a study whose runs are
    done (``metrics`` in variant order, e.g. read back from OUT/NAME/runs/*/metrics.json)."""
    key = study_key(name, scenario.name)
    study_dir = Path(out) / key
    robot_columns, object_columns = COLUMNS.get(name, (ROBOT_COLUMNS, ()))
    header, rows = table_rows(scenario, variants, metrics, robot_columns, object_columns)
    md = write_table(study_dir, header, rows)
    write_figure(study_dir, scenario, variants, metrics, robot_columns)
    body = (
        f"```bash\n{command}\n```\n\nScenario `{scenario.name}`, {len(variants)} runs in process "
        f"(lockstep), metrics from each run's truth (coop/results/metrics.py). Figure: "
        f"[{key}/figure.png]({_link(study_dir / 'figure.png', studies_md)}).\n\n{md}"
    )
    update_studies_md(studies_md, key, body)
    update_readme(Path(studies_md).parent / "README.md", Path(out), key)  # its copies of this table, if any
    return {"dir": study_dir, "header": header, "rows": rows, "metrics": metrics}


def _link(target: Path, studies_md: Path) -> str:
    """``target``'s path relative to the folder of ``studies_md``, for a link in it."""
    return Path(os.path.relpath(Path(target).resolve(), Path(studies_md).resolve().parent)).as_posix()

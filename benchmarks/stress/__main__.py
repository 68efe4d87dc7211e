"""The stress harness: the suite, or a named part of it, under each condition a real host
brings; every test that fails in any of them (benchmarks/stress/README.md).

    .venv/bin/python -m benchmarks.stress                                  # the whole suite, every condition
    .venv/bin/python -m benchmarks.stress --conditions hogs,one-core tests/integration
    .venv/bin/python -m benchmarks.stress --repeat 3 tests/system/test_distributed.py -k delay

Everything after the harness's own flags goes to pytest (default: the whole suite). For each
condition (:mod:`benchmarks.stress.conditions`) and repeat, one pytest run; at the end a
table, condition x failed tests with pytest's short reason, printed and written to
``OUT/results.md``, and every run's figures in ``OUT/results.json`` (default OUT:
``runs/stress-<UTC time>/``). Exit status 1 if any test failed, else 0.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.stress.conditions import NAMES, REPO, terminated_as_interrupt
from benchmarks.stress.runner import run_pytest


def parse(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    p = argparse.ArgumentParser(prog="python -m benchmarks.stress", description=__doc__.split("\n\n")[0])
    p.add_argument("--conditions", default=",".join(NAMES), help=f"comma-separated, among {','.join(NAMES)}")
    p.add_argument(
        "--repeat", type=int, default=1, metavar="N", help="runs of pytest per condition (default 1)"
    )
    p.add_argument("--out", type=Path, default=None, help="results folder (default runs/stress-<UTC time>/)")
    p.add_argument(
        "--timeout-min",
        type=float,
        default=90.0,
        help="stop one pytest run after this long [min] (default 90)",
    )
    args, pytest_args = p.parse_known_args(argv)
    names = [c.strip() for c in args.conditions.split(",") if c.strip()]
    bad = [c for c in names if c not in NAMES]
    if bad or not names:
        p.error(f"--conditions {args.conditions!r}: use names among {','.join(NAMES)}")
    if args.repeat < 1:
        p.error(f"--repeat {args.repeat}: give 1 or more")
    args.conditions = names
    return args, pytest_args


def table(runs: list[dict]) -> str:
    """Markdown: one row per run (condition, its counts and wall time), then one row per
    failed test and condition, with pytest's short reason."""
    lines = [
        "| condition | run | passed | failed | errors | skipped | wall [s] | host load (1 min, median) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in runs:
        c = r["counts"]
        wall = f"{r['wall_s']}" + (" (timed out)" if r["timed_out"] else "")
        wall += " (stopped)" if r.get("interrupted") else ""
        counts = " | ".join(str(c.get(k, 0)) for k in ("passed", "failed", "error", "skipped"))
        lines.append(f"| {r['condition']} | {r['repeat']} | {counts} | {wall} | {r['load_1min']['median']} |")
    failures = [(r["condition"], r["repeat"], k, t["reason"]) for r in runs for k, t in r["failed"].items()]
    lines += ["", "| condition | run | failed test | pytest's short reason |", "|---|---|---|---|"]
    for cond, rep, nodeid, reason in failures:
        short = reason.replace("|", "\\|")[:240]
        lines.append(f"| {cond} | {rep} | `{nodeid}` | {short} |")
    if not failures:
        lines.append("| (every condition) | | none | |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    args, pytest_args = parse(sys.argv[1:] if argv is None else argv)
    out = args.out or REPO / "runs" / time.strftime("stress-%Y%m%dT%H%M%SZ", time.gmtime())
    out.mkdir(parents=True, exist_ok=True)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True)
    results = {
        "commit": commit.stdout.strip(),
        "pytest_args": pytest_args,
        "conditions": args.conditions,
        "repeat": args.repeat,
        "runs": [],
    }
    with terminated_as_interrupt():
        try:
            for name in args.conditions:
                for k in range(1, args.repeat + 1):
                    print(
                        f"[stress] {name} run {k}: pytest {' '.join(pytest_args) or '(whole suite)'}",
                        flush=True,
                    )
                    r = run_pytest(name, pytest_args, out / f"{name}-{k}", args.timeout_min * 60)
                    r["repeat"] = k
                    results["runs"].append(r)
                    print(f"[stress] {name} run {k}: {r['counts']} in {r['wall_s']} s", flush=True)
                    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
                    if r["interrupted"]:
                        raise KeyboardInterrupt
        except KeyboardInterrupt:
            print("[stress] stopped: the results so far are kept", file=sys.stderr)
    text = table(results["runs"])
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "results.md").write_text(text)
    print(text)
    print(f"[stress] results: {out / 'results.json'}, {out / 'results.md'}")
    return 1 if any(r["failed"] or r["timed_out"] for r in results["runs"]) else 0


if __name__ == "__main__":
    sys.exit(main())

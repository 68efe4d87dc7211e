"""Issue 31's done criterion for ``coop run``: a quick run exits 0 however the host is loaded.

    .venv/bin/python -m benchmarks.stress.short_runs --conditions hogs,beside-run --runs 20

Under each condition (:mod:`benchmarks.stress.conditions`), ``--runs`` times in a row:
``coop run --scenario short --duration 0.5 --no-dashboard`` (plus any arguments after
``--``). For each run its exit status, wall time, the summary's "object held" and, for a
failure, the end of its stderr; per condition how many exited 0. ``--json FILE`` writes it
all. Exit status 1 if any run did not exit 0.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from benchmarks.stress.conditions import NAMES, REPO, condition, loadavg, terminated_as_interrupt


def one_run(setup, extra: list[str]) -> dict:
    with tempfile.TemporaryDirectory(prefix="coop-stress-short-") as out:
        argv = [sys.executable, "-m", "coop.cli", "run", "--scenario", "short", "--duration", "0.5"]
        argv += ["--no-dashboard", "--no-progress", "--out", out, *extra]
        env = {**os.environ, **setup.env}
        t0 = time.monotonic()
        p = subprocess.run(setup.command(argv), cwd=REPO, env=env, capture_output=True, text=True)
        row = {"status": p.returncode, "wall_s": round(time.monotonic() - t0, 2)}
        held = [ln for ln in p.stdout.splitlines() if "object held" in ln]
        row["object_held_line"] = held[-1].strip() if held else None
        metrics = Path(out) / "metrics.json"
        if metrics.exists():
            row["object_held"] = json.loads(metrics.read_text()).get("object_held")
        if p.returncode != 0:
            row["error"] = p.stderr.strip()[-600:]
    return row


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks.stress.short_runs", description=__doc__.split("\n\n")[0]
    )
    p.add_argument(
        "--conditions", default="hogs,beside-run", help=f"comma-separated, among {','.join(NAMES)}"
    )
    p.add_argument("--runs", type=int, default=20, help="runs per condition (default 20)")
    p.add_argument("--json", type=Path, default=None, help="write every run's row here")
    args, extra = p.parse_known_args(sys.argv[1:] if argv is None else argv)
    extra = [a for a in extra if a != "--"]
    names = [c.strip() for c in args.conditions.split(",") if c.strip()]
    if not names or any(c not in NAMES for c in names):
        p.error(f"--conditions {args.conditions!r}: use names among {','.join(NAMES)}")
    results: dict = {"command": "coop run --scenario short --duration 0.5 --no-dashboard", "conditions": {}}
    failed = False
    with terminated_as_interrupt():
        for name in names:
            rows = []
            with condition(name) as setup:
                loads = [loadavg()]
                for k in range(args.runs):
                    rows.append(one_run(setup, extra))
                    loads.append(loadavg())
                    print(f"[short_runs] {name} {k + 1}/{args.runs}: {rows[-1]}", flush=True)
            ok = sum(r["status"] == 0 for r in rows)
            failed |= ok < len(rows)
            results["conditions"][name] = {
                "exited_0": f"{ok} of {len(rows)}",
                "statuses": dict(Counter(r["status"] for r in rows)),
                "object_held": dict(Counter(str(r.get("object_held")) for r in rows)),
                "wall_s_median": statistics.median(r["wall_s"] for r in rows),
                "host_load_1min_median": round(statistics.median(loads), 2),
                "runs": rows,
                "notes": setup.notes,
            }
            print(f"[short_runs] {name}: exited 0 in {ok} of {len(rows)}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")
    for name, r in results["conditions"].items():
        print(
            f"{name}: exited 0 in {r['exited_0']}, statuses {r['statuses']}, object held {r['object_held']}, "
            f"wall median {r['wall_s_median']} s, host load {r['host_load_1min_median']}"
        )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""A pytest plugin that writes one JSON line per test outcome to ``$STRESS_RECORD``: the
harness's view of a run (``-p benchmarks.stress.record``), crash-safe since each line is
written as the test ends.

Each line: {"nodeid", "when" (setup/call/teardown), "outcome" (passed/failed/skipped),
"duration_s", "reason"}: the reason is pytest's short one (the crash message's first line,
as in its "short test summary info"), for a failure or a skip.
"""

from __future__ import annotations

import json
import os


def _reason(report) -> str:
    longrepr = report.longrepr
    if longrepr is None:
        return ""
    if isinstance(longrepr, tuple):  # a skip: (file, line, message)
        return str(longrepr[2])
    crash = getattr(longrepr, "reprcrash", None)
    text = crash.message if crash is not None else str(longrepr).strip().splitlines()[-1]
    return text.strip().splitlines()[0] if text.strip() else ""


def pytest_runtest_logreport(report) -> None:
    path = os.environ.get("STRESS_RECORD")
    if not path or (report.when != "call" and report.outcome == "passed"):
        return
    line = {
        "nodeid": report.nodeid,
        "when": report.when,
        "outcome": report.outcome,
        "duration_s": round(report.duration, 3),
        "reason": _reason(report) if report.outcome != "passed" else "",
    }
    with open(path, "a") as f:
        f.write(json.dumps(line) + "\n")

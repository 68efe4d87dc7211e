"""Does Python's garbage collector run inside the control loop? A probe for every role.

    PYTHONPATH=benchmarks/gc_probe COOP_GC_PROBE=/tmp/gc .venv/bin/coop run --scenario short \
        --mode realtime --deadline 0.0009 --viewer none

Python imports ``sitecustomize`` at start-up from the path, so every process of the run (the
launcher, the plant, each agent, the dashboard) registers a ``gc.callbacks`` hook. At exit each
writes ``$COOP_GC_PROBE/gc_<pid>.json``: its command's role and every collection as (seconds
since the process started, generation, duration [µs]). A collection after the role's start-up
(the plant's first truth is about 1 s in) would be a pause inside the loop.
"""

import atexit
import gc
import json
import os
import sys
import time

_START = time.perf_counter()
_events: list[tuple[float, int, float]] = []
_began = [0.0]


def _hook(phase: str, info: dict) -> None:
    now = time.perf_counter()
    if phase == "start":
        _began[0] = now
    else:
        _events.append((round(now - _START, 4), info["generation"], round((now - _began[0]) * 1e6, 1)))


def _dump() -> None:
    folder = os.environ.get("COOP_GC_PROBE")
    if folder:
        os.makedirs(folder, exist_ok=True)
        role = next((a for a in sys.argv[1:3] if a in ("run", "plant", "agent", "dashboard")), sys.argv[0])
        with open(os.path.join(folder, f"gc_{os.getpid()}.json"), "w") as fh:
            json.dump({"role": role, "argv": sys.argv[:6], "collections": _events}, fh)


gc.callbacks.append(_hook)
atexit.register(_dump)

"""A dashboard that sees the plant's token go before it has read the end message takes the end
from its run directory when that is the plant's (dashboards/process.py): at load 40 the niced
dashboard of a `coop run` read the token's DELETE first and failed the run (2026-12-24).

No bus here: the method reads files only, so the object is made without a session
(``object.__new__``) and given the attributes ``__init__`` would set."""

from __future__ import annotations

import json
import os
import time

from coop.results import rundir
from coop.runtime.liveliness import RunMember
from dashboards.process import DashboardProcess


def _dashboard(out, since_s: float) -> DashboardProcess:
    dash = object.__new__(DashboardProcess)
    RunMember.__init__(dash, "run-01")
    dash._out, dash._since_s, dash.end_cpu_s = out, since_s, None
    return dash


def test_the_plants_metrics_of_this_run_are_its_end(tmp_path):
    (tmp_path / rundir.METRICS).write_text(json.dumps({"end_reason": "complete", "sim_time_s": 0.5}))
    dash = _dashboard(tmp_path, time.time() - 10)
    dash._ended_in_run_directory()
    assert dash.done.is_set() and dash.status == 0
    assert dash.message.startswith("run ended (complete) at t = 0.500 s")


def test_no_metrics_an_older_one_or_no_run_directory_leave_it_to_the_token(tmp_path):
    dash = _dashboard(tmp_path, 0.0)
    dash._ended_in_run_directory()  # no metrics.json
    (tmp_path / rundir.METRICS).write_text(json.dumps({"end_reason": "complete", "sim_time_s": 0.5}))
    os.utime(tmp_path / rundir.METRICS, (100.0, 100.0))
    old = _dashboard(tmp_path, 200.0)  # a previous run's file
    old._ended_in_run_directory()
    none = _dashboard(None, 0.0)
    none._ended_in_run_directory()
    assert not any(d.done.is_set() for d in (dash, old, none))

"""coop/results/outcome.py and the fault sentence: what a finished run's exit status says.

The metrics here are dicts with metrics.json's keys (a run's own are in
tests/integration/test_lost_object.py and tests/system/test_lost_object_zenoh.py, which lose a box).
"""

from __future__ import annotations

import pytest

from coop.results import rundir
from coop.results.faults import describe_fault, fault_record
from coop.results.outcome import EXIT_STATUSES, OBJECT_LOST, lost_sentence, object_lost, status_of


def _metrics(lost_s=None, **robots) -> dict:
    return {
        "object_lost_s": lost_s,
        "object_held": lost_s is None,
        "robots": {
            name: {"force_max_err_run_N": f, "track_max_run_mm": e} for name, (f, e) in robots.items()
        },
    }


def test_every_status_has_one_meaning_and_lost_is_its_own():
    assert OBJECT_LOST == 3 and set(EXIT_STATUSES) == {0, 1, 2, 3, 130, 141, 143}
    assert status_of(_metrics()) == 0 and not object_lost(_metrics())
    assert status_of(_metrics(2.8)) == OBJECT_LOST and object_lost(_metrics(2.8))


def test_a_run_stopped_before_the_hold_window_is_not_lost():
    """--duration 1 ends before the lift: object_held is False (no hold window), never lost."""
    m = _metrics()
    m["object_held"] = False
    assert status_of(m) == 0


def test_the_lost_sentence_says_when_and_the_largest_errors():
    m = _metrics(2.8000000000000003, a465=(0.558, 0.117), a255=(15.4, 0.121))
    line = lost_sentence(m, "runs/x")
    assert line == (
        "coop: the run completed but the object was lost at t = 2.800 s (a fingertip stopped "
        "pushing or the object sank to its stand); largest force error 15.400 N (a255), largest "
        "tracking error 0.121 mm (a255); run directory: runs/x (exit status 3)"
    )
    assert "\n" not in line
    m["robots"]["a255"]["force_max_err_run_N"] = None  # a run with no force figure at all
    m["robots"]["a465"]["force_max_err_run_N"] = None
    assert "no force error recorded" in lost_sentence(m, "d", "coop plant")


@pytest.mark.parametrize("rt, hint", [(0, True), (20, False)])
def test_a_lockstep_timeout_at_normal_scheduling_names_the_way_out(tmp_path, rt, hint):
    fault = fault_record("agent/a255", "timeout", 3.332, "no tau of a255 for step 3332 within 1 s", step=3332)
    rundir.write_metrics(tmp_path, {"mode": "lockstep", "plant_rt_priority": rt, "faults": [fault]})
    line = describe_fault(tmp_path)
    assert line is not None and line.startswith(
        "coop: error: the run stopped on a fault of agent/a255 (timeout)"
    )
    assert ("give --rt-priority 20 or a longer --timeout" in line) is hint

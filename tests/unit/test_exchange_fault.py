"""plant.exchange.ExchangeFault, the fault the plant stops on: its defaults (a lockstep
timeout, step 0, no role) and the wall time at which it was detected, given or now.

The mutation run of 2026-12-24 found its defaults unread by mutmut's selection (docs/mutation.md).
"""

from __future__ import annotations

import time

from coop.errors import CoopError
from plant.exchange import ExchangeFault


def test_the_defaults_are_a_lockstep_timeout_at_step_0_of_no_role_detected_now():
    before = time.time()
    fault = ExchangeFault("no reply")
    after = time.time()
    assert isinstance(fault, CoopError) and str(fault) == "no reply"
    assert (fault.role, fault.kind, fault.step, fault.waited_s) == ("", "timeout", 0, None)
    assert before <= fault.detected_unix_s <= after


def test_a_given_detection_time_is_kept():
    fault = ExchangeFault("gone", role="agent/a465", kind="agent_gone", step=12, detected_unix_s=1.5e9)
    assert (fault.role, fault.kind, fault.step, fault.detected_unix_s) == (
        "agent/a465",
        "agent_gone",
        12,
        1.5e9,
    )


def test_a_timeout_carries_how_long_the_plant_waited_into_its_record():
    from coop.results.faults import fault_record

    fault = ExchangeFault("no tau", role="agent/a465", step=7, waited_s=0.503)
    assert fault.waited_s == 0.503
    record = fault_record(fault.role, fault.kind, 0.007, str(fault), step=7, waited_s=fault.waited_s)
    assert record["waited_s"] == 0.503 and type(record["waited_s"]) is float
    assert "waited_s" not in fault_record("agent/a465", "agent_gone", 0.007, "gone", step=7)

"""plant.zenoh_exchange.ZenohExchange.close() in lockstep, on a real local Zenoh session: it
stops the watchdog thread and waits for it, so that no daemon thread is left inside a Zenoh
call when the plant's interpreter ends (a thread killed in Zenoh's Rust frames aborts the
process: the agent's start-up timer did, 1 in 5 under three CPU hogs; BENCHMARKS.md,
2026-12-24)."""

from __future__ import annotations

import threading

from bus_schema import keys
from coop.runtime.session import free_port, local_endpoint, make_config, open_session
from coop.scenario import load_scenario
from coop.scenarios import bundled
from plant.zenoh_exchange import ZenohExchange

SHORT = load_scenario(bundled("short"))


def _watchdogs() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "exchange-watchdog"]


def test_close_ends_the_lockstep_watchdog_before_it_returns():
    before = _watchdogs()
    with open_session(make_config(listen=[local_endpoint(free_port())])) as session:
        run = keys.new_run_id()
        ex = ZenohExchange(session, run, SHORT, dict.fromkeys(SHORT.robot_names, 3), mode="lockstep")
        (started,) = [t for t in _watchdogs() if t not in before]
        assert started.is_alive() and started.daemon
        ex.close()
        assert not started.is_alive()  # joined, not merely told to stop (it sleeps 50 ms a turn)


def test_real_time_has_no_watchdog_and_closes_at_once():
    before = _watchdogs()
    with open_session(make_config(listen=[local_endpoint(free_port())])) as session:
        ex = ZenohExchange(
            session, keys.new_run_id(), SHORT, dict.fromkeys(SHORT.robot_names, 3), mode="realtime"
        )
        assert [t for t in _watchdogs() if t not in before] == []
        ex.close()

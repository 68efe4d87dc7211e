"""The plant's end-of-run question to an agent (coop/runtime/queries.py) asked again while
the agent lives: a stalled agent answers late, a dead one never.

``FakeSession`` stands in for a Zenoh session's ``get``: it returns no reply to its first
``silent`` queries (an agent its host has stopped), then the agent's encoded RejectsReply.
The real queryable is exercised end to end by tests/system/test_stalls.py.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from bus_schema import RejectsReply, keys
from coop.runtime import queries

REPLY = RejectsReply({}, 1.25, 500)


class FakeSession:
    def __init__(self, silent: int):
        self.silent, self.asked = silent, []

    def get(self, key: str, timeout: float):
        self.asked.append((key, timeout))
        if len(self.asked) <= self.silent:
            return []
        return [SimpleNamespace(ok=SimpleNamespace(payload=SimpleNamespace(to_bytes=REPLY.encode)))]


def test_an_alive_agent_that_answers_late_is_asked_until_it_does():
    session = FakeSession(silent=3)
    reply = queries.query_rejects(session, "r1", "a255", alive=lambda: True)
    assert reply == REPLY
    assert session.asked == [(keys.rejects("r1", "a255"), queries.REJECTS_QUERY_TIMEOUT_S)] * 4


def test_an_agent_whose_token_is_gone_is_asked_once():
    session = FakeSession(silent=3)
    assert queries.query_rejects(session, "r1", "a255", alive=lambda: False) is None
    assert len(session.asked) == 1


def test_without_alive_one_query():
    session = FakeSession(silent=1)
    assert queries.query_rejects(session, "r1", "a255") is None
    assert len(session.asked) == 1


def test_an_agent_alive_but_silent_is_given_up_at_the_guard(monkeypatch: pytest.MonkeyPatch):
    clock = iter(range(100))  # one second a reading: 0 sets the guard, the 5th query reads 5
    monkeypatch.setattr(queries.time, "monotonic", lambda: float(next(clock)))
    session = FakeSession(silent=1000)
    assert queries.query_rejects(session, "r1", "a255", alive=lambda: True) is None
    assert queries.REJECTS_QUERY_GUARD_S == 5.0
    assert len(session.asked) == 5

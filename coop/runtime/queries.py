"""The plant's two questions to each agent, over Zenoh queries: its pid and its rejections.

An agent declares both queryables before its liveliness token (Zenoh keeps a session's
declarations in order on one link), so once the plant sees the token it can ask:

- ``keys.pid(run, robot)`` -> :class:`bus_schema.PidReply`, for metrics.json's "pid";
- ``keys.rejects(run, robot)`` -> :class:`bus_schema.RejectsReply`, the payloads the agent
  rejected per kind and the CPU of its loop, asked once after the loop and before the
  EndMsg, for ``metrics.json["robots"][R]["agent_bus_rejects"]`` and
  ``metrics.json["cpu_us_per_step"][R]``.

Like every payload from the bus a reply is untrusted: a bad or missing one gives pid -1 or
counts None (e.g. for an agent that was killed), never a crash.
"""

from __future__ import annotations

import time

from bus_schema import BusSchemaError, PidReply, RejectsReply, keys

#: How long the plant waits for a pid reply [s].
PID_QUERY_TIMEOUT_S = 2.0
#: How long one query for an agent's rejection counts waits [s].
REJECTS_QUERY_TIMEOUT_S = 0.5
#: How long the plant keeps asking an agent whose token is still alive [s]: a real-time agent
#: stopped by its host for 100 ms beside another SCHED_FIFO run answered after more than one
#: 0.5 s query (2026-12-24, 373fd74); a frozen agent costs the plant's exit this long.
REJECTS_QUERY_GUARD_S = 5.0


def serve_pid(session, run: str, robot: str, pid: int):
    """Declare the queryable that answers with ``pid``; keep the returned object alive."""
    payload = PidReply(pid).encode()
    key = keys.pid(run, robot)
    return session.declare_queryable(key, lambda query: query.reply(key, payload))


def serve_rejects(session, run: str, robot: str, counter, loop_cpu=None):
    """Declare the queryable answering ``counter.as_dict()`` and ``loop_cpu()`` (a callable
    giving (CPU seconds, steps) of the agent's loop so far, or (None, None)); keep the
    returned object alive."""
    key = keys.rejects(run, robot)

    def reply(query) -> None:
        cpu_s, steps = loop_cpu() if loop_cpu is not None else (None, None)
        query.reply(key, RejectsReply(counter.as_dict(), cpu_s, steps).encode())

    return session.declare_queryable(key, reply)


def _ask(session, key: str, reply_type, timeout_s: float):
    """The first valid reply to a query on ``key``, decoded; None if none came in time."""
    for reply in session.get(key, timeout=timeout_s):
        if reply.ok is not None:
            try:
                return reply_type.decode(reply.ok.payload.to_bytes(), key=key)
            except BusSchemaError:
                continue  # untrusted: a bad reply is no reply
    return None


def query_pid(session, run: str, robot: str) -> int:
    """Ask the agent of ``robot`` for its pid; -1 if it does not answer in time."""
    reply = _ask(session, keys.pid(run, robot), PidReply, PID_QUERY_TIMEOUT_S)
    return -1 if reply is None else reply.pid


def query_rejects(session, run: str, robot: str, alive=None) -> RejectsReply | None:
    """Ask the agent of ``robot`` for its end-of-run counts; None if it does not answer.

    With ``alive`` (a callable: is the agent's token still there?) the query is asked again
    while the agent lives, for at most REJECTS_QUERY_GUARD_S: a slow answer is the host's, a
    missing one the agent's. Without it, one query.
    """
    key = keys.rejects(run, robot)
    give_up_at = time.monotonic() + REJECTS_QUERY_GUARD_S
    while True:
        reply = _ask(session, key, RejectsReply, REJECTS_QUERY_TIMEOUT_S)
        if reply is not None or alive is None or not alive() or time.monotonic() >= give_up_at:
            return reply

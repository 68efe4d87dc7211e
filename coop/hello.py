"""Who is who: an agent tells the plant its process id, for metrics.json.

An agent declares a queryable on ``coop/<run>/<robot>/pid`` before its liveliness token,
so once the plant sees the token it can ask (Zenoh keeps a session's declarations in
order on one link). The reply is msgpack ``{"v": 1, "pid": <int>}``; like every payload
from the bus it is untrusted, and a bad reply gives pid -1 instead of a crash.

The key is :func:`bus_schema.keys.pid`.
"""

from __future__ import annotations

import msgpack

from bus_schema import SCHEMA_VERSION, keys

#: How long the plant waits for a pid reply [s].
PID_QUERY_TIMEOUT_S = 2.0


def encode_pid(pid: int) -> bytes:
    return msgpack.packb({"v": SCHEMA_VERSION, "pid": int(pid)})


def decode_pid(payload: bytes) -> int:
    """The pid in a reply, or -1 if the reply is not a valid one."""
    try:
        m = msgpack.unpackb(payload, raw=False, max_str_len=64, max_bin_len=64,
                            max_array_len=8, max_map_len=8)
    except Exception:  # untrusted bytes: any unpack failure is just "no pid"
        return -1
    if type(m) is not dict or m.get("v") != SCHEMA_VERSION:
        return -1
    pid = m.get("pid")
    return pid if type(pid) is int and pid > 0 else -1


def serve_pid(session, run: str, robot: str, pid: int):
    """Declare the queryable that answers with ``pid``; keep the returned object alive."""
    payload = encode_pid(pid)
    key = keys.pid(run, robot)
    return session.declare_queryable(key, lambda query: query.reply(key, payload))


def query_pid(session, run: str, robot: str) -> int:
    """Ask the agent of ``robot`` for its pid; -1 if it does not answer in time."""
    for reply in session.get(keys.pid(run, robot), timeout=PID_QUERY_TIMEOUT_S):
        if reply.ok is not None:
            pid = decode_pid(reply.ok.payload.to_bytes())
            if pid > 0:
                return pid
    return -1

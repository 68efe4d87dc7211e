"""Fault records for metrics.json, and the agents' rejection counts fetched over the bus.

``metrics.json["faults"]`` is a list of dicts, one per fault the plant met::

    {"role": "agent/a465", "kind": "agent_gone", "time_s": 2.345, "step": 2345,
     "detected_unix_s": 1767225600.123, "detail": "the agent of a465 went away at step 2345"}

``kind`` is one of :data:`FAULT_KINDS`; ``time_s`` is the simulation time [s] of the step at
which the plant detected it, ``detected_unix_s`` the wall time (time.time()) [s].

Rejections: the plant counts its own in ``metrics.json["bus_rejects"]``. Each agent counts
the payloads it rejected (its state key and the end key) and answers a query on
``coop/<run>/<robot>/rejects`` (:func:`rejects_key`) with msgpack
``{"v": 1, "rejects": {kind: count}}``. The plant asks each agent once, after its loop and
before it publishes the EndMsg, and writes the answers into
``metrics.json["robots"][R]["agent_bus_rejects"]`` (None if that agent did not answer, e.g.
because it was killed). Like every payload from the bus, a reply is untrusted: only known
kinds with non-negative int counts are kept. The dashboard's counts are printed by the
dashboard at exit only.
"""

from __future__ import annotations

import msgpack

from bus_schema import REJECT_KINDS, SCHEMA_VERSION, keys

#: Kinds of faults the plant records.
FAULT_KINDS = ("agent_gone", "timeout", "deadline", "simulation", "error")
#: How long the plant waits for an agent's rejection counts [s].
REJECTS_QUERY_TIMEOUT_S = 0.5


def fault_record(role: str, kind: str, time_s: float, detail: str, step: int | None = None,
                 detected_unix_s: float | None = None) -> dict:
    """One entry of metrics.json's "faults" (see the module docstring)."""
    if kind not in FAULT_KINDS:
        raise ValueError(f"fault kind {kind!r} is not one of {FAULT_KINDS}")
    out = {"role": role, "kind": kind, "time_s": float(time_s), "detail": detail}
    if step is not None:
        out["step"] = int(step)
    if detected_unix_s is not None:
        out["detected_unix_s"] = float(detected_unix_s)
    return out


def rejects_key(run: str, robot: str) -> str:
    """Queryable of the agent of ``robot`` answering its rejection counts."""
    return keys.pid(run, robot).rsplit("/", 1)[0] + "/rejects"


def encode_rejects(counts: dict[str, int]) -> bytes:
    return msgpack.packb({"v": SCHEMA_VERSION, "rejects": {k: int(v) for k, v in counts.items()}})


def decode_rejects(payload: bytes) -> dict[str, int] | None:
    """The counts in a reply, or None if the reply is not a valid one."""
    try:
        m = msgpack.unpackb(payload, raw=False, max_str_len=64, max_bin_len=0,
                            max_array_len=0, max_map_len=len(REJECT_KINDS) + 4)
    except Exception:  # untrusted bytes
        return None
    if type(m) is not dict or m.get("v") != SCHEMA_VERSION or type(m.get("rejects")) is not dict:
        return None
    counts = dict.fromkeys(REJECT_KINDS, 0)
    for kind, count in m["rejects"].items():
        if kind not in counts or type(count) is not int or count < 0:
            return None
        counts[kind] = count
    return counts


def serve_rejects(session, run: str, robot: str, counter):
    """Declare the queryable answering ``counter.as_dict()``; keep the returned object alive."""
    key = rejects_key(run, robot)
    return session.declare_queryable(
        key, lambda query: query.reply(key, encode_rejects(counter.as_dict())))


def query_rejects(session, run: str, robot: str) -> dict[str, int] | None:
    """Ask the agent of ``robot`` for its rejection counts; None if it does not answer."""
    for reply in session.get(rejects_key(run, robot), timeout=REJECTS_QUERY_TIMEOUT_S):
        if reply.ok is not None:
            counts = decode_rejects(reply.ok.payload.to_bytes())
            if counts is not None:
                return counts
    return None


def describe_fault(out) -> str | None:
    """The launcher's one sentence for a run that stopped on a fault, from its metrics.json;
    None if the run directory holds no recorded fault."""
    from coop import rundir

    try:
        metrics = rundir.read_metrics(out)
        fault = metrics["faults"][0]
        role, kind, t, detail = fault["role"], fault["kind"], fault["time_s"], fault["detail"]
    except Exception:  # no metrics yet, or an older format: the caller says it plainly
        return None
    stop = metrics.get("safe_stop")
    braked = (f"; every arm was braked for {stop['hold_s']:g} s (object moved "
              f"{stop['object_displacement_mm']:.1f} mm)" if isinstance(stop, dict) else "")
    return (f"coop: error: the run stopped on a fault of {role} ({kind}) at t = {t:.3f} s: "
            f"{detail}{braked}; run directory kept: {out}")

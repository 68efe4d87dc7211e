"""Fault records for metrics.json, and the launcher's sentence about a fault.

``metrics.json["faults"]`` is a list of dicts, one per fault the plant met::

    {"role": "agent/a465", "kind": "agent_gone", "time_s": 2.345, "step": 2345,
     "detected_unix_s": 1767225600.123, "detail": "the agent of a465 went away at step 2345"}

``kind`` is one of :data:`FAULT_KINDS`; ``time_s`` is the simulation time [s] of the step at
which the plant detected it, ``detected_unix_s`` the wall time (time.time()) [s]. A lockstep
"timeout" also has ``waited_s``: how long the plant waited for the missing reply, from the
publication of the step's state to the detection [s] (at least ``--timeout``).

Rejections: the plant counts its own in ``metrics.json["bus_rejects"]``; each agent counts
the payloads it rejected (its state key and the end key), and the plant asks for them over
the bus (:mod:`coop.runtime.queries`) into ``metrics.json["robots"][R]["agent_bus_rejects"]``.
The dashboard's counts are printed by the dashboard at exit only.
"""

from __future__ import annotations

from coop.results import rundir

#: Kinds of faults the plant records.
FAULT_KINDS = ("agent_gone", "timeout", "deadline", "simulation", "error")


def fault_record(
    role: str,
    kind: str,
    time_s: float,
    detail: str,
    step: int | None = None,
    detected_unix_s: float | None = None,
    waited_s: float | None = None,
) -> dict:
    """One entry of metrics.json's "faults" (see the module docstring)."""
    if kind not in FAULT_KINDS:
        raise ValueError(f"fault kind {kind!r} is not one of {FAULT_KINDS}")
    out = {"role": role, "kind": kind, "time_s": float(time_s), "detail": detail}
    if step is not None:
        out["step"] = int(step)
    if detected_unix_s is not None:
        out["detected_unix_s"] = float(detected_unix_s)
    if waited_s is not None:
        out["waited_s"] = float(waited_s)
    return out


def describe_fault(out) -> str | None:
    """The launcher's one sentence for a run that stopped on a fault, from its metrics.json;
    None if the run directory holds no recorded fault."""
    try:
        metrics = rundir.read_metrics(out)
        fault = metrics["faults"][0]
        role, kind, t, detail = fault["role"], fault["kind"], fault["time_s"], fault["detail"]
    except Exception:  # no metrics yet, or an older format: the caller says it plainly
        return None
    stop = metrics.get("safe_stop")
    braked = (
        f"; every arm was braked for {stop['hold_s']:g} s (object moved "
        f"{stop['object_displacement_mm']:.1f} mm)"
        if isinstance(stop, dict)
        else ""
    )
    # Lockstep leaves the host's scheduler alone by default (coop.runtime.rt_priority); on a
    # host whose cores are taken, a normal process can then wait longer than --timeout.
    starved = (
        "; on a busy host a lockstep run at normal scheduling can wait that long: give "
        "--rt-priority 20 or a longer --timeout"
        if kind == "timeout" and metrics.get("mode") == "lockstep" and metrics.get("plant_rt_priority") == 0
        else ""
    )
    return (
        f"coop: error: the run stopped on a fault of {role} ({kind}) at t = {t:.3f} s: "
        f"{detail}{braked}{starved}; run directory kept: {out}"
    )

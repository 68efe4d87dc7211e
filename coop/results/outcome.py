"""What a finished run's exit status says, and the sentence for a run that lost the object.

``coop run`` (either transport) and ``coop plant`` end with one of :data:`EXIT_STATUSES`, so
that a script, a CI job or a sweep can tell a run that held the object from one that lost it
without reading metrics.json:

====  =========================================================================================
0     the run completed and the object was held (or the run stopped, by ``--duration``, before
      the hold window [lift_end_s, put_down_start_s] began)
1     a fault stopped the run (:mod:`coop.results.faults`: an agent went away, a reply timed
      out, deadlines were missed, the physics failed); the run directory keeps the rows so far
2     bad input (a flag, a scenario value, a bus endpoint or config): one sentence naming it;
      ``coop run`` checks every flag before it starts anything, and leaves no run directory
3     the run completed but the object was lost (:data:`OBJECT_LOST`): metrics.json's
      "object_lost_s" is set
130   interrupted (Ctrl-C, SIGINT); 143: terminated (SIGTERM); 141: stdout closed (a pipe)
====  =========================================================================================

"Lost" is metrics.json's "object_lost_s" (:func:`coop.results.metrics.loss_metrics`): the first
instant of the hold window at which a fingertip stops pushing or the object is back within
OFF_STAND_M of its stand. A study runs each variant in process and never looks at a status:
a lost object is one of its rows.
"""

from __future__ import annotations

from pathlib import Path

#: Exit status of a run that completed but lost the object (no other outcome uses 3).
OBJECT_LOST = 3

#: Every exit status of ``coop run`` and ``coop plant``, and what it means (the README's table).
EXIT_STATUSES = {
    0: "the run completed and the object was held",
    1: "a fault stopped the run (the run directory keeps what was recorded)",
    2: "bad input: one sentence names the flag or value; no run directory is left",
    OBJECT_LOST: "the run completed but the object was lost (metrics.json's object_lost_s)",
    130: "interrupted (Ctrl-C)",
    141: "stdout was closed (a pipe's reader went away)",
    143: "terminated (SIGTERM)",
}


def object_lost(metrics: dict) -> bool:
    """Whether the run lost the object: metrics.json's "object_lost_s" is set."""
    return metrics.get("object_lost_s") is not None


def status_of(metrics: dict) -> int:
    """The exit status of a run that completed without a fault: 0, or :data:`OBJECT_LOST`."""
    return OBJECT_LOST if object_lost(metrics) else 0


def _largest(metrics: dict, key: str) -> tuple[float, str] | None:
    """The largest per-robot figure ``key`` and its robot; None if no robot has one."""
    values = [(r[key], name) for name, r in metrics.get("robots", {}).items() if r.get(key) is not None]
    return max(values) if values else None


def lost_sentence(metrics: dict, out: Path | str, who: str = "coop") -> str:
    """One sentence for a completed run that lost the object: when, and the largest force
    and tracking errors (over the whole run: "force_max_err_run_N", "track_max_run_mm");
    ``who`` begins it ("coop", "coop plant")."""
    force = _largest(metrics, "force_max_err_run_N")
    track = _largest(metrics, "track_max_run_mm")
    errors = [
        f"largest force error {force[0]:.3f} N ({force[1]})" if force else "no force error recorded",
        f"largest tracking error {track[0]:.3f} mm ({track[1]})" if track else "no tracking error recorded",
    ]
    return (
        f"{who}: the run completed but the object was lost at t = {metrics['object_lost_s']:.3f} s "
        f"(a fingertip stopped pushing or the object sank to its stand); {', '.join(errors)}; "
        f"run directory: {out} (exit status {OBJECT_LOST})"
    )

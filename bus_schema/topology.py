"""Who says and hears what on the bus: one table, role by role.

===========  ==============================  ====================  =====================
role         publishes                       subscribes to         also
===========  ==============================  ====================  =====================
plant        every robot's ``q``, ``truth``,  every robot's ``tau``  queries every robot's
             ``end``                                                ``pid``, ``rejects`` and
                                                                    ``digest``, and the run's
                                                                    ``digest``; watches
                                                                    every token
agent <R>    ``<R>/tau``, ``<R>/diag``        ``<R>/q``, ``end``     serves ``<R>/pid``,
                                                                    ``<R>/rejects`` and
                                                                    ``<R>/digest``; watches
                                                                    the plant's token
dashboard    nothing                          ``truth``, every       serves the run's
                                              robot's ``diag``,      ``digest``; watches the
                                              ``end``                plant's token
===========  ==============================  ====================  =====================

Each role also holds its own liveliness token (``alive/plant``, ``alive/agent/<R>``,
``alive/dashboard``). An agent's only per-robot keys are its own robot's: the table says
``OWN``, the plant and the dashboard say ``EACH``. The processes declare their subscriptions
and publishers from :func:`role_keys`, and the access-control rules
(:mod:`coop.runtime.access`) are written from the same table, so the two cannot disagree.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

from . import keys

#: The verbs of the table, in the order they are written.
VERBS = ("publishes", "subscribes", "serves", "queries", "watches", "holds")
#: Scopes of an entry: one key per robot of the scenario, the agent's own robot's, or run-wide.
EACH, OWN, RUN = "each", "own", "run"
#: Roles of the table (an agent is one role, whatever its robot).
PLANT, AGENT, DASHBOARD = keys.PLANT_ROLE, "agent", keys.DASHBOARD_ROLE
#: Liveliness entries: whose token (``ANY``: every token of the run).
ANY = "*"


class Link(NamedTuple):
    """One entry: a kind of key (:mod:`bus_schema.keys`'s kinds) and its scope.

    For ``alive`` entries, ``scope`` names whose token: ``PLANT``, ``DASHBOARD``, ``OWN``
    (the agent's own) or ``ANY``.
    """

    kind: str
    scope: str = RUN


TOPOLOGY: dict[str, dict[str, tuple[Link, ...]]] = {
    PLANT: {
        "publishes": (Link(keys.STATE, EACH), Link(keys.TRUTH), Link(keys.END)),
        "subscribes": (Link(keys.TORQUE, EACH),),
        "queries": (
            Link(keys.PID, EACH),
            Link(keys.REJECTS, EACH),
            Link(keys.DIGEST, EACH),
            Link(keys.RUN_DIGEST),
        ),
        "watches": (Link(keys.ALIVE, ANY),),
        "holds": (Link(keys.ALIVE, PLANT),),
    },
    AGENT: {
        "publishes": (Link(keys.TORQUE, OWN), Link(keys.DIAG, OWN)),
        "subscribes": (Link(keys.STATE, OWN), Link(keys.END)),
        "serves": (Link(keys.PID, OWN), Link(keys.REJECTS, OWN), Link(keys.DIGEST, OWN)),
        "watches": (Link(keys.ALIVE, PLANT),),
        "holds": (Link(keys.ALIVE, OWN),),
    },
    DASHBOARD: {
        "subscribes": (Link(keys.TRUTH), Link(keys.DIAG, EACH), Link(keys.END)),
        "serves": (Link(keys.RUN_DIGEST),),
        "watches": (Link(keys.ALIVE, PLANT),),
        "holds": (Link(keys.ALIVE, DASHBOARD),),
    },
}

_ROBOT_KEYS = {
    keys.STATE: keys.state,
    keys.TORQUE: keys.torque,
    keys.DIAG: keys.diag,
    keys.PID: keys.pid,
    keys.REJECTS: keys.rejects,
    keys.DIGEST: keys.digest,
}
_RUN_KEYS = {keys.TRUTH: keys.truth, keys.END: keys.end, keys.RUN_DIGEST: keys.run_digest}


@dataclass(frozen=True)
class RoleKeys:
    """The keys of one role of one run: verb -> kind -> robot (None: run-wide) -> key."""

    role: str
    by_verb: dict[str, dict[str, dict[str | None, str]]] = field(default_factory=dict)

    def __getattr__(self, verb: str) -> dict[str, dict[str | None, str]]:
        if verb not in VERBS:
            raise AttributeError(verb)
        return self.by_verb.get(verb, {})

    def keys_of(self, verb: str) -> list[str]:
        """Every key of ``verb``, in the table's order."""
        return [k for by_robot in self.by_verb.get(verb, {}).values() for k in by_robot.values()]


def _resolve(run: str, link: Link, robots: tuple[str, ...], robot: str | None) -> dict[str | None, str]:
    if link.kind == keys.ALIVE:
        if link.scope == ANY:
            return {None: keys.alive_all(run)}
        if link.scope == OWN:
            return {robot: keys.alive(run, keys.agent_role(robot or ""))}
        return {None: keys.alive(run, link.scope)}
    if link.scope == RUN:
        return {None: _RUN_KEYS[link.kind](run)}
    names = robots if link.scope == EACH else (robot or "",)
    return {r: _ROBOT_KEYS[link.kind](run, r) for r in names}


def role_keys(run: str, role: str, robots=(), robot: str | None = None) -> RoleKeys:
    """The keys that ``role`` declares in ``run``, from :data:`TOPOLOGY`.

    Args:
        run: run id, or :data:`bus_schema.keys.ANY_RUN` for key expressions of every run.
        role: ``PLANT``, ``AGENT`` or ``DASHBOARD``.
        robots: every robot of the scenario (the ``EACH`` entries).
        robot: the agent's own robot (the ``OWN`` entries); None for the other roles.
    """
    robots = tuple(robots)
    table = {
        verb: {link.kind: _resolve(run, link, robots, robot) for link in links}
        for verb, links in TOPOLOGY[role].items()
    }
    return RoleKeys(role, table)


#: How each kind of key is written in the diagram (under ``coop/<run>/``).
_PATTERNS = {
    keys.STATE: "R/q",
    keys.TORQUE: "R/tau",
    keys.DIAG: "R/diag",
    keys.TRUTH: "truth",
    keys.END: "end",
    keys.PID: "R/pid",
    keys.REJECTS: "R/rejects",
    keys.DIGEST: "R/digest",
    keys.RUN_DIGEST: "digest",
}
#: The verbs that carry data from a role to another: (sender's verb, receiver's verb, arrow).
_FLOWS = (("publishes", "subscribes", "-->"), ("serves", "queries", "-.->"))


def diagram() -> str:
    """The processes and the keys between them, as a Mermaid flowchart drawn from
    :data:`TOPOLOGY` (the README shows it; a test checks that the two agree)."""
    names = {PLANT: "plant", AGENT: "agent R (one per robot)", DASHBOARD: "dashboard"}
    lines = ["flowchart LR", *(f'    {role}["{label}"]' for role, label in names.items())]
    for send, receive, arrow in _FLOWS:
        for src, verbs in TOPOLOGY.items():
            for link in verbs.get(send, ()):
                for dst, other in TOPOLOGY.items():
                    if any(o.kind == link.kind for o in other.get(receive, ())):
                        note = " (query)" if send == "serves" else ""
                        lines.append(f'    {src} {arrow}|"{_PATTERNS[link.kind]}{note}"| {dst}')
    tokens = {PLANT: "alive/plant", AGENT: "alive/agent/R", DASHBOARD: "alive/dashboard"}
    for watcher, verbs in TOPOLOGY.items():
        for link in verbs.get("watches", ()):
            for holder in TOPOLOGY if link.scope == ANY else (link.scope,):
                if holder != watcher:
                    lines.append(f'    {holder} -.-o|"{tokens[holder]} (token)"| {watcher}')
    return "\n".join(lines) + "\n"

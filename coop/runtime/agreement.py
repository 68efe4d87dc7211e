"""Every role runs what the plant runs, or the run does not start: the plant's start-up check.

What a role runs is its fields (:func:`coop.scenario.digest.role_fields`: the coop-control
version, the resolved scenario's values it uses, the model files it loads, by content),
carried by a :class:`bus_schema.DigestMsg` on the role's digest key:

1. each agent serves ``keys.digest(run, R)`` and each dashboard ``keys.run_digest(run)``
   (:func:`serve`), declared before its liveliness token, so that once the plant sees the
   token it can ask (Zenoh keeps one session's declarations in order, as for the pid);
2. once every agent is alive, the plant queries each agent's key (:func:`ask`) with its own
   fields for that robot as the query's payload. The agent compares them with its own,
   answers with its own, and if they differ it stops (exit 2) with one sentence naming the
   first field that differs and both values. The plant compares the answer too (it trusts
   no verdict but its own): a difference, or no valid answer within
   :data:`QUERY_TIMEOUT_S` (a role too old to serve the key), refuses the run. The plant
   then publishes an EndMsg "refused" whose detail is its sentence, every other role exits 2
   with it, and the plant exits 2 without starting its loop and without a run directory;
3. the same for the dashboard, before the loop if it is already there (``--await-dashboard``);
   one that joins during the run is checked when its token appears, and a difference stops
   that dashboard, not the run (a dashboard only watches).

With ``--access-control`` only the plant may ask, and an agent may answer only on its own
robot's key (:mod:`coop.runtime.access`, from :data:`bus_schema.topology.TOPOLOGY`).
"""

from __future__ import annotations

from collections.abc import Callable

from bus_schema import BusSchemaError, DigestMsg, keys
from coop.scenario.digest import role_fields
from coop.scenario.spec import Scenario

#: How long the plant waits for a role's answer to its check [s] (a round trip: ~1 ms).
QUERY_TIMEOUT_S = 2.0
#: Longest value shown in a sentence [characters].
SHOWN_CHARS = 80
#: The fix every refusal ends with.
FIX = (
    "give every role the same scenario file and scenario flags (--set, --velocity, ...) "
    "and every host the same coop-control version"
)


def agent_check(scenario: Scenario, robot: str) -> DigestMsg:
    """What the agent of ``robot`` runs, by ``scenario``: its own part (and l) only."""
    return DigestMsg(scenario.name, role_fields(scenario, (robot,)))


def dashboard_check(scenario: Scenario) -> DigestMsg:
    """What a dashboard runs, by ``scenario``: every robot."""
    return DigestMsg(scenario.name, role_fields(scenario))


def describe(field: str) -> str:
    """A field as a sentence names it: ``robot a465's gains.K_R``, ``model file a255.xml``."""
    if field == "version":
        return "the coop-control version"
    head, _, rest = field.partition(".")
    if head == "models" and rest:
        return f"model file {rest}.xml (its SHA-256)"
    if head == "robots" and rest:
        robot, _, key = rest.partition(".")
        return f"robot {robot}'s {key}" if key else f"robot {robot}'s table"
    if field == "robots":
        return "the robots (names, in order)"
    return field


def _shown(text: str | None) -> str:
    if text is None:
        return "absent"
    return text if len(text) <= SHOWN_CHARS else text[: SHOWN_CHARS - 3] + "..."


def mismatch(mine: DigestMsg, theirs: DigestMsg, here: str, there: str) -> str | None:
    """How ``theirs`` (what runs ``there``, e.g. "on the plant") differs from ``mine`` (what
    runs ``here``): the first field that differs with both values, how many more, and both
    scenarios' names; None if nothing differs."""
    diffs = mine.differences(theirs)
    if not diffs:
        return None
    field, a, b = diffs[0]
    more = f"{len(diffs) - 1} more fields differ; " if len(diffs) > 1 else ""
    return (
        f"{describe(field)} is {_shown(a)} {here} and {_shown(b)} {there} "
        f"({more}scenario {mine.scenario!r} {here}, {theirs.scenario!r} {there})"
    )


def serve(
    session, key: str, mine: DigestMsg, role: str, on_refused: Callable[[str], None], rejects=None
) -> object:
    """Declare the digest queryable of ``role`` ("agent a465", "the dashboard") on ``key``: it
    answers ``mine``, and calls ``on_refused(sentence)`` when the plant's fields in the query
    differ from it. A query
    payload that does not decode is counted in ``rejects`` (a RejectCounter) and changes
    nothing. Keep the returned object alive."""
    payload = mine.encode()

    def reply(query) -> None:
        sentence = None
        if query.payload is not None:
            try:
                plant = DigestMsg.decode(query.payload.to_bytes(), key=key)
            except BusSchemaError as error:
                if rejects is not None:
                    rejects.add(error)
            else:
                sentence = mismatch(mine, plant, "here", "on the plant")
        query.reply(key, payload)  # first: the plant decides on the answer, not on our exit
        if sentence is not None:
            on_refused(f"the plant refused {role}: {sentence}; {FIX}")

    return session.declare_queryable(key, reply)


def ask(session, key: str, expected: DigestMsg, role: str, timeout_s: float = QUERY_TIMEOUT_S) -> str | None:
    """The plant's check of ``role`` ("agent a465", "the dashboard") on ``key``: None if every
    answer carries ``expected``'s fields, else the sentence of the refusal. Answers are
    untrusted: one that does not decode counts as none."""
    import zenoh  # on use: this module is imported by roles that may not load zenoh yet

    answers = []
    for reply in session.get(
        key,
        payload=expected.encode(),
        timeout=timeout_s,
        target=zenoh.QueryTarget.ALL,
        consolidation=zenoh.ConsolidationMode.NONE,  # every dashboard's answer, not the last one
    ):
        if reply.ok is not None:
            try:
                answers.append(DigestMsg.decode(reply.ok.payload.to_bytes(), key=key))
            except BusSchemaError:
                continue
    if not answers:
        return (
            f"{role} did not answer the plant's scenario check within {timeout_s:g} s "
            f"(an older coop-control on its host?); {FIX}"
        )
    for answer in answers:
        sentence = mismatch(expected, answer, "on the plant", f"for {role}")
        if sentence is not None:
            return f"{role} does not run what the plant runs: {sentence}; {FIX}"
    return None


def check_agents(session, run: str, scenario: Scenario) -> str | None:
    """Ask every agent of ``scenario``; the first refusal's sentence, or None."""
    for robot in scenario.robot_names:
        refusal = ask(session, keys.digest(run, robot), agent_check(scenario, robot), f"agent {robot}")
        if refusal is not None:
            return refusal
    return None


def check_dashboards(session, run: str, scenario: Scenario) -> str | None:
    """Ask every dashboard of the run (all answer on one key); a refusal's sentence, or None."""
    return ask(session, keys.run_digest(run), dashboard_check(scenario), "the dashboard")

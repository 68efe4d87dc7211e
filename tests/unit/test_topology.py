"""bus_schema/topology.py: the bus's one table, the access rules written from it, the README's diagram."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from bus_schema import keys, topology
from coop.runtime.access import DASHBOARD_USER, PLANT_USER, VERB_RULES, agent_user, user_rules, users

REPO = Path(__file__).resolve().parents[2]
ROBOTS = ("a465", "a255")
RUN = "r1"


def _user(role: str, robot: str | None) -> str:
    return {topology.PLANT: PLANT_USER, topology.DASHBOARD: DASHBOARD_USER}.get(role) or agent_user(robot)


def _roles():
    yield topology.PLANT, None
    yield topology.DASHBOARD, None
    for r in ROBOTS:
        yield topology.AGENT, r


@pytest.mark.parametrize("run", [RUN, keys.ANY_RUN])
def test_every_users_rules_allow_exactly_its_row_of_the_table(run):
    """Per verb, the rule's messages are the verb's and its keys those of the table: nothing
    more is allowed, and nothing the role declares is denied."""
    assert sorted(users(ROBOTS)) == sorted(_user(role, r) for role, r in _roles())
    for role, robot in _roles():
        rules = {rule["id"]: rule for rule in user_rules(run, ROBOTS, _user(role, robot))}
        bus = topology.role_keys(run, role, ROBOTS, robot)
        expected = {}
        for verb in topology.VERBS:
            for suffix, flow, messages in VERB_RULES[verb] if bus.keys_of(verb) else ():
                expected[f"{_user(role, robot)}:{suffix}"] = (flow, messages, bus.keys_of(verb))
        assert {i: (r["flows"][0], r["messages"], r["key_exprs"]) for i, r in rules.items()} == expected


def test_the_table_names_keys_that_parse_back():
    for role, robot in _roles():
        bus = topology.role_keys(RUN, role, ROBOTS, robot)
        for verb in topology.VERBS:
            for kind, by_robot in getattr(bus, verb).items():
                for r, key in by_robot.items():
                    if key.endswith("/**"):
                        continue  # the plant watches every token: a key expression, not a key
                    assert keys.parse(RUN, key)[0] == kind, key
                    if kind != keys.ALIVE:
                        assert keys.parse(RUN, key)[1] == r, key


def test_an_agent_hears_only_its_own_robot_and_no_truth():
    for robot in ROBOTS:
        other = next(r for r in ROBOTS if r != robot)
        every = {
            k
            for verb in topology.VERBS
            for k in topology.role_keys(RUN, topology.AGENT, ROBOTS, robot).keys_of(verb)
        }
        assert not any(f"/{other}/" in k or k.endswith(f"/{other}") for k in every)
        assert keys.truth(RUN) not in every


def test_every_subscription_has_a_publisher_and_every_query_a_server():
    for send, receive in (("publishes", "subscribes"), ("serves", "queries")):
        sent = {link.kind for verbs in topology.TOPOLOGY.values() for link in verbs.get(send, ())}
        heard = {link.kind for verbs in topology.TOPOLOGY.values() for link in verbs.get(receive, ())}
        assert heard <= sent, (receive, heard - sent)


def test_the_readme_diagram_is_the_tables():
    readme = (REPO / "README.md").read_text()
    block = re.search(r"```mermaid\n(.*?)```", readme, re.S)
    assert block is not None, "README.md has no mermaid diagram"
    assert block.group(1) == topology.diagram(), (
        "regenerate it: python -c 'from bus_schema import topology; print(topology.diagram())'"
    )


def test_only_the_plant_asks_for_digests_and_each_role_answers_for_itself():
    """The start-up check (coop/runtime/agreement.py): agent R may answer on R's digest key only,
    the dashboard on the run's, and only the plant may ask; the rules say the same."""
    for robot in ROBOTS:
        agent = topology.role_keys(RUN, topology.AGENT, ROBOTS, robot)
        assert agent.serves[keys.DIGEST] == {robot: keys.digest(RUN, robot)}
        assert keys.RUN_DIGEST not in agent.serves and not agent.queries
        serve = [r for r in user_rules(RUN, ROBOTS, agent_user(robot)) if r["id"].endswith(":serve-in")]
        assert keys.digest(RUN, robot) in serve[0]["key_exprs"]
        other = next(r for r in ROBOTS if r != robot)
        assert keys.digest(RUN, other) not in serve[0]["key_exprs"]
    dashboard = topology.role_keys(RUN, topology.DASHBOARD, ROBOTS)
    assert dashboard.serves == {keys.RUN_DIGEST: {None: keys.run_digest(RUN)}} and not dashboard.queries
    plant = topology.role_keys(RUN, topology.PLANT, ROBOTS)
    assert plant.queries[keys.DIGEST] == {r: keys.digest(RUN, r) for r in ROBOTS}
    assert plant.queries[keys.RUN_DIGEST] == {None: keys.run_digest(RUN)}


def test_the_diagram_of_a_table_where_a_role_watches_nothing(monkeypatch):
    """A role with no "watches" entry draws no token edge (the bundled table has every role
    watch some token, so the README's diagram alone does not take this branch)."""
    table = {role: dict(verbs) for role, verbs in topology.TOPOLOGY.items()}
    del table[topology.DASHBOARD]["watches"]
    monkeypatch.setattr(topology, "TOPOLOGY", table)
    lines = topology.diagram().splitlines()
    assert '    plant -.-o|"alive/plant (token)"| agent' in lines
    assert not any(line.endswith("| dashboard") and "(token)" in line for line in lines)
    assert '    dashboard -.-o|"alive/dashboard (token)"| plant' in lines  # the plant still watches


def test_an_agents_keys_need_its_robot(monkeypatch):
    """An agent's OWN entries are its robot's: without one, role_keys refuses, whether the first
    OWN entry is a data key (the bundled table) or its token (tables holding only one of them)."""
    message = "robot = '' is invalid: use 1 to 64 characters among letters, digits, '_' and '-'."
    with pytest.raises(keys.BadNameError) as info:
        topology.role_keys(RUN, topology.AGENT, ROBOTS)
    assert str(info.value) == message
    for verb, kind in (("holds", keys.ALIVE), ("publishes", keys.TORQUE)):
        table = {**topology.TOPOLOGY, topology.AGENT: {verb: (topology.Link(kind, topology.OWN),)}}
        monkeypatch.setattr(topology, "TOPOLOGY", table)
        with pytest.raises(keys.BadNameError) as info:
            topology.role_keys(RUN, topology.AGENT, ROBOTS)
        assert str(info.value) == message, verb
    monkeypatch.undo()
    own = topology.role_keys(RUN, topology.AGENT, ROBOTS, "a465")
    assert (own.role, own.holds) == (topology.AGENT, {keys.ALIVE: {"a465": keys.alive(RUN, "agent/a465")}})


def test_role_keys_knows_its_role_and_only_the_tables_verbs():
    plant = topology.role_keys(RUN, topology.PLANT, ROBOTS)
    assert plant.role == topology.PLANT and plant.serves == {}  # a verb of the table, not the plant's
    with pytest.raises(AttributeError) as info:
        plant.publish  # noqa: B018  # a typo of "publishes"
    assert info.value.args == ("publish",)

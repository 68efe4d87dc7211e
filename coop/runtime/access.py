"""Zenoh authentication and access control for a run: who may say and hear what on the bus.

The plant's session is the Zenoh router; every other role is a client of it, and the router
filters what goes in and out of each client by the user name the client authenticated with
(``transport/auth/usrpwd``). Each user may do what its role does in the bus's topology
table (:data:`bus_schema.topology.TOPOLOGY`), and nothing else; for a scenario with robots R:

==================  ====================================================================
user                allowed (everything else is denied: ``default_permission: "deny"``)
==================  ====================================================================
``plant``           the router's own identity; its own traffic is local to the router and
                    not filtered. As a client of another router (not used by ``coop
                    run``) it may publish every state, the truth and the end, read every
                    torque, query every pid/rejects, watch every token and hold its own.
``agent-<R>``       subscribe to ``coop/<run>/<R>/q`` and ``coop/<run>/end``; watch the
                    plant's liveliness token; publish ``<R>/tau`` and ``<R>/diag``; answer
                    queries on ``<R>/pid`` and ``<R>/rejects``; hold ``alive/agent/<R>``.
``dashboard``       subscribe to ``coop/<run>/truth``, every ``<R>/diag`` and the end; watch
                    the plant's token; hold ``alive/dashboard``. It publishes nothing. The
                    launcher of ``coop run`` uses these credentials for its progress bar.
==================  ====================================================================

A session with wrong credentials cannot open (``zenoh.open`` fails at once); one without
credentials is refused by the router as well, and would in any case match no subject, so the
default "deny" lets nothing through. Denials are silent: a denied ``put()`` returns normally,
a denied subscriber simply receives nothing.

Files written by :func:`write_access_files` (mode 0600, in a 0700 directory):

- ``credentials.txt``: the router's dictionary, one ``user:password`` per line;
- ``plant.json5``: the router's config (mode, usrpwd with the dictionary, access_control);
- ``agent-<R>.json5``, ``dashboard.json5``: each client's config (mode, user, password).

With ``tls_hosts`` (``coop access --tls``, ``coop run --tls``) also a private CA and the
router's certificate (:mod:`coop.runtime.tls`: ``ca.pem``, ``ca.key``, ``router.pem``, ``router.key``),
and every config gets a ``transport/link`` section: TLS only, the router with its certificate
and key, each client trusting ``ca.pem``. Endpoints are then ``tls/HOST:PORT``.

None of them holds an endpoint: ``--listen``/``--connect`` on the command line add those.
Passwords are 24 random bytes from :mod:`secrets` (urlsafe base64), new at every call.
"""

from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass
from pathlib import Path

from bus_schema import keys, topology
from coop.errors import ConfigError
from coop.runtime import tls as tls_files

PLANT_USER, DASHBOARD_USER = "plant", "dashboard"
CREDENTIALS = "credentials.txt"


def agent_user(robot: str) -> str:
    """User name of the agent of ``robot``: ``"agent-<robot>"``."""
    return f"agent-{keys.check_name('robot', robot)}"


def users(robots) -> list[str]:
    """Every user of a run with these robots: plant, one agent per robot, dashboard."""
    return [PLANT_USER, *(agent_user(r) for r in robots), DASHBOARD_USER]


def _rule(rule_id: str, flow: str, messages: list[str], key_exprs: list[str]) -> dict:
    return {
        "id": rule_id,
        "permission": "allow",
        "flows": [flow],
        "messages": messages,
        "key_exprs": key_exprs,
    }


#: Verb of the topology table -> the rules that let a client do it: (suffix of the rule id,
#: flow, Zenoh messages). "ingress" is what the client sends to the router, "egress" what the
#: router sends to it. A declared publisher sends only once it knows of a subscriber, hence
#: the publisher's "declare_subscriber" egress; a token watcher gets the tokens as egress.
VERB_RULES: dict[str, tuple[tuple[str, str, list[str]], ...]] = {
    "publishes": (("publish", "ingress", ["put"]), ("publish-match", "egress", ["declare_subscriber"])),
    "subscribes": (("subscribe-in", "ingress", ["declare_subscriber"]), ("subscribe-out", "egress", ["put"])),
    "serves": (("serve-in", "ingress", ["declare_queryable", "reply"]), ("serve-out", "egress", ["query"])),
    "queries": (("query-in", "ingress", ["query"]), ("query-out", "egress", ["reply"])),
    "watches": (
        ("watch-in", "ingress", ["declare_liveliness_subscriber", "liveliness_query"]),
        ("watch-out", "egress", ["liveliness_token"]),
    ),
    "holds": (("token", "ingress", ["liveliness_token"]),),
}


def _user_role(robots, user: str) -> tuple[str, str | None]:
    """(role of the topology table, own robot) of a user name."""
    if user == PLANT_USER:
        return topology.PLANT, None
    if user == DASHBOARD_USER:
        return topology.DASHBOARD, None
    for r in robots:
        if user == agent_user(r):
            return topology.AGENT, r
    raise ConfigError("user", user, f"use one of {users(robots)}")


def user_rules(run: str, robots, user: str) -> list[dict]:
    """The allow rules of one user, written from :data:`bus_schema.topology.TOPOLOGY`;
    ``run`` may be :data:`bus_schema.keys.ANY_RUN` (``"*"``: rules for any run id)."""
    role, robot = _user_role(robots, user)
    bus = topology.role_keys(run, role, robots, robot)
    return [
        _rule(f"{user}:{suffix}", flow, messages, bus.keys_of(verb))
        for verb in topology.VERBS
        if bus.keys_of(verb)
        for suffix, flow, messages in VERB_RULES[verb]
    ]


def access_control(run: str, robots) -> dict:
    """The ``access_control`` section of the router's config: one subject per user, deny
    by default."""
    rules, subjects, policies = [], [], []
    for user in users(robots):
        own = user_rules(run, robots, user)
        rules += own
        subjects.append({"id": f"user:{user}", "usernames": [user]})
        policies.append(
            {"id": f"policy:{user}", "rules": [r["id"] for r in own], "subjects": [f"user:{user}"]}
        )
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


def _common(mode: str) -> dict:
    # Multicast and gossip off: a peer that finds another one directly bypasses the router,
    # and so its filtering (api-facts: "peers connected directly are not filtered").
    return {"mode": mode, "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}}}


def router_config(
    run: str, robots, dictionary_file: Path, password: str, tls: tls_files.TlsFiles | None = None
) -> dict:
    """The plant's (router's) config: its own credentials, the dictionary, access control,
    and with ``tls`` its certificate and key (TLS links only)."""
    conf = _common("router")
    conf["transport"] = {
        "auth": {
            "usrpwd": {"user": PLANT_USER, "password": password, "dictionary_file": str(dictionary_file)}
        }
    }
    if tls is not None:
        conf["transport"]["link"] = tls_files.router_link(tls)
    conf["access_control"] = access_control(run, robots)
    return conf


def client_config(user: str, password: str, ca_cert: Path | None = None) -> dict:
    """A client role's config: mode client and its credentials, and with ``ca_cert`` TLS
    links only, trusting that CA."""
    conf = _common("client")
    conf["transport"] = {"auth": {"usrpwd": {"user": user, "password": password}}}
    if ca_cert is not None:
        conf["transport"]["link"] = tls_files.client_link(ca_cert)
    return conf


@dataclass(frozen=True)
class AccessFiles:
    """Paths written by :func:`write_access_files`; ``configs`` maps user -> json5 file;
    ``tls`` is None without TLS."""

    directory: Path
    credentials: Path
    configs: dict
    tls: tls_files.TlsFiles | None = None

    def config_of(self, user: str) -> Path:
        return self.configs[user]


def _write_private(path: Path, text: str) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(path, 0o600)  # an existing file keeps its mode through O_CREAT


def write_access_files(scenario, out_dir, run: str = "*", tls_hosts=None) -> AccessFiles:
    """Write the credentials dictionary and every role's Zenoh config into ``out_dir``.

    Args:
        scenario: the scenario (its robot names make the users and the keys).
        out_dir: directory to write into (created, mode 0700).
        run: run id the rules are written for, or ``"*"`` for any run id.
        tls_hosts: None for plain TCP; else the router's host names and IPs: a new CA and
            the router's certificate for them are written too (:mod:`coop.runtime.tls`), and the
            configs use TLS links only.

    Returns:
        The paths (:class:`AccessFiles`).
    """
    robots = tuple(scenario.robot_names)
    hosts = None if tls_hosts is None else tls_files.check_hosts(tls_hosts)
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    os.chmod(out, 0o700)
    tls = None if hosts is None else tls_files.write_tls_files(out, hosts)
    passwords = {u: secrets.token_urlsafe(24) for u in users(robots)}
    credentials = out / CREDENTIALS
    _write_private(credentials, "".join(f"{u}:{p}\n" for u, p in passwords.items()))
    configs = {}
    for user, password in passwords.items():
        conf = (
            router_config(run, robots, credentials, password, tls)
            if user == PLANT_USER
            else client_config(user, password, tls.ca_cert if tls else None)
        )
        configs[user] = out / f"{user}.json5"
        _write_private(configs[user], json.dumps(conf, indent=2) + "\n")
    return AccessFiles(out, credentials, configs, tls)


def role_user(role: str) -> str:
    """User of a launcher role name ("plant", "agent <robot>", "dashboard")."""
    if role.startswith("agent "):
        return agent_user(role.split(" ", 1)[1])
    return role

"""Zenoh authentication and access control (coop/runtime/access.py), with real sessions.

The router is a session opened with the plant's generated config (as ``coop plant`` does);
the others are clients with the generated configs, or intruders. Each test has its own run
id and free port. Denials are silent, so each "0 received" comes with a control that shows
the same path carrying messages for the user that is allowed.
"""

from __future__ import annotations

import json
import stat
import time
from pathlib import Path

import numpy as np
import pytest

from bus_schema import DigestMsg, StateMsg, TorqueMsg, keys
from coop.errors import ConfigError
from coop.results import rundir
from coop.runtime.access import (
    DASHBOARD_USER,
    PLANT_USER,
    agent_user,
    client_config,
    users,
    write_access_files,
)
from coop.runtime.session import free_port, local_endpoint, make_config
from coop.scenario import load_scenario
from coop.scenarios import resolve_scenario_path
from tests.processes import HANG_GUARD_S, SampleCounter, cli

N = 200  # messages per attempt


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(resolve_scenario_path("short"))


@pytest.fixture
def bus(tmp_path, scenario):
    """(run, files, endpoint, router session opened with the plant's config)."""
    import zenoh

    run, ep = keys.new_run_id(), local_endpoint(free_port())
    files = write_access_files(scenario, tmp_path / "access", run)
    router = zenoh.open(make_config(str(files.config_of(PLANT_USER)), listen=[ep]))
    yield run, files, ep, router
    router.close()


def open_client(conf_file, ep: str):
    """A client session, or None if the router refused it (wrong or missing credentials).

    Only Zenoh's own error counts as a refusal (zenoh.ZError: "Unable to connect ... Timeout");
    anything else (a bad config file, a bug in make_config) is raised, not taken for "refused".
    test_open_client_connects_with_each_roles_credentials is its positive control."""
    import zenoh

    config = make_config(str(conf_file) if conf_file else None, connect=[ep], connect_timeout_s=1.5)
    try:
        return zenoh.open(config)
    except zenoh.ZError:
        return None


def wrong_password_file(tmp_path: Path, user: str) -> Path:
    path = tmp_path / f"wrong-{user}.json5"
    path.write_text(json.dumps(client_config(user, "not-the-password")))
    return path


def test_files_are_private_and_one_user_per_role(tmp_path, scenario):
    files = write_access_files(scenario, tmp_path / "acc", keys.new_run_id())
    assert set(files.configs) == {"plant", "agent-a465", "agent-a255", "dashboard"}
    assert stat.S_IMODE(files.directory.stat().st_mode) == 0o700
    for path in [files.credentials, *files.configs.values()]:
        assert stat.S_IMODE(path.stat().st_mode) == 0o600, path
    lines = files.credentials.read_text().split()
    assert [ln.split(":")[0] for ln in lines] == users(("a465", "a255"))
    assert len({ln.split(":")[1] for ln in lines}) == len(lines)  # distinct passwords
    router = json.loads(files.config_of(PLANT_USER).read_text())
    acl = router["access_control"]
    assert router["mode"] == "router" and acl["enabled"] and acl["default_permission"] == "deny"
    # Every subject is one user: an interface or catch-all subject would be OR-ed in.
    assert all(set(s) == {"id", "usernames"} and len(s["usernames"]) == 1 for s in acl["subjects"])
    for robot, other in (("a465", "a255"), ("a255", "a465")):
        client = json.loads(files.config_of(agent_user(robot)).read_text())
        assert client["mode"] == "client" and "access_control" not in client
        own = [r for r in acl["rules"] if r["id"].startswith(agent_user(robot) + ":")]
        assert own and not any(other in k for r in own for k in r["key_exprs"])
        assert not any("*" in k for r in own for k in r["key_exprs"])
    dash = [r for r in acl["rules"] if r["id"].startswith(DASHBOARD_USER + ":")]
    assert not any(r["flows"] == ["ingress"] and "put" in r["messages"] for r in dash)


def test_open_client_connects_with_each_roles_credentials(bus, tmp_path):
    """Positive control of open_client: with each client role's own file it connects (and its
    session is a client of this router), while the same helper, same router, with a wrong
    password is refused. So a None elsewhere is the router's refusal, not a broken helper."""
    run, files, ep, router = bus
    for user in [u for u in files.configs if u != PLANT_USER]:
        s = open_client(files.config_of(user), ep)
        assert s is not None, user
        try:
            assert str(router.info.zid()) in {str(z) for z in s.info.routers_zid()}, user
        finally:
            s.close()
    assert open_client(wrong_password_file(tmp_path, agent_user("a465")), ep) is None
    assert open_client(None, ep) is None


def test_intruder_torques_never_reach_the_plant(bus, tmp_path):
    run, files, ep, router = bus
    key = keys.torque(run, "a465")
    at_plant = SampleCounter()
    sub = router.declare_subscriber(key, at_plant)  # in the plant's (router's) own session
    payload = TorqueMsg(seq=0, tau=np.full(3, 1e6), compute_s=0.0).encode()
    attempts = {
        "no credentials": None,
        "wrong password": wrong_password_file(tmp_path, agent_user("a465")),
        "dashboard's credentials": files.config_of(DASHBOARD_USER),
        "agent a255's credentials": files.config_of(agent_user("a255")),
    }
    refused = []
    for name, conf in attempts.items():
        s = open_client(conf, ep)
        if s is None:
            refused.append(name)
            continue
        pub = s.declare_publisher(key)
        time.sleep(0.2)
        for _ in range(N):
            pub.put(payload)
            s.put(key, payload)
        time.sleep(0.3)
        s.close()
    assert at_plant.n == 0, f"{at_plant.n} of {2 * N} intruder torques reached the plant"
    assert {"no credentials", "wrong password"} <= set(refused), refused
    # Control: the same puts with a465's own credentials do arrive, all of them.
    s = open_client(files.config_of(agent_user("a465")), ep)
    assert s is not None
    pub = s.declare_publisher(key)
    time.sleep(0.2)
    for _ in range(N):
        pub.put(payload)
    deadline = time.monotonic() + 3
    while at_plant.n < N and time.monotonic() < deadline:
        time.sleep(0.05)
    s.close()
    del sub
    assert at_plant.n == N


def test_an_agent_cannot_read_the_other_robots_state(bus):
    run, files, ep, router = bus
    a465 = open_client(files.config_of(agent_user("a465")), ep)
    a255 = open_client(files.config_of(agent_user("a255")), ep)
    assert a465 is not None and a255 is not None
    spy, spy_wild, spy_truth, genuine = SampleCounter(), SampleCounter(), SampleCounter(), SampleCounter()
    subs = [
        a465.declare_subscriber(keys.state(run, "a255"), spy),
        a465.declare_subscriber(f"coop/{run}/**", spy_wild),
        a465.declare_subscriber(keys.truth(run), spy_truth),
        a255.declare_subscriber(keys.state(run, "a255"), genuine),
    ]
    time.sleep(0.3)
    msg = StateMsg(seq=0, sim_time_s=0.0, q=np.zeros(3)).encode()
    for _ in range(N):
        router.put(keys.state(run, "a255"), msg)
        router.put(keys.truth(run), b"t")
    deadline = time.monotonic() + 3
    while genuine.n < N and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.2)
    assert genuine.n == N  # a255's agent receives its state
    assert (spy.n, spy_wild.n, spy_truth.n) == (0, 0, 0)
    del subs
    a465.close()
    a255.close()


def test_a_run_with_access_control_equals_the_in_process_run(tmp_path):
    """`coop run --access-control` (short, lockstep): every role authenticated, every
    message allowed that the run needs, and truth.npz bit-identical to the run without
    access control (the in-process run, which tests/system/test_distributed.py shows equal to the
    Zenoh run without it)."""
    from coop.launch.inproc import run_inproc

    out = tmp_path / "secure"
    argv = ("run", "--scenario", "short", "--access-control", "--out", str(out), "--no-progress")
    p = cli(*argv, timeout=HANG_GUARD_S)
    assert p.returncode == 0, p.stdout + p.stderr
    m = rundir.read_metrics(out)
    assert m["steps"] == 6000 and m["object_held"] is True
    # The plant's queries (pid, rejects) went through the agents' rules too.
    assert all(m["robots"][r]["agent_bus_rejects"] is not None for r in ("a465", "a255"))
    assert all(m["robots"][r]["pid"] > 0 for r in ("a465", "a255"))
    run_inproc(load_scenario(out / rundir.SCENARIO), tmp_path / "inproc")
    a, b = rundir.read_truth(tmp_path / "inproc"), rundir.read_truth(out)
    assert a.keys() == b.keys()
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []
    assert not any(out.glob("*.json5")) and not (out / "credentials.txt").exists()


def test_coop_access_command(tmp_path):
    ok = cli("access", "--scenario", "short", "--out", str(tmp_path / "a"))
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "a" / "agent-a465.json5").is_file()
    bad = cli("access", "--scenario", "short", "--out", str(tmp_path / "b"), "--run", "a/b")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "run" in bad.stderr


def test_unknown_user_is_a_config_error():
    from coop.runtime.access import user_rules

    with pytest.raises(ConfigError):
        user_rules("r1", ("a465",), "agent-a999")


def test_agent_rules_name_exactly_the_keys_the_code_uses():
    """A key renamed in bus_schema.keys or bus_schema.topology must show up here, not as a silent
    denial in a secure run."""
    from agents.process import agent_keys
    from coop.runtime.access import user_rules

    run = keys.new_run_id()
    for robot in ("a465", "a255"):
        allowed = {k for r in user_rules(run, ("a465", "a255"), agent_user(robot)) for k in r["key_exprs"]}
        used = {k for ks in agent_keys(run, robot).values() for k in ks}
        used |= {
            keys.torque(run, robot),
            keys.diag(run, robot),
            keys.pid(run, robot),
            keys.rejects(run, robot),
            keys.digest(run, robot),
            keys.alive(run, keys.agent_role(robot)),
        }
        assert allowed == used


def _answers(session, key: str) -> list[bytes]:
    """Every answer to a digest query on ``key`` (no consolidation: one per queryable)."""
    import zenoh

    payload = DigestMsg("short", (("version", "0"),)).encode()
    every = zenoh.ConsolidationMode.NONE
    replies = session.get(key, payload=payload, timeout=1.0, consolidation=every)
    return sorted(r.ok.payload.to_bytes() for r in replies if r.ok is not None)


def test_only_the_plant_asks_for_digests_and_an_agent_answers_only_for_its_robot(bus):
    """The start-up check (coop/runtime/agreement.py) over the generated rules: a session with
    a255's or the dashboard's credentials that serves a465's digest is never asked, so it cannot
    pass a465's check (nor be refused in its place), while a465's own answer reaches the plant;
    and a client (a255's credentials) that asks a465's digest gets no answer and reaches no
    queryable. The dashboard answers on the run's digest."""
    run, files, ep, router = bus
    key = keys.digest(run, "a465")
    asked = {name: [] for name in ("a255", "dashboard", "a465", "run digest")}
    sessions, queryables = [], []
    for name, user, on in (
        ("a255", agent_user("a255"), key),
        ("dashboard", DASHBOARD_USER, key),
        ("a465", agent_user("a465"), key),
        ("run digest", DASHBOARD_USER, keys.run_digest(run)),
    ):
        s = open_client(files.config_of(user), ep)
        assert s is not None, name
        sessions.append(s)

        def reply(query, name=name, on=on):
            asked[name].append(query.payload.to_bytes())
            query.reply(on, name.encode())

        queryables.append(s.declare_queryable(on, reply))
    time.sleep(0.3)
    try:
        assert _answers(router, key) == [b"a465"]  # the impostors were never asked
        assert _answers(router, keys.run_digest(run)) == [b"run digest"]
        assert (len(asked["a255"]), len(asked["dashboard"]), len(asked["a465"])) == (0, 0, 1)
        nosy = open_client(files.config_of(agent_user("a255")), ep)
        assert nosy is not None
        try:
            assert _answers(nosy, key) == [] and len(asked["a465"]) == 1
        finally:
            nosy.close()
    finally:
        del queryables
        for s in sessions:
            s.close()


def test_an_agent_cannot_read_the_other_robots_wrist_force(tmp_path):
    """A run whose A465 has a wrist force sensor and runs force_feedback, every role started
    as a deployment starts it (coop plant / coop agent with its own --zenoh-config). The
    sensor's reading rides in the A465's state only: with the A255's or the dashboard's
    credentials a subscriber to that state (or to every key of the run) gets nothing, while
    one with the A465's credentials gets every state, each with its reading; and the A465's
    agent, which refuses a state without one, completes the run."""
    import zenoh

    from tests.processes import coop, finish

    sets = ("--set", 'robots[0].controller="force_feedback"', "--set", "robots[0].force_sensor=true")
    run, ep = keys.new_run_id(), local_endpoint(free_port())
    scenario = load_scenario(resolve_scenario_path("short"))
    files = write_access_files(scenario, tmp_path / "access", run)
    common = ("--run", run, "--scenario", "short", *sets, "--duration", "2.5", "--startup-timeout", "120")
    out = tmp_path / "run"
    plant_config = str(files.config_of(PLANT_USER))
    plant = coop("plant", *common, "--zenoh-config", plant_config, "--listen", ep, "--out", str(out))
    sessions, subs = [], []
    counters = {name: SampleCounter() for name in ("a255", "a255 wild", "dashboard", "a465")}
    sensed: list[bool] = []
    key = keys.state(run, "a465")

    def genuine(sample) -> None:
        counters["a465"](sample)
        sensed.append(StateMsg.decode(sample.payload.to_bytes(), key=key).wrist_force_N is not None)

    try:
        for user, expr, name, callback in (
            (agent_user("a255"), key, "a255", None),
            (agent_user("a255"), f"coop/{run}/**", "a255 wild", None),
            (DASHBOARD_USER, key, "dashboard", None),
            (agent_user("a465"), key, "a465", genuine),
        ):
            deadline = time.monotonic() + 120  # the plant's router may still be starting (imports)
            while (s := open_client(files.config_of(user), ep)) is None and time.monotonic() < deadline:
                time.sleep(0.2)
            assert isinstance(s, zenoh.Session), f"{user} could not connect"
            sessions.append(s)
            subs.append(s.declare_subscriber(expr, callback or counters[name]))
        time.sleep(0.3)
        agents = [
            coop("agent", *common, "--robot", r, "--zenoh-config", str(files.config_of(agent_user(r))),
                 "--connect", ep)
            for r in ("a465", "a255")
        ]  # fmt: skip
        results = [finish(p, 300) for p in (plant, *agents)]
        assert [c for c, _ in results] == [0, 0, 0], results
        deadline = time.monotonic() + 30  # the last states may still be on their way to us
        while counters["a465"].n < 2500 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.2)
    finally:
        if plant.poll() is None:
            plant.kill()
        for s in sessions:
            s.close()
    m = rundir.read_metrics(out)
    assert m["steps"] == 2500 and m["faults"] == []
    assert counters["a465"].n == 2500 and all(sensed)  # every state, each with its reading
    assert (counters["a255"].n, counters["a255 wild"].n, counters["dashboard"].n) == (0, 0, 0)

"""Key expressions of bus_schema.keys: format, parse round trip, name checks."""

from __future__ import annotations

import calendar
import re
import string
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bus_schema import BusSchemaError, keys
from bus_schema.keys import BadNameError, check_name, new_run_id
from coop.errors import ConfigError, CoopError

RUN = "run-01"
names = st.text(alphabet=string.ascii_letters + string.digits + "_-", min_size=1, max_size=64)
robot_names = names.filter(lambda s: s not in ("alive", "truth", "end", "digest"))


def test_key_formats():
    assert keys.state(RUN, "left") == "coop/run-01/left/q"
    assert keys.torque(RUN, "left") == "coop/run-01/left/tau"
    assert keys.diag(RUN, "left") == "coop/run-01/left/diag"
    assert keys.truth(RUN) == "coop/run-01/truth"
    assert keys.end(RUN) == "coop/run-01/end"
    assert keys.alive(RUN, "plant") == "coop/run-01/alive/plant"
    assert keys.alive(RUN, "dashboard") == "coop/run-01/alive/dashboard"
    assert keys.alive(RUN, keys.agent_role("left")) == "coop/run-01/alive/agent/left"
    assert keys.alive_all(RUN) == "coop/run-01/alive/**"


@pytest.mark.parametrize(
    "key, expected",
    [
        (keys.state(RUN, "left"), ("state", "left")),
        (keys.torque(RUN, "right"), ("torque", "right")),
        (keys.diag(RUN, "r_2"), ("diag", "r_2")),
        (keys.truth(RUN), ("truth", None)),
        (keys.end(RUN), ("end", None)),
        (keys.alive(RUN, "plant"), ("alive", None)),
        (keys.alive(RUN, "dashboard"), ("alive", None)),
        (keys.alive(RUN, "agent/left"), ("alive", "left")),
        (keys.digest(RUN, "left"), ("digest", "left")),
        (keys.run_digest(RUN), ("run_digest", None)),
    ],
)
def test_parse(key, expected):
    assert keys.parse(RUN, key) == expected


@settings(derandomize=True, max_examples=100)
@given(run=names, robot=robot_names)
def test_parse_round_trip(run, robot):
    for kind, make in (("state", keys.state), ("torque", keys.torque), ("diag", keys.diag)):
        assert keys.parse(run, make(run, robot)) == (kind, robot)
    assert keys.parse(run, keys.truth(run)) == ("truth", None)
    assert keys.parse(run, keys.end(run)) == ("end", None)
    role = keys.agent_role(robot)
    assert keys.role_from_alive_key(run, keys.alive(run, role)) == role
    assert keys.parse(run, keys.alive(run, role)) == ("alive", robot)


@pytest.mark.parametrize(
    "key",
    [
        "coop/other/left/q",  # another run
        "coop/run-01",
        "coop/run-01/",
        "coop/run-01/left",
        "coop/run-01/left/qdot",
        "coop/run-01/left/q/extra",
        "coop/run-01/alive/q",  # a robot named "alive" is reserved
        "coop/run-01/alive",
        "coop/run-01/alive/agent",
        "coop/run-01/alive/agent/a/b",
        "coop/run-01/alive/robot",
        "coop/run-01/truth/q",
        "coop/run-01/bad name/q",
        "coop/run-010/left/q",
        "robots/run-01/left/q",
        "",
        None,
    ],
)
def test_parse_rejects_unknown_keys(key):
    with pytest.raises(BusSchemaError) as info:
        keys.parse(RUN, key)
    assert info.value.kind == "wrong_key"
    assert info.value.key == str(key)


def test_role_from_alive_key():
    assert keys.role_from_alive_key(RUN, "coop/run-01/alive/plant") == "plant"
    assert keys.role_from_alive_key(RUN, "coop/run-01/alive/agent/left") == "agent/left"
    for key in ("coop/run-01/left/q", "coop/run-01/alive/robot", "coop/x/alive/plant"):
        with pytest.raises(BusSchemaError) as info:
            keys.role_from_alive_key(RUN, key)
        assert info.value.kind == "wrong_key"


@pytest.mark.parametrize(
    ("route", "key", "reason"),
    [
        (keys.parse, "coop/other/left/q", "key is not under 'coop/run-01/'"),
        (keys.parse, None, "key is not under 'coop/run-01/'"),
        (keys.parse, "coop/run-01/left/qdot", "unknown key"),
        (keys.parse, "coop/run-01/left/q/extra", "unknown key"),
        (keys.parse, "coop/run-01/alive", "key is not a liveliness token key"),
        (keys.parse, "coop/run-01/alive/robot", "unknown liveliness role 'robot'"),
        (keys.role_from_alive_key, "coop/run-01/left/q", "key is not a liveliness token key"),
        (keys.role_from_alive_key, "coop/run-01/left", "key is not a liveliness token key"),
        (keys.role_from_alive_key, "coop/run-01/alive", "key is not a liveliness token key"),
        (keys.role_from_alive_key, "coop/run-01/alive/agent/a/b", "unknown liveliness role 'agent/a/b'"),
        (keys.role_from_alive_key, "coop/x/alive/plant", "key is not under 'coop/run-01/'"),
    ],
)
def test_a_rejected_key_says_why_in_its_sentence(route, key, reason):
    """The sentence a user reads in the log (the kind alone is what the counters see)."""
    with pytest.raises(BusSchemaError) as info:
        route(RUN, key)
    assert (info.value.kind, info.value.key, info.value.reason) == ("wrong_key", str(key), reason)
    assert str(info.value) == f"{key}: {reason}"


@settings(derandomize=True, max_examples=300)
@given(key=st.text(max_size=80) | st.builds("coop/run-01/{}".format, st.text(max_size=40)))
def test_parse_arbitrary_keys_only_raise_schema_error(key):
    try:
        kind, robot = keys.parse(RUN, key)
    except BusSchemaError as error:
        assert error.kind == "wrong_key"
    else:
        assert kind in ("state", "torque", "diag", "truth", "end", "alive")


@pytest.mark.parametrize("value", ["a", "A-z_09", "x" * 64, "20250101T120000Z-0a1b2c3d"])
def test_check_name_accepts(value):
    assert check_name("run", value) == value
    assert check_name("robot", value) == value


@pytest.mark.parametrize(
    "value", ["", "x" * 65, "a/b", "a*", "a b", "a.b", "$x", "a#", "é", "left\n", 3, None, b"ab"]
)
@pytest.mark.parametrize("kind", ["run", "robot"])
def test_check_name_rejects(kind, value):
    with pytest.raises(BadNameError) as info:
        check_name(kind, value)
    error = info.value
    assert isinstance(error, ValueError) and isinstance(error, ConfigError)
    assert isinstance(error, CoopError)
    assert error.field == kind and error.value == value
    message = str(error)
    assert message.startswith(f"{kind} = ") and "letters, digits" in message
    assert message.count(". ") == 0 and message.endswith(".")  # one sentence


@pytest.mark.parametrize("value", ["alive", "truth", "end", "digest"])
def test_reserved_robot_names(value):
    check_name("run", value)  # fine as a run id: it is not the third chunk
    with pytest.raises(BadNameError, match="reserved") as info:
        check_name("robot", value)
    assert (info.value.field, info.value.value) == ("robot", value)


def test_check_name_unknown_kind_is_a_programming_error():
    with pytest.raises(ValueError) as info:
        check_name("robots", "left")
    assert str(info.value) == "kind must be 'run' or 'robot', got 'robots'"


def test_key_functions_check_names():
    with pytest.raises(BadNameError, match="^run = "):
        keys.state("a/b", "left")
    with pytest.raises(BadNameError, match="^robot = "):
        keys.torque(RUN, "*")
    with pytest.raises(BadNameError, match="^run = "):
        keys.truth("")
    with pytest.raises(BadNameError, match="^role = "):
        keys.alive(RUN, "agent")
    with pytest.raises(BadNameError, match="^robot = "):
        keys.alive(RUN, "agent/a/b")


def test_new_run_id_is_valid_and_unique():
    ids = {new_run_id() for _ in range(200)}
    assert len(ids) == 200
    for run in ids:
        assert check_name("run", run) == run
        assert keys.parse(run, keys.end(run)) == ("end", None)


def test_a_new_run_id_is_the_utc_second_and_32_random_bits(monkeypatch):
    """In UTC whatever the host's zone (here 5 h 30 min east of it), so that ids sort by start."""
    monkeypatch.setenv("TZ", "IST-5:30")  # a POSIX zone string: needs no tz database
    time.tzset()
    try:
        before = int(time.time())
        run = new_run_id()
        after = time.time()
    finally:
        monkeypatch.undo()
        time.tzset()
    stamp, random = run.split("-")
    assert re.fullmatch(r"\d{8}T\d{6}Z", stamp) and re.fullmatch(r"[0-9a-f]{8}", random), run
    # gmtime() reads C's time(), a coarse clock that may lag time.time() by a tick across a second
    assert before - 1 <= calendar.timegm(time.strptime(stamp, "%Y%m%dT%H%M%SZ")) <= after


def test_pid_key_is_per_robot_and_parses_back():
    run = "r1"
    key = keys.pid(run, "a465")
    assert key == "coop/r1/a465/pid"
    assert keys.parse(run, key) == (keys.PID, "a465")
    assert keys.pid(run, "a255") != key


def test_digest_keys_are_per_robot_and_run_wide():
    """An agent's check is its robot's (it knows no other), the dashboard's the run's."""
    assert keys.digest("r1", "a465") == "coop/r1/a465/digest"
    assert keys.run_digest("r1") == "coop/r1/digest"
    assert keys.digest("r1", "a255") not in (keys.digest("r1", "a465"), keys.run_digest("r1"))


def test_an_unknown_role_is_one_sentence_naming_it_and_the_roles():
    with pytest.raises(BadNameError) as info:
        keys.alive(RUN, "robot")
    assert str(info.value) == (
        "role = 'robot' is invalid: use 'plant', 'dashboard' or agent_role(robot), i.e. 'agent/<robot>'."
    )

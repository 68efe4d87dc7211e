"""Zenoh key expressions, all under a run namespace.

Every key starts with ``coop/<run>/`` so that several experiments can share one Zenoh
router side by side without hearing each other. The full table:

==========================================  =======================  ================
key                                         direction                message
==========================================  =======================  ================
``coop/<run>/<robot>/q``                    plant -> agent <robot>   StateMsg
``coop/<run>/<robot>/tau``                  agent <robot> -> plant   TorqueMsg
``coop/<run>/<robot>/diag``                 agent <robot> -> dash    DiagMsg
``coop/<run>/truth``                        plant -> dashboard       TruthMsg
``coop/<run>/end``                          plant -> everyone        EndMsg
``coop/<run>/<robot>/pid``                  plant asks agent         PidReply
``coop/<run>/<robot>/rejects``              plant asks agent         RejectsReply
``coop/<run>/<robot>/digest``               plant asks agent         DigestMsg (both ways)
``coop/<run>/digest``                       plant asks dashboard     DigestMsg (both ways)
``coop/<run>/alive/<role>``                 liveliness token         (none)
==========================================  =======================  ================

Who publishes, subscribes to, queries and watches which key is :mod:`bus_schema.topology`.

The state key carries joint positions only: the agents estimate velocities and forces
with their observers, and ``truth`` (the only key with velocities and contact forces)
goes to the dashboard, never to an agent.

Roles of liveliness tokens are ``"plant"``, ``"dashboard"`` and ``"agent/<robot>"``.

The two digest keys carry the start-up check (:mod:`bus_schema.digest`): the plant's query
holds what it runs for that role, the reply what the role runs. An agent's is its robot's
(it knows only its own part of the scenario); the dashboard's is run-wide (it draws every
robot), and every dashboard of the run answers on it.
"""

from __future__ import annotations

import re
import secrets
import time

from .errors import BusSchemaError, ConfigError

#: First chunk of every key, so a wildcard ``coop/**`` sees every experiment.
PREFIX = "coop"

# Kinds returned by parse(); the per-robot ones map to their key suffix.
STATE, TORQUE, DIAG, TRUTH, END, ALIVE = "state", "torque", "diag", "truth", "end", "alive"
PID, REJECTS = "pid", "rejects"
DIGEST, RUN_DIGEST = "digest", "run_digest"
_ROBOT_SUFFIX = {STATE: "q", TORQUE: "tau", DIAG: "diag", PID: "pid", REJECTS: "rejects", DIGEST: "digest"}
_SUFFIX_KIND = {suffix: kind for kind, suffix in _ROBOT_SUFFIX.items()}

#: The run of a key expression that matches every run id (access rules for any run).
ANY_RUN = "*"

#: Plain roles of liveliness tokens; agents use :func:`agent_role`.
PLANT_ROLE, DASHBOARD_ROLE = "plant", "dashboard"

# Letters, digits, '_' and '-' only: no '/', '*', '$', '?', '#' that Zenoh would read
# as a chunk separator or a wildcard, and nothing a file system would choke on either.
_NAME_RE = re.compile(r"[A-Za-z0-9_-]{1,64}")
# A robot called "alive" would put its keys inside the liveliness namespace.
_RESERVED_ROBOT_NAMES = frozenset({ALIVE, TRUTH, END, DIGEST})


class BadNameError(ConfigError, ValueError):
    """A run or robot name cannot be used as a key chunk.

    Attributes are those of :class:`bus_schema.errors.ConfigError`: ``field`` (``"run"`` or
    ``"robot"``), ``value`` and ``fix``.
    """


def check_name(kind: str, value: object) -> str:
    """Check that a run or robot name can be a chunk of a key expression.

    Args:
        kind: ``"run"`` or ``"robot"``, the field being checked.
        value: the name to check.

    Returns:
        The name, unchanged, so calls can be chained.

    Raises:
        BadNameError: the name is not 1 to 64 of ``[A-Za-z0-9_-]``, or is a reserved
            robot name.
    """
    if kind not in ("run", "robot"):
        raise ValueError(f"kind must be 'run' or 'robot', got {kind!r}")
    if not isinstance(value, str) or _NAME_RE.fullmatch(value) is None:
        raise BadNameError(kind, value, "use 1 to 64 characters among letters, digits, '_' and '-'.")
    if kind == "robot" and value in _RESERVED_ROBOT_NAMES:
        raise BadNameError(
            kind,
            value,
            f"names {sorted(_RESERVED_ROBOT_NAMES)} are reserved for run-wide keys, pick another robot name.",
        )
    return value


def new_run_id() -> str:
    """Make a fresh run id, e.g. ``"20250101T120000Z-3f9a1c0b"``.

    The UTC time makes ids sort by start time; 32 random bits from :mod:`secrets` make
    two runs started in the same second distinct.
    """
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    return check_name("run", f"{stamp}-{secrets.token_hex(4)}")


def _run(run: str) -> str:
    """``coop/<run>``; ``run`` may be :data:`ANY_RUN`, which makes a key expression for
    every run (to subscribe to or to allow, never to publish on)."""
    return f"{PREFIX}/{run if run == ANY_RUN else check_name('run', run)}"


def _robot_key(run: str, robot: str, kind: str) -> str:
    head = _run(run)
    return f"{head}/{check_name('robot', robot)}/{_ROBOT_SUFFIX[kind]}"


def state(run: str, robot: str) -> str:
    """Key of :class:`StateMsg`, plant -> agent of ``robot``: ``coop/<run>/<robot>/q``."""
    return _robot_key(run, robot, STATE)


def torque(run: str, robot: str) -> str:
    """Key of :class:`TorqueMsg`, agent -> plant: ``coop/<run>/<robot>/tau``."""
    return _robot_key(run, robot, TORQUE)


def diag(run: str, robot: str) -> str:
    """Key of :class:`DiagMsg`, agent -> dashboard: ``coop/<run>/<robot>/diag``."""
    return _robot_key(run, robot, DIAG)


def pid(run: str, robot: str) -> str:
    """Queryable of the agent of ``robot``, answering its process id: ``coop/<run>/<robot>/pid``.

    The plant asks once it sees the agent's liveliness token, for metrics.json; the reply is
    :class:`bus_schema.replies.PidReply`.
    """
    return _robot_key(run, robot, PID)


def rejects(run: str, robot: str) -> str:
    """Queryable of the agent of ``robot``, answering its rejection counts:
    ``coop/<run>/<robot>/rejects`` (reply :class:`bus_schema.replies.RejectsReply`)."""
    return _robot_key(run, robot, REJECTS)


def digest(run: str, robot: str) -> str:
    """Queryable of the agent of ``robot``, comparing what it runs with the plant's:
    ``coop/<run>/<robot>/digest`` (query payload and reply :class:`bus_schema.digest.DigestMsg`)."""
    return _robot_key(run, robot, DIGEST)


def run_digest(run: str) -> str:
    """Queryable of every dashboard of the run, the same check on the whole scenario:
    ``coop/<run>/digest``."""
    return f"{_run(run)}/{DIGEST}"


def truth(run: str) -> str:
    """Key of :class:`TruthMsg`, plant -> dashboard: ``coop/<run>/truth``."""
    return f"{_run(run)}/{TRUTH}"


def end(run: str) -> str:
    """Key of :class:`EndMsg`, plant -> everyone: ``coop/<run>/end``."""
    return f"{_run(run)}/{END}"


def agent_role(robot: str) -> str:
    """Liveliness role of the agent of ``robot``: ``"agent/<robot>"``."""
    return f"agent/{check_name('robot', robot)}"


def _check_role(role: object) -> str:
    if role in (PLANT_ROLE, DASHBOARD_ROLE):
        return role  # type: ignore[return-value]
    if isinstance(role, str) and role.startswith("agent/"):
        check_name("robot", role[len("agent/") :])
        return role
    raise BadNameError("role", role, "use 'plant', 'dashboard' or agent_role(robot), i.e. 'agent/<robot>'.")


def alive(run: str, role: str) -> str:
    """Liveliness token key of a process: ``coop/<run>/alive/<role>``.

    Args:
        run: run id.
        role: ``"plant"``, ``"dashboard"`` or ``"agent/<robot>"`` (see :func:`agent_role`).
    """
    return f"{_run(run)}/{ALIVE}/{_check_role(role)}"


def alive_all(run: str) -> str:
    """Key expression matching every liveliness token of a run: ``coop/<run>/alive/**``."""
    return f"{_run(run)}/{ALIVE}/**"


def _chunks(run: str, key: str) -> list[str]:
    """Chunks of ``key`` after ``coop/<run>/``, or BusSchemaError("wrong_key")."""
    head = f"{PREFIX}/{check_name('run', run)}/"
    if not isinstance(key, str) or not key.startswith(head):
        raise BusSchemaError(str(key), "wrong_key", f"key is not under {head!r}")
    return key[len(head) :].split("/")


def role_from_alive_key(run: str, key: str) -> str:
    """Role of a liveliness token key, the inverse of :func:`alive`.

    Raises:
        BusSchemaError: kind ``"wrong_key"`` if ``key`` is not a liveliness key of ``run``.
    """
    chunks = _chunks(run, key)
    role = "/".join(chunks[1:])
    if chunks[0] != ALIVE or len(chunks) < 2:
        raise BusSchemaError(key, "wrong_key", "key is not a liveliness token key")
    try:
        return _check_role(role)
    except BadNameError:
        raise BusSchemaError(key, "wrong_key", f"unknown liveliness role {role!r}") from None


def parse(run: str, key: str) -> tuple[str, str | None]:
    """Route a key: which message kind it carries, and for which robot.

    Returns:
        ``(kind, robot)`` with kind one of ``"state"``, ``"torque"``, ``"diag"``, ``"pid"``,
        ``"rejects"``, ``"digest"``, ``"run_digest"``, ``"truth"``, ``"end"``, ``"alive"``;
        ``robot`` is ``None`` for run-wide keys and
        for liveliness keys of the plant or dashboard.

    Raises:
        BusSchemaError: kind ``"wrong_key"`` for a key of another run or an unknown key.
    """
    chunks = _chunks(run, key)
    if chunks == [TRUTH]:
        return TRUTH, None
    if chunks == [END]:
        return END, None
    if chunks == [DIGEST]:
        return RUN_DIGEST, None
    if chunks[0] == ALIVE:
        role = role_from_alive_key(run, key)
        return ALIVE, role[len("agent/") :] if role.startswith("agent/") else None
    if len(chunks) == 2 and chunks[1] in _SUFFIX_KIND:
        robot = chunks[0]
        if _NAME_RE.fullmatch(robot) and robot not in _RESERVED_ROBOT_NAMES:
            return _SUFFIX_KIND[chunks[1]], robot
    raise BusSchemaError(key, "wrong_key", "unknown key")

"""Opening the Zenoh session of a role: from a config file, or from listen/connect endpoints.

Topology used by ``coop run`` (one host, no multicast)::

    plant      mode "router", listens on tcp/127.0.0.1:<port>
    agents     mode "client", connect to that endpoint
    dashboard  mode "client", connects to it
    launcher   mode "client", connects to it (progress bar only)

A router forwards between its clients, so every message goes through the plant's process
(in Zenoh's Rust threads, not in Python). Multicast scouting is off unless a config file
turns it on: on a shared machine it would join other people's experiments, and on
localhost it only adds start-up time.

Across hosts, give the plant ``--listen tcp/0.0.0.0:7447`` and every other role
``--connect tcp/<plant-host>:7447``, or one ``--zenoh-config FILE`` (json5) per role;
flags given on the command line override the file's entries.

With TLS (the config files of ``coop access --tls``, or ``coop run --tls``), every endpoint is
``tls/HOST:PORT``: the files allow no other protocol (``transport/link/protocols``), the files
they name must exist (checked here, with one sentence naming the file), and HOST must be one of
the names in the router's certificate (:mod:`coop.runtime.tls`).
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
from dataclasses import dataclass
from pathlib import Path

from coop.errors import ConfigError
from coop.runtime.tls import check_config_files, config_uses_tls

# zenoh is imported inside make_config() and open_session(): every command imports this
# module (through coop.options) and `coop --version`, `coop access` or `coop run --transport
# inproc` must not load zenoh, a heavy dependency, at all.

#: Modes a session may run in (Zenoh's own names).
SESSION_MODES = ("router", "peer", "client")
#: Retry period of a connect endpoint that is not up yet [ms]: a role started before the
#: plant finds it within this time once it listens (Zenoh's default starts at 1000 ms).
RETRY_PERIOD_MS = 100
#: ``ZENOH_RUNTIME`` for a latency-bound role (read once, when the process first opens a
#: session): one worker thread for the app pool, and the rx and acceptor pools handed over to
#: it, so fewer runtime threads compete for the cores with the control loop (issue 10).
LATENCY_RUNTIME = "(app: (worker_threads: 1), rx: (handover: app), acc: (handover: app))"


def _check_endpoint(flag: str, ep: object) -> str:
    # Zenoh's own error for "127.0.0.1:7447" is a long Rust chain; one sentence is better.
    if not isinstance(ep, str) or "/" not in ep or ep.startswith("/") or ep.endswith("/"):
        raise ConfigError(flag, ep, "write an endpoint as <protocol>/<address>, e.g. tcp/127.0.0.1:7447")
    return ep


def make_config(
    zenoh_config: str | None = None,
    listen=(),
    connect=(),
    mode: str | None = None,
    connect_timeout_s: float = 30.0,
    low_latency: bool = False,
):
    """A zenoh.Config for one role.

    Args:
        zenoh_config: path of a json5 config file, or None for an empty config.
        listen: endpoints to listen on, e.g. ``["tcp/127.0.0.1:7447"]``.
        connect: endpoints to connect to.
        mode: ``"router"``, ``"peer"`` or ``"client"``; default: the file's, else router
            when listening and client otherwise.
        connect_timeout_s: how long a connecting session waits for its peer to listen [s].
        low_latency: Zenoh's low-latency unicast transport, with QoS off (negotiated per
            link). Off for the roles: it gained nothing in a whole run here (loop 5.0 s
            without, 5.1 s with, short scenario), and a message larger than one batch
            (64 KiB), such as a hostile peer's, broke the links it was routed to (the
            hostile-input test's dashboard lost its link). bench_floor.py measures it.

    Raises:
        ConfigError: unreadable file, malformed endpoint, or neither file nor endpoints.
    """
    import zenoh  # on use: see the top of this module

    listen = [_check_endpoint("--listen", ep) for ep in listen]
    connect = [_check_endpoint("--connect", ep) for ep in connect]
    if zenoh_config:
        path = Path(zenoh_config)
        if not path.is_file():
            raise ConfigError("--zenoh-config", zenoh_config, "give an existing json5 file")
        try:
            conf = zenoh.Config.from_file(str(path))
        except Exception as e:  # zenoh raises ZError with the parser's message
            raise ConfigError("--zenoh-config", zenoh_config, f"fix the file ({e})") from None
        check_config_files(conf, f"--zenoh-config {zenoh_config}")
        if config_uses_tls(conf):
            for flag, eps in (("--listen", listen), ("--connect", connect)):
                for ep in eps:
                    if not ep.startswith("tls/"):
                        raise ConfigError(
                            flag, ep, f"{zenoh_config} allows TLS links only: write tls/{ep.split('/', 1)[1]}"
                        )
    else:
        if not listen and not connect:
            raise ConfigError(
                "--connect", None, "give --listen or --connect endpoints, or a --zenoh-config file"
            )
        conf = zenoh.Config()
        conf.insert_json5("scouting/multicast/enabled", "false")
        mode = mode or ("router" if listen else "client")
    if low_latency:
        conf.insert_json5("transport/unicast/lowlatency", "true")
        conf.insert_json5("transport/unicast/qos/enabled", "false")
    if mode:
        conf.insert_json5("mode", json.dumps(mode))
    if listen:
        conf.insert_json5("listen/endpoints", json.dumps(listen))
    if connect:
        conf.insert_json5("connect/endpoints", json.dumps(connect))
        # Start-order independence: a client's open() retries until the plant listens,
        # for at most connect_timeout_s, then fails (Zenoh's default fails at once).
        conf.insert_json5("connect/timeout_ms", json.dumps(round(connect_timeout_s * 1000)))
        conf.insert_json5(
            "connect/retry",
            json.dumps(
                {"period_init_ms": RETRY_PERIOD_MS, "period_max_ms": 1000, "period_increase_factor": 1.5}
            ),
        )
    return conf


@dataclass(frozen=True)
class Endpoints:
    """How a role reaches the bus: ``--zenoh-config``, ``--listen``, ``--connect``, ``--zenoh-mode``.

    Attributes:
        zenoh_config: path of a json5 config file, or None.
        listen: endpoints to listen on.
        connect: endpoints to connect to.
        mode: session mode, or None (the file's, else router if listening, else client).
    """

    zenoh_config: str | None = None
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    mode: str | None = None

    def check(self) -> None:
        """What :func:`make_config` refuses that needs no Zenoh: a malformed endpoint, a
        --zenoh-config that is not a file, or no way to the bus at all; ConfigError."""
        for flag, eps in (("--listen", self.listen), ("--connect", self.connect)):
            for ep in eps:
                _check_endpoint(flag, ep)
        if self.zenoh_config and not Path(self.zenoh_config).is_file():
            raise ConfigError("--zenoh-config", self.zenoh_config, "give an existing json5 file")
        if not (self.zenoh_config or self.listen or self.connect):
            raise ConfigError(
                "--connect", None, "give --listen or --connect endpoints, or a --zenoh-config file"
            )

    def config(self, connect_timeout_s: float = 30.0):
        """The zenoh.Config of these endpoints (:func:`make_config`)."""
        return make_config(self.zenoh_config, self.listen, self.connect, self.mode, connect_timeout_s)


@contextlib.contextmanager
def open_session(conf, latency_runtime: bool = True):
    """A Zenoh session that is always closed (a process with callback subscribers hangs
    at exit otherwise).

    ``latency_runtime``: give Zenoh's runtime :data:`LATENCY_RUNTIME` unless the environment
    says otherwise; it only acts at the first open of a process.
    """
    import zenoh  # on use: see the top of this module

    # Zenoh reads ZENOH_RUNTIME when its runtime starts, at the first open of the process; a
    # value the user set wins.
    if latency_runtime:
        os.environ.setdefault("ZENOH_RUNTIME", LATENCY_RUNTIME)
    try:
        session = zenoh.open(conf)
    except zenoh.ZError as e:  # not a signal's exception raised while open() waits
        message = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ConfigError("zenoh", message, open_error_fix(message, config_uses_tls(conf))) from None
    try:
        yield session
    finally:
        session.close()


def open_error_fix(message: str, tls: bool) -> str:
    """The advice that goes with Zenoh's error ``message`` from ``zenoh.open``.

    A connecting session that times out found nothing accepting it: no router there (yet, or
    any more once a run is over), refused credentials, or, with TLS, a failed handshake.
    Other errors are mostly a listen endpoint already taken.
    """
    if tls:  # a TLS handshake that fails looks like a timeout
        return (
            "check the endpoints and the config file; with TLS, the client's ca.pem must "
            "be the router's CA and the endpoint's host a name in router.pem"
        )
    if "Unable to connect" in message:
        return (
            "nothing accepted the connection in time: start the plant that listens there "
            "(a finished run's plant no longer does), raise --startup-timeout, or check the "
            "endpoint and the credentials"
        )
    return "check the endpoints and the config file (is the port free?)"


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port that was free a moment ago (the OS picks it) [port number].

    There is a short window in which another program could take it; the plant then fails
    to listen, with a clear error, rather than talking to a stranger.
    """
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def check_port(port: int, host: str = "127.0.0.1") -> None:
    """``coop run --port``: 0 (a free one) or a TCP port from 1 to 65535 that is free on
    ``host`` now; ConfigError otherwise (checked before the plant is started to listen there)."""
    if not 0 <= port <= 65535:
        raise ConfigError("--port", port, "give a TCP port from 1 to 65535, or leave it out for a free one")
    if port == 0:
        return
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as a listener: TIME_WAIT is no owner
        try:
            s.bind((host, port))
        except OSError as e:
            raise ConfigError(
                "--port", port, f"{host}:{port} cannot be listened on ({e.strerror}): give a free port"
            ) from None


def local_endpoint(port: int, protocol: str = "tcp") -> str:
    """``<protocol>/127.0.0.1:<port>`` (protocol ``"tcp"`` or ``"tls"``)."""
    return f"{protocol}/127.0.0.1:{port}"

"""TLS on the bus (coop/runtime/tls.py, coop access --tls, coop run --tls), with real Zenoh sessions.

The router is a session opened with the plant's generated config, listening on
tls/127.0.0.1:PORT; the clients use the generated configs, or a different CA, or plain TCP.
A refused client cannot open its session (Zenoh reports a connect timeout, since the TLS
handshake fails under it); each refusal comes with a control that shows the same path
carrying every message for the client that trusts the run's CA.
"""

from __future__ import annotations

import json
import os
import socket
import stat
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from bus_schema import StateMsg, keys
from coop.errors import ConfigError
from coop.results import rundir
from coop.runtime.access import PLANT_USER, agent_user, client_config, write_access_files
from coop.runtime.session import free_port, local_endpoint, make_config
from coop.runtime.tls import DEFAULT_HOSTS, write_ca
from coop.scenario import load_scenario
from coop.scenarios import resolve_scenario_path
from tests.processes import HANG_GUARD_S, SampleCounter, cli

N = 200  # messages per attempt
MARKER = b"coop-tls-plaintext-marker-0123456789"


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(resolve_scenario_path("short"))


def open_client(conf_file, ep: str):
    """A client session, or None if it could not connect (refused, or untrusted router).

    Only Zenoh's own error counts (zenoh.ZError: "Unable to connect ... Timeout!"); a bad file
    (ConfigError from make_config) or any other exception is raised, not taken for a refusal.
    test_open_client_connects_with_the_runs_files is its positive control."""
    import zenoh

    config = make_config(str(conf_file), connect=[ep], connect_timeout_s=1.5)
    try:
        return zenoh.open(config)
    except zenoh.ZError:
        return None


def write_json(path: Path, conf: dict) -> Path:
    path.write_text(json.dumps(conf))
    return path


def password_of(files, user: str) -> str:
    return dict(ln.split(":", 1) for ln in files.credentials.read_text().split())[user]


@pytest.fixture
def bus(tmp_path, scenario):
    """(run, files, port, router session on tls/127.0.0.1:port with the plant's config)."""
    import zenoh

    run, port = keys.new_run_id(), free_port()
    files = write_access_files(scenario, tmp_path / "access", run, DEFAULT_HOSTS)
    router = zenoh.open(make_config(str(files.config_of(PLANT_USER)), listen=[local_endpoint(port, "tls")]))
    yield run, files, port, router
    router.close()


def states_received(router, session, run: str, payload: bytes | None = None) -> int:
    """How many of N states of a465 put by the router reach ``session``'s subscriber."""
    got = SampleCounter()
    sub = session.declare_subscriber(keys.state(run, "a465"), got)
    time.sleep(0.3)
    msg = payload or StateMsg(seq=0, sim_time_s=0.0, q=np.zeros(3)).encode()
    for _ in range(N):
        router.put(keys.state(run, "a465"), msg)
    deadline = time.monotonic() + 3
    while got.n < N and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.2)
    sub.undeclare()
    return got.n


def test_tls_files_are_private_and_the_certificate_names_the_hosts(tmp_path):
    from cryptography import x509

    p = cli(
        "access",
        "--scenario",
        "short",
        "--out",
        str(tmp_path / "a"),
        "--tls-host",
        "plant.lab",
        "--tls-host",
        "10.77.0.1",
    )
    assert p.returncode == 0, p.stderr
    d = tmp_path / "a"
    for name in ("ca.key", "router.key", "credentials.txt", "plant.json5", "agent-a465.json5"):
        assert stat.S_IMODE((d / name).stat().st_mode) == 0o600, name
    ca = x509.load_pem_x509_certificate((d / "ca.pem").read_bytes())
    cert = x509.load_pem_x509_certificate((d / "router.pem").read_bytes())
    cert.verify_directly_issued_by(ca)
    san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert set(san.get_values_for_type(x509.DNSName)) == {"localhost", "plant.lab"}
    assert {str(ip) for ip in san.get_values_for_type(x509.IPAddress)} == {"127.0.0.1", "10.77.0.1"}
    assert ca.extensions.get_extension_for_class(x509.BasicConstraints).value.ca
    router = json.loads((d / "plant.json5").read_text())["transport"]["link"]
    assert router == {
        "protocols": ["tls"],
        "tls": {"listen_certificate": str(d / "router.pem"), "listen_private_key": str(d / "router.key")},
    }
    for client in ("agent-a465", "agent-a255", "dashboard"):
        link = json.loads((d / f"{client}.json5").read_text())["transport"]["link"]
        assert link == {"protocols": ["tls"], "tls": {"root_ca_certificate": str(d / "ca.pem")}}
    assert "ca.key" in p.stdout and "tls/" in p.stdout
    # Without --tls: no certificates, plain configs (the files of test_access_control).
    plain = cli("access", "--scenario", "short", "--out", str(tmp_path / "b"))
    assert plain.returncode == 0 and not (tmp_path / "b" / "ca.pem").exists()
    assert "link" not in json.loads((tmp_path / "b" / "plant.json5").read_text())["transport"]


def test_open_client_connects_with_the_runs_files(bus):
    """Positive control of open_client: every client file of a TLS run (run's CA, own
    credentials) connects over tls/ to this router, with the same helper that returns None for
    the refusals below."""
    run, files, port, router = bus
    for user in [u for u in files.configs if u != PLANT_USER]:
        s = open_client(files.config_of(user), local_endpoint(port, "tls"))
        assert s is not None, user
        try:
            assert str(router.info.zid()) in {str(z) for z in s.info.routers_zid()}, user
        finally:
            s.close()


def test_only_a_client_that_trusts_the_runs_ca_gets_data(bus, tmp_path):
    run, files, port, router = bus
    ep = local_endpoint(port, "tls")
    user = agent_user("a465")
    other_ca, _ = write_ca(tmp_path, "a stranger's CA")
    untrusting = write_json(
        tmp_path / "other-ca.json5", client_config(user, password_of(files, user), other_ca)
    )
    plain = write_json(tmp_path / "plain.json5", client_config(user, password_of(files, user)))
    received = {}
    for name, conf, endpoint in (
        ("other CA", untrusting, ep),
        ("plain tcp to the TLS port", plain, f"tcp/127.0.0.1:{port}"),
    ):
        s = open_client(conf, endpoint)
        received[name] = None if s is None else states_received(router, s, run)
        if s is not None:
            s.close()
    # Control: the run's own file (trusts ca.pem, right credentials) gets every message.
    s = open_client(files.config_of(user), ep)
    assert s is not None
    received["run's CA"] = states_received(router, s, run)
    s.close()
    print("received of", N, received)
    assert received == {"other CA": None, "plain tcp to the TLS port": None, "run's CA": N}


def test_the_router_certificate_must_name_the_endpoint_host(tmp_path, scenario):
    """A certificate for plant.lab only does not pass for tls/127.0.0.1 (the client checks
    the subjectAltName against the endpoint's host)."""
    import zenoh

    run, port = keys.new_run_id(), free_port()
    files = write_access_files(scenario, tmp_path / "acc", run, ["plant.lab"])
    router = zenoh.open(make_config(str(files.config_of(PLANT_USER)), listen=[local_endpoint(port, "tls")]))
    try:
        assert open_client(files.config_of(agent_user("a465")), local_endpoint(port, "tls")) is None
    finally:
        router.close()


class Tap:
    """A TCP forwarder from a free port to ``port`` that keeps every byte it forwards."""

    def __init__(self, port: int):
        self.seen = bytearray()
        self.lock = threading.Lock()
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.target = port
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            up = socket.create_connection(("127.0.0.1", self.target))
            for a, b in ((conn, up), (up, conn)):
                threading.Thread(target=self._pump, args=(a, b), daemon=True).start()

    def _pump(self, src, dst) -> None:
        try:
            while data := src.recv(65536):
                with self.lock:
                    self.seen += data
                dst.sendall(data)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass

    def close(self) -> None:
        self.server.close()


@pytest.mark.parametrize("use_tls", [True, False], ids=["tls", "tcp"])
def test_payloads_are_encrypted_on_the_wire(tmp_path, scenario, use_tls):
    """Through a tap between client and router: the payload's bytes and the user name
    appear on a tcp/ link and never on a tls/ one; the password on neither."""
    import zenoh

    run, port = keys.new_run_id(), free_port()
    files = write_access_files(scenario, tmp_path / "acc", run, DEFAULT_HOSTS if use_tls else None)
    proto = "tls" if use_tls else "tcp"
    router = zenoh.open(make_config(str(files.config_of(PLANT_USER)), listen=[local_endpoint(port, proto)]))
    tap = Tap(port)
    try:
        s = open_client(files.config_of(agent_user("a465")), local_endpoint(tap.port, proto))
        assert s is not None
        assert states_received(router, s, run, payload=MARKER) == N
        s.close()
    finally:
        tap.close()
        router.close()
    with tap.lock:
        wire = bytes(tap.seen)
    user = agent_user("a465")
    password = password_of(files, user).encode()
    assert len(wire) > N * len(MARKER)
    # usrpwd answers a challenge with an HMAC: the password never crosses, even on tcp/;
    # the user name and the payloads do, unless the link is TLS.
    seen = (MARKER in wire, user.encode() in wire, password in wire)
    print(proto, len(wire), "bytes on the wire; marker, user, password seen:", seen)
    assert seen == ((False, False, False) if use_tls else (True, True, False))


def test_bad_tls_files_stop_with_one_sentence(tmp_path, scenario):
    files = write_access_files(scenario, tmp_path / "acc", keys.new_run_id(), DEFAULT_HOSTS)
    conf = json.loads(files.config_of(agent_user("a465")).read_text())
    conf["transport"]["link"]["tls"]["root_ca_certificate"] = str(tmp_path / "missing" / "ca.pem")
    missing = write_json(tmp_path / "missing.json5", conf)
    (tmp_path / "junk.pem").write_text("not a certificate\n")
    conf["transport"]["link"]["tls"]["root_ca_certificate"] = str(tmp_path / "junk.pem")
    junk = write_json(tmp_path / "junk.json5", conf)
    with pytest.raises(ConfigError, match="missing/ca.pem"):
        make_config(str(missing), connect=["tls/127.0.0.1:7447"])
    with pytest.raises(ConfigError, match="no PEM"):
        make_config(str(junk), connect=["tls/127.0.0.1:7447"])
    with pytest.raises(ConfigError, match="TLS links only"):  # tcp/ with a TLS-only config
        make_config(str(files.config_of(PLANT_USER)), listen=["tcp/127.0.0.1:7447"])
    os.remove(files.tls.router_key)
    p = cli(
        "plant",
        "--run",
        "r1",
        "--scenario",
        "short",
        "--zenoh-config",
        str(files.config_of(PLANT_USER)),
        "--listen",
        "tls/127.0.0.1:7447",
        "--out",
        str(tmp_path / "run"),
        timeout=HANG_GUARD_S,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and str(files.tls.router_key) in p.stderr
    p = cli(
        "agent",
        "--run",
        "r1",
        "--scenario",
        "short",
        "--robot",
        "a465",
        "--zenoh-config",
        str(missing),
        "--connect",
        "tls/127.0.0.1:7447",
        timeout=HANG_GUARD_S,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "ca.pem" in p.stderr


def test_a_lockstep_run_over_tls_equals_the_in_process_run(tmp_path):
    """`coop run --tls` (short, lockstep, 1 s): every role over tls/ with credentials and
    access control, and truth.npz bit-identical to the in-process run of the same second."""
    from coop.launch.inproc import run_inproc

    out = tmp_path / "tls"
    p = cli(
        "run",
        "--scenario",
        "short",
        "--tls",
        "--duration",
        "1",
        "--no-dashboard",
        "--out",
        str(out),
        "--no-progress",
        timeout=HANG_GUARD_S,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert rundir.read_metrics(out)["steps"] == 1000
    run_inproc(load_scenario(out / rundir.SCENARIO), tmp_path / "inproc", stop_after_s=1.0)
    a, b = rundir.read_truth(tmp_path / "inproc"), rundir.read_truth(out)
    assert a.keys() == b.keys()
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []

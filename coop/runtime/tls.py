"""TLS for the bus: a private CA, the router's certificate, and the config entries that use them.

With TLS on (``coop access --tls``, ``coop run --tls``), the plant's router listens on
``tls/HOST:PORT`` with ``router.pem`` / ``router.key``, and every client connects to
``tls/HOST:PORT`` trusting ``ca.pem`` only for this CA (Zenoh's client also keeps the public
WebPKI roots, which never sign a certificate for our host names). The client checks that
the router's certificate was signed by the CA and that the host of its endpoint is one of
the certificate's subjectAltNames (``verify_name_on_connect``, Zenoh's default): so a client
given ``tls/127.0.0.1:7447`` needs 127.0.0.1 in the certificate, one given
``tls/plant.lab:7447`` needs ``plant.lab``.

Files written by :func:`write_tls_files` (keys mode 0600):

- ``ca.pem``: the CA's certificate; every host needs a copy (it is public);
- ``ca.key``: the CA's private key; needed only to sign a new router certificate, so it stays
  off the robots (best: offline);
- ``router.pem``, ``router.key``: the router's certificate (subjectAltName: the host names and
  IPs given) and private key; only on the plant's host.

Keys are ECDSA P-256 (PKCS#8 PEM), certificates valid for :data:`VALID_DAYS` days. Sessions
keep user/password authentication and the access-control rules on top of TLS: TLS only
authenticates the router to the clients and encrypts the links.

Config keys (Zenoh 1.x, ``transport/link``): ``protocols: ["tls"]`` (the session neither
listens nor connects with anything else, so a mistaken ``tcp/`` endpoint fails instead of
running in clear), ``tls/listen_certificate``, ``tls/listen_private_key`` (router),
``tls/root_ca_certificate`` (clients).
"""

from __future__ import annotations

import datetime
import ipaddress
import json
import os
from dataclasses import dataclass
from pathlib import Path

from coop.errors import ConfigError

# cryptography is imported inside the functions that make keys and certificates: only
# `--tls` and `coop access --tls` need it, and every role imports this module at start-up.

CA_CERT, CA_KEY = "ca.pem", "ca.key"
ROUTER_CERT, ROUTER_KEY = "router.pem", "router.key"
#: subjectAltNames of the router's certificate when no --tls-host is given.
DEFAULT_HOSTS = ("localhost", "127.0.0.1")
#: Validity of the generated certificates [days].
VALID_DAYS = 825
#: The config keys (under ``transport/link/tls``) that name a file, and who uses them.
FILE_KEYS = (
    "root_ca_certificate",
    "listen_certificate",
    "listen_private_key",
    "connect_certificate",
    "connect_private_key",
)


@dataclass(frozen=True)
class TlsFiles:
    """Paths written by :func:`write_tls_files`."""

    ca_cert: Path
    ca_key: Path
    router_cert: Path
    router_key: Path
    hosts: tuple


def _write(path: Path, data: bytes, mode: int) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, mode)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.chmod(path, mode)  # an existing file keeps its mode through O_CREAT


def _san(host: str):
    from cryptography import x509

    try:
        return x509.IPAddress(ipaddress.ip_address(host))
    except ValueError:
        return x509.DNSName(host)


def check_hosts(hosts) -> tuple:
    """The host names / IPs for the router's certificate, checked (one sentence if not)."""
    out = []
    for h in hosts:
        ok = isinstance(h, str) and h and all(c.isalnum() or c in ".-:" for c in h)
        if not ok or h.startswith(("-", ".")):
            raise ConfigError(
                "--tls-host",
                h,
                "give a host name (e.g. plant.lab) or an IP "
                "address (e.g. 10.0.0.5) as it appears in the "
                "clients' --connect tls/HOST:PORT",
            )
        if h not in out:
            out.append(h)
    return tuple(out)


def _name(common_name: str):
    from cryptography import x509
    from cryptography.x509.oid import NameOID

    return x509.Name(
        [
            x509.NameAttribute(NameOID.ORGANIZATION_NAME, "coop"),
            x509.NameAttribute(NameOID.COMMON_NAME, common_name),
        ]
    )


def make_ca(common_name: str = "coop run CA"):
    """A self-signed CA: (certificate, private key) as cryptography objects."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes
    from cryptography.hazmat.primitives.asymmetric import ec

    key = ec.generate_private_key(ec.SECP256R1())
    now = datetime.datetime.now(datetime.UTC)
    name = _name(common_name)
    cert = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=VALID_DAYS))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=False,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=True,
                crl_sign=True,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(key.public_key()), critical=False)
        .sign(key, hashes.SHA256())
    )
    return cert, key


def make_server_cert(ca_cert, ca_key, hosts, common_name: str = "coop plant router"):
    """A server certificate for ``hosts`` (subjectAltName) signed by the CA: (cert, key)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import ExtendedKeyUsageOID

    hosts = check_hosts(hosts)
    key = ec.generate_private_key(ec.SECP256R1())
    now = datetime.datetime.now(datetime.UTC)
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(common_name))
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=VALID_DAYS))
        .add_extension(x509.SubjectAlternativeName([_san(h) for h in hosts]), critical=False)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=True,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=False,
                crl_sign=False,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH]), critical=False)
        .add_extension(
            x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()), critical=False
        )
        .sign(ca_key, hashes.SHA256())
    )
    return cert, key


def _pem_cert(cert) -> bytes:
    from cryptography.hazmat.primitives import serialization

    return cert.public_bytes(serialization.Encoding.PEM)


def _pem_key(key) -> bytes:
    from cryptography.hazmat.primitives import serialization

    return key.private_bytes(
        serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption()
    )


def write_ca(out_dir, common_name: str = "coop run CA") -> tuple[Path, Path]:
    """Write a new CA (``ca.pem``, ``ca.key`` 0600) into ``out_dir``; returns both paths."""
    cert, key = make_ca(common_name)
    out = Path(out_dir)
    _write(out / CA_CERT, _pem_cert(cert), 0o644)
    _write(out / CA_KEY, _pem_key(key), 0o600)
    return out / CA_CERT, out / CA_KEY


def write_tls_files(out_dir, hosts=DEFAULT_HOSTS) -> TlsFiles:
    """Write a new CA and the router's certificate for ``hosts`` into ``out_dir``.

    Args:
        out_dir: an existing directory (the access files' one).
        hosts: the router's host names and IPs, as the clients write them in their
            ``--connect tls/HOST:PORT``.

    Returns:
        The paths (:class:`TlsFiles`), absolute.
    """
    hosts = check_hosts(hosts)
    out = Path(out_dir).resolve()
    ca_cert, ca_key = make_ca()
    cert, key = make_server_cert(ca_cert, ca_key, hosts)
    files = TlsFiles(out / CA_CERT, out / CA_KEY, out / ROUTER_CERT, out / ROUTER_KEY, hosts)
    _write(files.ca_cert, _pem_cert(ca_cert), 0o644)
    _write(files.ca_key, _pem_key(ca_key), 0o600)
    _write(files.router_cert, _pem_cert(cert), 0o644)
    _write(files.router_key, _pem_key(key), 0o600)
    return files


def router_link(files: TlsFiles) -> dict:
    """The router's ``transport/link`` section: TLS only, with its certificate and key."""
    return {
        "protocols": ["tls"],
        "tls": {"listen_certificate": str(files.router_cert), "listen_private_key": str(files.router_key)},
    }


def client_link(ca_cert: Path) -> dict:
    """A client's ``transport/link`` section: TLS only, trusting ``ca_cert``."""
    return {"protocols": ["tls"], "tls": {"root_ca_certificate": str(ca_cert)}}


def _get(conf, key: str):
    try:
        return json.loads(conf.get_json(key))
    except Exception:  # not set / not a key of this version
        return None


def check_config_files(conf, source: str) -> None:
    """Every file a config's ``transport/link/tls`` names exists and holds PEM text.

    Zenoh would report a missing one only when the link opens, as a chain of Rust errors
    (or, for a client, as a connect timeout); this says which file and what to do.

    Raises:
        ConfigError: naming the config key, the file, and the fix.
    """
    for name in FILE_KEYS:
        value = _get(conf, f"transport/link/tls/{name}")
        if value is None:
            continue
        field = f"{source}: transport/link/tls/{name}"
        hint = (
            "copy the run's ca.pem (from `coop access --tls`) to this host and point "
            "root_ca_certificate at it"
            if name == "root_ca_certificate"
            else "give the path of the PEM file `coop access --tls` wrote (router.pem / "
            "router.key on the plant's host), or regenerate them"
        )
        try:
            with open(value, "rb") as f:
                text = f.read(1 << 20)
        except OSError as e:
            raise ConfigError(field, value, f"the file cannot be read ({e.strerror}): {hint}") from None
        if b"-----BEGIN " not in text:
            raise ConfigError(field, value, f"the file holds no PEM block: {hint}")


def config_uses_tls(conf) -> bool:
    """True if the config restricts its links to TLS (as the files of --tls do)."""
    return _get(conf, "transport/link/protocols") == ["tls"]

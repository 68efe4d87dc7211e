"""The command line of the bus's security: ``coop access``, and ``coop run --access-control``,
``--tls`` and the ``--net-*`` flags (the files and rules themselves are :mod:`coop.runtime.access`)."""

from __future__ import annotations

import argparse

from coop.cli.args import add_net_arguments
from coop.runtime import tls as tls_files
from coop.runtime.access import write_access_files
from coop.scenario.overrides import ScenarioOptions, load_with_overrides


def add_access_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``coop access``."""
    p.add_argument(
        "--scenario",
        default="paper",
        help="name of a bundled scenario (paper, short, three, ...) or path to a TOML file (default: paper)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="directory to write the files into")
    p.add_argument(
        "--run", default="*", metavar="RUN_ID", help="run id the rules allow (default '*': any run id)"
    )
    p.add_argument(
        "--tls",
        action="store_true",
        help="also write a private CA (ca.pem, ca.key) and the router's certificate "
        "(router.pem, router.key); the configs then use tls/ links only",
    )
    p.add_argument(
        "--tls-host",
        action="append",
        default=[],
        metavar="HOST",
        help="a host name or IP of the plant's host that clients connect to, added "
        "to the certificate's localhost and 127.0.0.1 (repeatable; implies --tls)",
    )


def tls_hosts_of(tls: bool, tls_host: list[str]) -> tuple | None:
    """The router certificate's hosts from ``--tls``/``--tls-host``; None without TLS."""
    extra = list(tls_host)
    if not (tls or extra):
        return None
    return tls_files.check_hosts([*tls_files.DEFAULT_HOSTS, *extra])


def cmd_access(args) -> int:
    """Entry point of ``coop access``: write the files and say how to use them."""
    scenario = load_with_overrides(ScenarioOptions(scenario=args.scenario))
    files = write_access_files(scenario, args.out, args.run, tls_hosts_of(args.tls, args.tls_host))
    print(f"credentials and configs for run {args.run} of {scenario.name!r} in {files.directory}:")
    for user, path in files.configs.items():
        print(f"  {user:<16} --zenoh-config {path}")
    print(f"  (the router's dictionary: {files.credentials}; keep these files private)")
    if files.tls is not None:
        t = files.tls
        print(
            f"TLS: endpoints are tls/HOST:PORT, HOST one of {', '.join(t.hosts)} "
            f"(the router's certificate {t.router_cert.name}, key {t.router_key.name});"
        )
        print(
            f"  copy {t.ca_cert} to every client host (the configs name it by this path), "
            f"and keep {t.ca_key} off the robots"
        )
    return 0


def main_parser(sub) -> None:
    """Register ``coop access`` on the subparsers of the ``coop`` command."""
    p = sub.add_parser("access", help="write Zenoh credentials and access-control configs")
    add_access_arguments(p)
    p.set_defaults(func=cmd_access)


def add_security_parsers(sub) -> None:
    """Register ``coop access``, ``coop run --access-control`` and ``--tls``, and the
    network-fault flags (:mod:`coop.runtime.netfault`) of ``coop run``, ``coop plant`` and
    ``coop agent``."""
    main_parser(sub)
    run = sub.choices["run"]
    run.add_argument(
        "--access-control",
        action="store_true",
        help="zenoh: per-role credentials and access-control rules (coop/runtime/access.py), "
        "generated in a private temporary directory for this run",
    )
    run.add_argument(
        "--tls",
        action="store_true",
        help="zenoh: encrypt the bus with TLS (tls/127.0.0.1:PORT, a CA and a router "
        "certificate made for this run, coop/runtime/tls.py); implies --access-control",
    )
    for name in ("run", "plant", "agent"):
        add_net_arguments(sub.choices[name])

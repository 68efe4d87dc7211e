"""The command line of the bus's security: ``coop access``, and ``coop run --access-control``,
``--tls`` and the ``--net-*`` flags (the files and rules themselves are :mod:`coop.access`)."""

from __future__ import annotations

import argparse
from dataclasses import dataclass

from coop import tls as tls_files
from coop.access import DASHBOARD_USER, AccessFiles, role_user, write_access_files


def add_access_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of ``coop access``."""
    p.add_argument("--scenario", default="paper",
                   help="name of a bundled scenario (paper, short, three, ...) or path to a TOML file "
                        "(default: paper)")
    p.add_argument("--out", required=True, metavar="DIR", help="directory to write the files into")
    p.add_argument("--run", default="*", metavar="RUN_ID",
                   help="run id the rules allow (default '*': any run id)")
    p.add_argument("--tls", action="store_true",
                   help="also write a private CA (ca.pem, ca.key) and the router's certificate "
                        "(router.pem, router.key); the configs then use tls/ links only")
    p.add_argument("--tls-host", action="append", default=[], metavar="HOST",
                   help="a host name or IP of the plant's host that clients connect to, added "
                        "to the certificate's localhost and 127.0.0.1 (repeatable; implies --tls)")


def tls_hosts_of(args) -> tuple | None:
    """The router certificate's hosts from ``--tls``/``--tls-host``; None without TLS."""
    extra = list(getattr(args, "tls_host", []) or [])
    if not (getattr(args, "tls", False) or extra):
        return None
    return tls_files.check_hosts([*tls_files.DEFAULT_HOSTS, *extra])


def cmd_access(args) -> int:
    """Entry point of ``coop access``: write the files and say how to use them."""
    from coop.cli import load_with_overrides

    scenario = load_with_overrides(args)
    files = write_access_files(scenario, args.out, args.run, tls_hosts_of(args))
    print(f"credentials and configs for run {args.run} of {scenario.name!r} in {files.directory}:")
    for user, path in files.configs.items():
        print(f"  {user:<16} --zenoh-config {path}")
    print(f"  (the router's dictionary: {files.credentials}; keep these files private)")
    if files.tls is not None:
        t = files.tls
        print(f"TLS: endpoints are tls/HOST:PORT, HOST one of {', '.join(t.hosts)} "
              f"(the router's certificate {t.router_cert.name}, key {t.router_key.name});")
        print(f"  copy {t.ca_cert} to every client host (the configs name it by this path), "
              f"and keep {t.ca_key} off the robots")
    return 0


def main_parser(sub) -> None:
    """Register ``coop access`` on the subparsers of the ``coop`` command."""
    p = sub.add_parser("access", help="write Zenoh credentials and access-control configs")
    add_access_arguments(p)
    p.set_defaults(func=cmd_access)


def add_security_parsers(sub) -> None:
    """Register ``coop access``, ``coop run --access-control`` and ``--tls``, and the
    network-fault flags (:mod:`coop.netfault`) of ``coop run``, ``coop plant`` and
    ``coop agent``."""
    from coop.netfault import add_net_arguments

    main_parser(sub)
    run = sub.choices["run"]
    run.add_argument("--access-control", action="store_true",
                     help="zenoh: per-role credentials and access-control rules (coop/access.py), "
                          "generated in a private temporary directory for this run")
    run.add_argument("--tls", action="store_true",
                     help="zenoh: encrypt the bus with TLS (tls/127.0.0.1:PORT, a CA and a router "
                          "certificate made for this run, coop/tls.py); implies --access-control")
    for name in ("run", "plant", "agent"):
        add_net_arguments(sub.choices[name])


@dataclass
class RunAccess:
    """The access files of one ``coop run --access-control``, in a temporary directory."""

    files: AccessFiles

    @property
    def launcher_config(self) -> str:
        """The launcher only reads the truth (progress bar): it uses the dashboard's user."""
        return str(self.files.config_of(DASHBOARD_USER))

    def remove(self) -> None:
        import shutil

        shutil.rmtree(self.files.directory, ignore_errors=True)


def run_uses_tls(args) -> bool:
    """``coop run --tls``: the launcher's endpoint is then ``tls/127.0.0.1:PORT``."""
    return bool(getattr(args, "tls", False))


def secure_role_commands(cmds: dict, scenario, run: str, args) -> tuple[dict, RunAccess | None]:
    """Add ``--zenoh-config`` (``--access-control``, ``--tls``) and the ``--net-*`` flags to the
    launcher's role commands (``{"plant": argv, "agent <R>": argv, "dashboard": argv}``).

    Returns the new commands and the :class:`RunAccess` (None without --access-control);
    the caller removes its directory once the children have exited.
    """
    import tempfile

    from coop.netfault import net_argv

    net = net_argv(args)  # ConfigError before anything starts
    out = {name: list(cmd) + (net if name == "plant" or name.startswith("agent ") else [])
           for name, cmd in cmds.items()}
    if not (getattr(args, "access_control", False) or run_uses_tls(args)):
        return out, None
    hosts = tls_files.DEFAULT_HOSTS if run_uses_tls(args) else None  # the roles are local
    access = RunAccess(write_access_files(scenario, tempfile.mkdtemp(prefix="coop-access-"), run,
                                          hosts))
    for name in out:
        out[name] += ["--zenoh-config", str(access.files.config_of(role_user(name)))]
    return out, access

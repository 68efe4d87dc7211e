"""Multi-host over network namespaces: plant, each agent and the dashboard on their own "host".

Each role runs in its own network namespace (``ip netns``) with one veth link to a bridge,
which lives in a namespace of its own so that the host's network is never touched; the
roles talk over Zenoh on 10.77.0.0/24 with explicit endpoints (the plant listens on its
address, the others connect to it). The test creates and removes every namespace itself;
it skips, saying why, without root or without ``ip netns``.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bus_schema import keys
from coop.results import rundir
from tests.processes import ENV, HANG_GUARD_S, ROLE_WAIT

SUBNET = "10.77.0"
PORT = 7447


def _ip(*argv: str) -> None:
    subprocess.run(["ip", *argv], check=True, capture_output=True, text=True, timeout=10)


@contextlib.contextmanager
def hosts(names):
    """One namespace per name, all bridged; yields name -> (namespace, IPv4 address)."""
    if shutil.which("ip") is None:
        pytest.skip("no `ip` command (iproute2) on this machine")
    if os.geteuid() != 0:
        pytest.skip("network namespaces need root (CAP_NET_ADMIN); run the tests as root")
    tag = secrets.token_hex(2)
    bridge_ns = f"coop-{tag}-br"
    made: list[str] = []
    try:
        try:
            _ip("netns", "add", bridge_ns)
        except subprocess.CalledProcessError as e:
            pytest.skip(f"cannot create a network namespace here: {e.stderr.strip()}")
        made.append(bridge_ns)
        _ip("-n", bridge_ns, "link", "add", "br0", "type", "bridge")
        _ip("-n", bridge_ns, "link", "set", "br0", "up")
        out = {}
        for i, name in enumerate(names):
            ns, here, there = f"coop-{tag}-{name}", f"c{tag}h{i}", f"c{tag}b{i}"
            _ip("netns", "add", ns)
            made.append(ns)
            _ip("link", "add", here, "type", "veth", "peer", "name", there)
            _ip("link", "set", here, "netns", ns)
            _ip("link", "set", there, "netns", bridge_ns)
            _ip("-n", bridge_ns, "link", "set", there, "master", "br0")
            _ip("-n", bridge_ns, "link", "set", there, "up")
            addr = f"{SUBNET}.{i + 1}"
            _ip("-n", ns, "addr", "add", f"{addr}/24", "dev", here)
            _ip("-n", ns, "link", "set", here, "up")
            _ip("-n", ns, "link", "set", "lo", "up")
            out[name] = (ns, addr)
        yield out
    finally:
        for ns in reversed(made):  # deleting a namespace deletes its veth ends too
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=10)


def in_ns(ns: str, *argv: str) -> subprocess.Popen:
    return subprocess.Popen(
        ["ip", "netns", "exec", ns, sys.executable, "-m", "coop.cli", *argv],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_lockstep_across_namespaces_equals_localhost(tmp_path):
    from coop.launch.inproc import run_inproc
    from coop.scenario import load_scenario

    duration = "1.0"
    with hosts(["plant", "a465", "a255", "dash"]) as h:
        run = keys.new_run_id()
        plant_ep = f"tcp/{h['plant'][1]}:{PORT}"
        common = ["--run", run, "--scenario", "short", "--startup-timeout", ROLE_WAIT]
        procs = {
            "plant": in_ns(
                h["plant"][0],
                "plant",
                *common,
                "--listen",
                plant_ep,
                "--duration",
                duration,
                "--out",
                str(tmp_path / "ns"),
                "--await-dashboard",  # the dashboard must see every truth from k = 0
                ROLE_WAIT,
            )
        }
        for r in ("a465", "a255"):
            procs[r] = in_ns(h[r][0], "agent", *common, "--robot", r, "--connect", plant_ep)
        procs["dash"] = in_ns(
            h["dash"][0],
            "dashboard",
            *common,
            "--connect",
            plant_ep,
            "--out",
            str(tmp_path / "dash"),
            "--viewer",
            "none",
        )
        logs = {}
        for name, p in procs.items():
            try:
                out, err = p.communicate(timeout=HANG_GUARD_S)
            except subprocess.TimeoutExpired:
                p.kill()
                out, err = p.communicate()
            logs[name] = (p.returncode, out + err)
        # A role's session can only reach the plant's address over the bridge: a namespace
        # has no route to 127.0.0.1 of another one.
    assert all(code == 0 for code, _ in logs.values()), logs
    m = rundir.read_metrics(tmp_path / "ns")
    assert m["steps"] == 1000 and m["transport"] == "zenoh"
    got = re.search(r"received (\d+) truth, (\d+) a465.diag, (\d+) a255.diag", logs["dash"][1])
    # A TruthMsg every 10 steps (--truth-every), and a DiagMsg every 10 steps (the agents'
    # --diag-every default, the same stride, so that each truth pairs with its diagnostics).
    assert got and [int(x) for x in got.groups()] == [100, 100, 100], logs["dash"]
    run_inproc(
        load_scenario(tmp_path / "ns" / rundir.SCENARIO), tmp_path / "inproc", stop_after_s=float(duration)
    )
    a, b = rundir.read_truth(tmp_path / "inproc"), rundir.read_truth(tmp_path / "ns")
    assert a.keys() == b.keys()
    assert [k for k in a if not np.array_equal(a[k], b[k])] == []


def test_namespaces_are_removed(tmp_path):
    if shutil.which("ip") is None or os.geteuid() != 0:
        pytest.skip("network namespaces need root and iproute2")
    with hosts(["x"]) as h:
        ns = h["x"][0]
        assert ns in subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    assert ns not in subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout

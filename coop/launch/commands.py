"""The command line of each child of ``coop run --transport zenoh``, from its RunOptions.

The launcher starts every role as ``sys.executable -m coop.cli <role> ...``: the children
parse their flags like a role started by hand on another host. With ``--access-control`` or
``--tls`` each role also gets its own ``--zenoh-config``, written for this run only into a
private temporary directory (:class:`RunAccess`).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from coop.options import RunOptions
from coop.runtime import tls as tls_files
from coop.runtime.access import DASHBOARD_USER, AccessFiles, role_user, write_access_files
from coop.runtime.netfault import NetFaults, net_argv

if TYPE_CHECKING:
    from coop.scenario import Scenario

#: How long the plant of ``coop run`` waits for its dashboard to be ready to record [s]
#: (``coop plant --await-dashboard``). Its start-up (scene, styles, the viewer) took 1-3 s
#: here; a dashboard that fails to come costs the run this much, and then joins late or not.
DASHBOARD_WAIT_S = 10.0
#: The roles' ``--startup-timeout`` under ``coop run`` [s]: how long each waits for the others
#: to come on the bus. The launcher watches its children and stops the run when an agent dies
#: before the run has started (coop.launch.launcher), so a role still starting on a loaded
#: host is waited for, not given up on: with the roles' own 30 s (the default of roles started
#: by hand), 1 of 20 short runs failed beside two CPU hogs on a host at load 30, the plant's
#: start-up longer than the agents' 30 s to connect (2026-12-24, benchmarks/stress/short_runs.py).
LAUNCH_STARTUP_S = 600.0


def role_commands(
    scenario_file: Path,
    out: Path,
    run: str,
    endpoint: str,
    robots,
    options: RunOptions,
    net: NetFaults | None = None,
) -> dict[str, list[str]]:
    """Command line of every role, by name ("plant", "agent <robot>", "dashboard")."""
    base = [sys.executable, "-m", "coop.cli"]
    common = ["--run", run, "--scenario", str(scenario_file), "--startup-timeout", str(LAUNCH_STARTUP_S)]
    timing = [
        "--mode",
        options.mode,
        "--timeout",
        str(options.timeout),
        "--truth-every",
        str(options.truth_every),
    ]
    if options.duration is not None:  # stop early: the plant's business only
        timing += ["--duration", str(options.duration)]
    if options.deadline is not None:
        timing += ["--deadline", str(options.deadline)]
    timing += ["--plant-slip", options.plant_slip]
    prio = ["--rt-priority", str(options.rt_priority)] if options.rt_priority is not None else []
    dma = options.cpu_dma_latency
    prio += ["--cpu-dma-latency", "none" if dma is None else str(dma)]
    timing += prio
    faults = net_argv(net)  # the roles that publish wrap their own kinds
    # The dashboard pairs each TruthMsg with the DiagMsgs of the same step.
    diag_every = options.truth_every or 10
    cmds = {"plant": base + ["plant", *common, "--out", str(out), "--listen", endpoint, *timing, *faults]}
    for r in robots:
        cmds[f"agent {r}"] = base + [
            "agent",
            *common,
            "--robot",
            r,
            "--connect",
            endpoint,
            "--mode",
            options.mode,
            *prio,
            "--diag-every",
            str(diag_every),
            *faults,
        ]
    if not options.no_dashboard:
        cmds["plant"] += ["--await-dashboard", str(DASHBOARD_WAIT_S)]
        cmds["dashboard"] = base + ["dashboard", *common, "--connect", endpoint, "--out", str(out)]
        if options.viewer:
            cmds["dashboard"] += ["--viewer", options.viewer]
        if options.linger:
            cmds["dashboard"] += ["--linger", str(options.linger)]
    return cmds


@dataclass
class RunAccess:
    """The access files of one ``coop run --access-control``, in a temporary directory."""

    files: AccessFiles

    @property
    def launcher_config(self) -> str:
        """The launcher only reads the truth (progress bar): it uses the dashboard's user."""
        return str(self.files.config_of(DASHBOARD_USER))

    def remove(self) -> None:
        shutil.rmtree(self.files.directory, ignore_errors=True)


def secure_role_commands(
    cmds: dict, scenario: Scenario, run: str, options: RunOptions
) -> tuple[dict, RunAccess | None]:
    """Add ``--zenoh-config`` (``--access-control``, ``--tls``) to the role commands.

    Returns the new commands and the :class:`RunAccess` (None without --access-control);
    the caller removes its directory once the children have exited.
    """
    if not (options.access_control or options.tls):
        return cmds, None
    hosts = tls_files.DEFAULT_HOSTS if options.tls else None  # the roles are local
    access = RunAccess(write_access_files(scenario, tempfile.mkdtemp(prefix="coop-access-"), run, hosts))
    return {
        name: [*cmd, "--zenoh-config", str(access.files.config_of(role_user(name)))]
        for name, cmd in cmds.items()
    }, access

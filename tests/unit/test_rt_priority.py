"""coop/runtime/rt_priority.py: which priority the flags ask for, and that it takes effect.

The scheduling change is made in a child process, never in the test process itself. Where the
machine can grant SCHED_FIFO (root on Linux, and the kernel lets this process take it: checked
with a probe child), the test asserts that it is granted; the refusal path is exercised by a
child that has dropped root (uid/gid 65534, RLIMIT_RTPRIO 0), so both run on this machine."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from coop.errors import ConfigError
from coop.runtime import rt_priority


def test_default_is_fifo_in_real_time_only_and_a_refusal_is_quiet_in_lockstep_only():
    assert rt_priority.requested(None, "realtime") == rt_priority.DEFAULT_PRIORITY == 20
    assert rt_priority.requested(None, "lockstep") == 0  # a simulation leaves the host's scheduler alone
    assert rt_priority.requested(20, "lockstep") == 20  # unless asked
    assert rt_priority.refusal_matters("realtime", None) and rt_priority.refusal_matters("lockstep", 7)
    assert not rt_priority.refusal_matters("lockstep", None)
    assert rt_priority.requested(0, "realtime") == 0
    assert rt_priority.requested(7) == 7


def _role_options(role: str, *argv: str):
    """The options ``coop ROLE ARGV`` makes (the real parser, no process started)."""
    from coop.cli import args as flags
    from coop.cli.main import build_parser

    ns = build_parser().parse_args([role, *argv])
    return getattr(flags, f"{role}_options")(ns)


@pytest.mark.parametrize("role", ["run", "plant", "agent"])
def test_lockstep_takes_neither_fifo_nor_cpu_dma_latency_unless_asked(role):
    extra = {"run": (), "plant": ("--run", "r1"), "agent": ("--run", "r1", "--robot", "a465")}[role]
    lockstep = _role_options(role, *extra)
    assert lockstep.cpu_dma_latency is None
    assert rt_priority.requested(lockstep.rt_priority, lockstep.mode) == 0
    realtime = _role_options(role, *extra, "--mode", "realtime")
    assert realtime.cpu_dma_latency == 0
    assert rt_priority.requested(realtime.rt_priority, realtime.mode) == 20
    asked = _role_options(role, *extra, "--rt-priority", "20", "--cpu-dma-latency", "0")
    assert (asked.cpu_dma_latency, rt_priority.requested(asked.rt_priority, asked.mode)) == (0, 20)
    left = _role_options(role, *extra, "--mode", "realtime", "--cpu-dma-latency", "none")
    assert left.cpu_dma_latency is None  # an explicit none stays none in real time


def test_the_launcher_hands_its_children_the_resolved_request():
    from coop.launch.commands import role_commands
    from coop.options import RunOptions

    def dma(**kw) -> set[str]:
        cmds = role_commands(
            Path("s.toml"), Path("out"), "r1", "tcp/127.0.0.1:1", ("a465",), RunOptions(**kw)
        )
        return {argv[argv.index("--cpu-dma-latency") + 1] for n, argv in cmds.items() if n != "dashboard"}

    assert dma() == {"none"} and dma(mode="realtime") == {"0"} and dma(cpu_dma_latency=5) == {"5"}


@pytest.mark.parametrize("bad", [-1, 100, 1000])
def test_out_of_range_is_a_config_error(bad):
    with pytest.raises(ConfigError) as err:
        rt_priority.requested(bad)
    assert err.value.field == "--rt-priority"


IMPORT = "import os, resource; from coop.runtime import rt_priority as r; "
APPLY = "got = r.apply(r.requested(5), 'test'); print(got, r.current())"
#: Drop root in the child after the imports (nobody may not read the interpreter's library)
#: and before the call: no right to SCHED_FIFO any more.
DROP_ROOT = (
    "resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0)); "
    "os.setgroups([]); os.setgid(65534); os.setuid(65534); "
)


def _fifo_grantable() -> str | None:
    """None if this machine grants SCHED_FIFO to a child, else why not (the skip reason)."""
    if not sys.platform.startswith("linux") or not hasattr(os, "sched_setscheduler"):
        return f"SCHED_FIFO is Linux's; this is {sys.platform}"
    if os.geteuid() != 0:
        return f"not root (euid {os.geteuid()}): SCHED_FIFO needs root, CAP_SYS_NICE or an rtprio limit"
    probe = subprocess.run(
        [sys.executable, "-c", "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    if probe.returncode != 0:
        return (
            "root, but the kernel refuses SCHED_FIFO here (a container without CAP_SYS_NICE?): "
            + probe.stderr.strip().splitlines()[-1]
        )
    return None


def _run(code: str) -> tuple[int, int, str]:
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert p.returncode == 0, p.stderr
    got, current = map(int, p.stdout.split())
    return got, current, p.stderr


def test_apply_sets_sched_fifo_where_it_can_be_granted():
    why_not = _fifo_grantable()
    if why_not:
        pytest.skip(why_not)
    got, current, err = _run(IMPORT + APPLY)
    assert (got, current, err) == (5, 5, "")  # granted, in force, and nothing said


@pytest.mark.parametrize("quiet", [False, True], ids=["says-why", "quiet"])
def test_apply_without_the_right_runs_normally(quiet):
    """Refused: normal scheduling, with one line saying why, or nothing at all where the
    refusal does not matter (``quiet``: lockstep's default)."""
    call = f"got = r.apply(r.requested(5), 'test', quiet={quiet}); print(got, r.current())"
    if os.geteuid() == 0:
        code = IMPORT + DROP_ROOT + call
    elif _fifo_grantable() is None:
        pytest.skip("this process may take SCHED_FIFO and is not root: it cannot be refused here")
    else:
        code = IMPORT + call
    got, current, err = _run(code)
    assert (got, current) == (0, 0)
    if quiet:
        assert err == ""
        return
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "coop test: running with normal scheduling, SCHED_FIFO 5 was refused"
    ), err

"""benchmarks/procfs.py on real child processes: /proc/PID/stat parsed where the name holds
")" and spaces, children started from any thread found, and a process tree that ignores
SIGTERM ended by SIGKILL after the grace."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

from benchmarks import procfs
from tests.processes import HANG_GUARD_S, wait_while


def test_stat_reads_a_name_with_a_parenthesis_and_spaces(tmp_path) -> None:
    odd = tmp_path / "x) (y z"  # the kernel's comm is the basename of what was executed
    odd.symlink_to("/bin/sleep")
    child = subprocess.Popen([str(odd), "60"])
    try:
        name, fields = procfs.stat_fields(child.pid)
        assert name == "x) (y z"
        assert int(fields[1]) == os.getpid()  # the parent's pid, proc(5)'s field 4
        # starting, it is R or D; sleep(1) then sleeps
        wait_while(child, lambda: procfs.state(child.pid) == "S", "the child never slept")
        assert procfs.cmdline(child.pid)[:2] == [str(odd), "60"]
    finally:
        child.kill()
        child.wait()
    assert not procfs.alive(child.pid)
    assert procfs.cmdline(child.pid) == []


def test_children_started_from_another_thread_are_found() -> None:
    started: list[subprocess.Popen] = []
    done = threading.Event()

    def start_and_wait() -> None:
        started.append(subprocess.Popen(["sleep", "60"]))
        done.wait()  # the thread lives on: its child is listed under it, not the main thread

    from_main = subprocess.Popen(["sleep", "60"])
    keeper = threading.Thread(target=start_and_wait)
    keeper.start()
    try:
        while not started:  # a condition, not a sleep
            pass
        kids = procfs.children_of(os.getpid())
        assert {from_main.pid, started[0].pid} <= set(kids), (kids, from_main.pid, started[0].pid)
    finally:
        done.set()
        keeper.join()
        for p in (*started, from_main):
            p.kill()
            p.wait()
    assert procfs.children_of(2**22 + 1) == []  # above pid_max: no such process


def test_stop_ends_a_process_that_honours_sigterm_within_the_grace() -> None:
    child = subprocess.Popen(["sleep", "60"])
    assert procfs.stop(child, 30.0, child.wait) == -signal.SIGTERM


def test_stop_kills_a_process_that_ignores_sigterm_and_its_children() -> None:
    # sh ignores TERM and starts a sleep that ignores it too (a launcher's roles, left running)
    tree = subprocess.Popen(
        ["sh", "-c", "trap '' TERM; sleep 60 & echo $!; wait"], stdout=subprocess.PIPE, text=True
    )
    grandchild = int(tree.stdout.readline())  # type: ignore[union-attr]
    result = procfs.stop(tree, 0.5, lambda t: tree.communicate(timeout=t))
    assert tree.returncode == -signal.SIGKILL
    assert result == ("", None)
    deadline = time.monotonic() + HANG_GUARD_S
    while not _dead(grandchild) and time.monotonic() < deadline:  # a condition, not a sleep
        pass
    assert _dead(grandchild)


def test_descendants_in_sessions_of_their_own_are_found_and_killed_by_their_argv() -> None:
    """A launcher's role, in a session of its own (outside the launcher's process group)."""
    # Popen returns once its child has exec'd: the pid printed runs sleep by then
    start = (
        "import subprocess as s, time; "
        "print(s.Popen(['sleep', '61'], start_new_session=True).pid, flush=True); time.sleep(60)"
    )
    launcher = subprocess.Popen([sys.executable, "-c", start], stdout=subprocess.PIPE, text=True)
    try:
        role = int(launcher.stdout.readline())  # type: ignore[union-attr]
        below = procfs.descendants(os.getpid())
        assert below[launcher.pid][1:3] == ["-c", start]
        assert below[role][:2] == ["sleep", "61"]  # a grandchild
        assert os.getpgid(role) != os.getpgid(launcher.pid)  # a killpg would miss it
        spared = {os.getpid(): ["not", "this", "argv"], 2**22 + 1: ["gone"]}  # a reused pid, none
        assert procfs.kill_left({role: below[role], **spared}) == [role]
        wait_while(launcher, lambda: _dead(role), "the role outlived its SIGKILL")
    finally:
        launcher.kill()
        launcher.communicate()


def _dead(pid: int) -> bool:
    """Gone, or a zombie: dead, not yet reaped by its parent."""
    try:
        return procfs.state(pid) == "Z"
    except OSError:
        return True

"""tests.processes.finish, the tests' wait for a child, on its hang-guard path: a real child
process that outlives the wait."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest

from tests.processes import finish


def test_a_child_past_its_wait_is_terminated_and_the_test_fails_naming_it() -> None:
    # argv[3] is the role's name in `python -m coop.cli ROLE`; here a stand-in that sleeps.
    p = subprocess.Popen(
        [sys.executable, "-c", "import time; time.sleep(60)", "stand-in"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    with pytest.raises(pytest.fail.Exception, match=r"stand-in did not finish in 0.5 s"):
        finish(p, 0.5)
    assert p.returncode == -signal.SIGTERM  # asked to stop (a launcher forwards it), not killed


def test_a_child_that_ends_gives_its_status_and_output() -> None:
    p = subprocess.Popen(
        [sys.executable, "-c", "import sys; print('out'); sys.exit(3)"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert finish(p) == (3, "out\n")

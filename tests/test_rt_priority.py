"""coop/rt_priority.py: which priority the flags ask for, and that it takes effect.

The scheduling change is made in a child process, never in the test process itself."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from coop import rt_priority
from coop.errors import ConfigError


def ns(**kw) -> argparse.Namespace:
    return argparse.Namespace(**kw)


def test_default_is_fifo_in_realtime_only():
    assert rt_priority.requested(ns(mode="realtime", rt_priority=None)) == rt_priority.DEFAULT_PRIORITY
    assert rt_priority.requested(ns(mode="lockstep", rt_priority=None)) == 0
    assert rt_priority.requested(ns(mode="realtime", rt_priority=0)) == 0
    assert rt_priority.requested(ns(mode="lockstep", rt_priority=7)) == 7


@pytest.mark.parametrize("bad", [-1, 100, 1000])
def test_out_of_range_is_a_config_error(bad):
    with pytest.raises(ConfigError) as err:
        rt_priority.requested(ns(mode="realtime", rt_priority=bad))
    assert err.value.field == "--rt-priority"


def test_apply_sets_sched_fifo_or_says_why_not():
    code = ("import argparse; from coop import rt_priority as r; "
            "got = r.apply(argparse.Namespace(mode='realtime', rt_priority=5), 'test'); "
            "print(got, r.current())")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert p.returncode == 0, p.stderr
    got, current = map(int, p.stdout.split())
    if got == 0:  # no right to it: one line on stderr, normal scheduling
        assert current == 0 and "normal scheduling" in p.stderr
    else:
        assert got == current == 5 and p.stderr == ""

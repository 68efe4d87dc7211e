"""The launcher's session to the plant (coop.launch.launcher._open_while): a quick run is no failure.

The launcher's session only feeds the progress bar. On a host shared with another run, a
500-step run's plant finished in 0.17 s before the launcher connected, and ``coop run`` exited
2 blaming the endpoint (2026-12-24, c045272). These tests hold the two cases apart with real
processes and a real Zenoh router: a plant that has ended means "no bar", a plant still alive
that listens means a session.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys

import pytest

from coop.errors import CoopError
from coop.launch.launcher import _open_while
from coop.runtime.session import free_port, local_endpoint, make_config, open_session

pytestmark = pytest.mark.bus


def _exited() -> subprocess.Popen:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p


def test_a_plant_that_has_ended_is_no_error():
    endpoint = local_endpoint(free_port())  # nobody listens there any more
    with contextlib.ExitStack() as scope:
        assert _open_while(_exited(), None, endpoint, scope) is None


def test_a_live_plant_gets_a_session():
    endpoint = local_endpoint(free_port())
    plant = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        with open_session(make_config(listen=[endpoint])), contextlib.ExitStack() as scope:
            session = _open_while(plant, None, endpoint, scope)
            assert session is not None and str(session.zid())
    finally:
        plant.kill()
        plant.wait()


def test_a_live_plant_that_never_listens_fails_after_the_bound(monkeypatch):
    import coop.launch.launcher as launcher

    monkeypatch.setattr(launcher, "CONNECT_BOUND_S", 1.0)  # instead of the roles' 30 s
    plant = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        with contextlib.ExitStack() as scope, pytest.raises(CoopError, match="zenoh"):
            _open_while(plant, None, local_endpoint(free_port()), scope)
    finally:
        plant.kill()
        plant.wait()

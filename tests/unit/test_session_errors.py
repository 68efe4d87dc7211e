"""The one-sentence errors of coop.runtime.session.open_session (a real Zenoh session)."""

from __future__ import annotations

import socket
import time

import pytest

from coop.errors import ConfigError
from coop.runtime.session import free_port, local_endpoint, make_config, open_error_fix, open_session

pytestmark = pytest.mark.bus  # real Zenoh sessions in this process


def test_a_client_with_nothing_listening_is_told_to_start_the_plant():
    """What a dashboard started after a short run's plant had exited saw in CI: a timeout."""
    conf = make_config(connect=[local_endpoint(free_port())], connect_timeout_s=0.3)
    with pytest.raises(ConfigError) as e:
        with open_session(conf, latency_runtime=False):
            pass
    text = str(e.value)
    assert "Timeout" in text and "start the plant that listens there" in text, text
    assert "\n" not in text


def test_a_router_on_a_taken_port_is_asked_whether_the_port_is_free():
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        conf = make_config(listen=[local_endpoint(taken.getsockname()[1])])
        with pytest.raises(ConfigError, match=r"is the port free\?"):
            with open_session(conf, latency_runtime=False):
                pass


def test_tls_advice_wins_over_the_timeout_advice():
    assert "ca.pem" in open_error_fix("Unable to connect to any of [..]. Timeout!", tls=True)


def test_a_signal_during_the_wait_to_connect_is_not_taken_for_a_zenoh_error():
    """The CI run of 8dc93b1 (2026-12-17): SIGTERM reached the launcher while its session waited for a plant
    slow to listen. The handler ran at the first bytecode after ``zenoh.open`` returned, inside the
    ``try``, and open_session reported "zenoh = '_Terminated' is invalid" (exit 2) instead of
    the launcher stopping its children (exit 143). Here a router listens 0.6 s late and the
    signal comes at 0.2 s."""
    import signal
    import threading

    class Stopped(Exception):  # an Exception subclass: the case an ``except Exception`` takes
        pass

    def handler(signum, frame):
        raise Stopped

    endpoint = local_endpoint(free_port())
    done = threading.Event()

    def late_router():
        time.sleep(0.6)
        with open_session(make_config(listen=[endpoint]), latency_runtime=False):
            done.wait(10)

    router = threading.Thread(target=late_router)
    router.start()
    previous = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, 0.2)
    try:
        with pytest.raises(Stopped):
            with open_session(make_config(connect=[endpoint], connect_timeout_s=5.0), latency_runtime=False):
                time.sleep(1)  # the signal is handled by here at the latest
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        done.set()
        router.join()

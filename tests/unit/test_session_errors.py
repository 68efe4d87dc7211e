"""The one-sentence errors of coop.runtime.session.open_session (a real Zenoh session)."""

from __future__ import annotations

import socket

import pytest

from coop.errors import ConfigError
from coop.runtime.session import free_port, local_endpoint, make_config, open_error_fix, open_session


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

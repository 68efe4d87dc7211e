"""Every role runs what the plant runs, or the run does not start (coop/runtime/agreement.py):
real processes started by hand as on several hosts, real Zenoh on localhost.

"Another host" is simulated by what differs on a host: another scenario flag; another
installation of the package, i.e. a copy of the ``coop`` package whose a255.xml has one mass
changed, first on the child's PYTHONPATH; another installed version, i.e. a
``coop_control-9.9.9.dist-info`` first on its PYTHONPATH, which :mod:`importlib.metadata`
finds before the real one (``coop --version`` then says 9.9.9, as on such a host). Those
children run from a folder outside the checkout, as ``python -m`` puts the working folder
first on the path. The matching case is every other distributed test
(test_distributed.py, test_access_control.py, test_tls.py, test_three_robots.py).
"""

from __future__ import annotations

import re
import shutil
import signal
import time
from pathlib import Path

import pytest

from bus_schema import keys
from coop.results import rundir
from coop.runtime.session import free_port
from tests.processes import ENV, REPO, ROBOTS, cli, coop, finish, role_args, wait_for_steps

FIX = "same scenario file and scenario flags"


def _one_sentence(log: str) -> str:
    assert "Traceback" not in log, log
    assert log.strip().count("\n") == 0, log  # one line
    return log.strip()


def _start(run, port, out: Path, agent_env: dict[str, dict], agent_flags: dict[str, tuple] | None = None):
    """A plant of the short scenario into ``out`` and both agents, each with its own env and
    flags; their (exit code, output), plant first."""
    plant = coop(*role_args(run, port, "plant", "--out", str(out)))
    agents = [
        coop(
            *role_args(run, port, "agent", "--robot", r, *(agent_flags or {}).get(r, ())),
            env=agent_env.get(r),
            cwd=out.parent if r in agent_env else None,
        )
        for r in ROBOTS
    ]
    return [finish(p) for p in (plant, *agents)]


def _nothing_ran(out: Path, plant_log: str) -> None:
    assert not out.exists(), list(out.iterdir())  # no run directory at all
    assert "steps in" not in plant_log


def test_an_agent_on_another_scenario_is_refused_and_nothing_runs(tmp_path):
    """Issue 32's case: plant `short`, agent a465 `paper`, agent a255 `short`. Before, every
    process exited 0 and the box was lost."""
    run, port, out = keys.new_run_id(), free_port(), tmp_path / "out"
    (plant, p_log), (a465, a465_log), (a255, a255_log) = _start(
        run, port, out, {}, {"a465": ("--scenario", "paper")}
    )
    assert (plant, a465, a255) == (2, 2, 2), (p_log, a465_log, a255_log)
    assert _one_sentence(a465_log).startswith(
        "coop agent a465: error: the plant refused agent a465: duration_s is 90.0 here and 6.0 on "
        "the plant (25 more fields differ; scenario 'paper' here, 'short' on the plant); give every role the "
        f"{FIX}"
    ), a465_log
    refusal = (
        "agent a465 does not run what the plant runs: duration_s is 6.0 on the plant and 90.0 for "
        "agent a465 (25 more fields differ; scenario 'short' on the plant, 'paper' for agent a465)"
    )
    assert _one_sentence(p_log).startswith(f"coop plant: error: {refusal}"), p_log
    assert _one_sentence(a255_log).startswith(f"coop agent a255: error: the plant refused the run: {refusal}")
    _nothing_ran(out, p_log)


def _copy_of_the_package(site: Path) -> Path:
    """The ``coop`` package as another host holds it: a255.xml's first mass times ten."""
    shutil.copytree(REPO / "coop", site / "coop", ignore=shutil.ignore_patterns("__pycache__"))
    xml = site / "coop" / "models" / "a255.xml"
    text = xml.read_text()
    mass = re.search(r'mass="([0-9.]+)"', text)
    assert mass is not None
    xml.write_text(text[: mass.start(1)] + str(10 * float(mass.group(1))) + text[mass.end(1) :])
    return site


def test_an_agent_whose_model_file_differs_is_refused(tmp_path):
    site = _copy_of_the_package(tmp_path / "site")
    env = {**ENV, "PYTHONPATH": f"{site}:{REPO}"}
    run, port, out = keys.new_run_id(), free_port(), tmp_path / "out"
    (plant, p_log), (a465, a465_log), (a255, a255_log) = _start(run, port, out, {"a255": env})
    assert (plant, a465, a255) == (2, 2, 2), (p_log, a465_log, a255_log)
    hashes = r"is ([0-9a-f]{16}) on the plant and ([0-9a-f]{16}) for agent a255"
    found = re.search(
        f"agent a255 does not run what the plant runs: model file a255.xml \\(its SHA-256\\) {hashes}", p_log
    )
    assert found is not None and found.group(1) != found.group(2), p_log
    # The only difference: no "N more fields differ".
    assert "SHA-256) is" in p_log and "(scenario 'short' on the plant, 'short' for agent a255)" in p_log, (
        p_log
    )
    assert _one_sentence(a255_log).startswith(
        f"coop agent a255: error: the plant refused agent a255: model file a255.xml (its SHA-256) is "
        f"{found.group(2)} here and {found.group(1)} on the plant"
    ), a255_log
    assert "the plant refused the run" in _one_sentence(a465_log)
    _nothing_ran(out, p_log)


def test_an_agent_of_another_version_is_refused(tmp_path):
    fake = tmp_path / "other-version" / "coop_control-9.9.9.dist-info"
    fake.mkdir(parents=True)
    (fake / "METADATA").write_text("Metadata-Version: 2.1\nName: coop-control\nVersion: 9.9.9\n")
    env = {**ENV, "PYTHONPATH": f"{fake.parent}:{REPO}"}
    version = cli("--version")
    code, other = finish(coop("--version", env=env, cwd=tmp_path))  # outside the checkout: see above
    assert code == 0 and other.splitlines()[0] == "coop-control 9.9.9" != version.stdout.splitlines()[0]
    here = version.stdout.split()[1]
    run, port, out = keys.new_run_id(), free_port(), tmp_path / "out"
    (plant, p_log), (a465, a465_log), (a255, a255_log) = _start(run, port, out, {"a465": env})
    assert (plant, a465, a255) == (2, 2, 2), (p_log, a465_log, a255_log)
    assert _one_sentence(p_log).startswith(
        "coop plant: error: agent a465 does not run what the plant runs: the coop-control version is "
        f"{here} on the plant and 9.9.9 for agent a465 "
        "(scenario 'short' on the plant, 'short' for agent a465)"
    ), p_log
    assert _one_sentence(a465_log).startswith(
        "coop agent a465: error: the plant refused agent a465: the coop-control version is 9.9.9 here "
        f"and {here}"
    ), a465_log
    _nothing_ran(out, p_log)


def test_a_dashboard_on_another_scenario_is_refused_before_the_loop(tmp_path):
    """With --await-dashboard (as `coop run` starts it) the dashboard is there before the loop:
    the plant checks it too, and refuses the run."""
    run, port, out = keys.new_run_id(), free_port(), tmp_path / "out"
    plant = coop(*role_args(run, port, "plant", "--out", str(out), "--await-dashboard", "60"))
    agents = [coop(*role_args(run, port, "agent", "--robot", r)) for r in ROBOTS]
    dash_out = tmp_path / "dash"
    dash = coop(
        *role_args(
            run, port, "dashboard", "--viewer", "none", "--set", "object.mass_kg=0.2", "--out", str(dash_out)
        )
    )
    (code, p_log), *agent_results = [finish(p) for p in (plant, *agents)]
    d_code, d_log = finish(dash)
    assert code == 2 and d_code == 2 and [c for c, _ in agent_results] == [2, 2], (p_log, d_log)
    assert _one_sentence(p_log).startswith(
        "coop plant: error: the dashboard does not run what the plant runs: object.mass_kg is 0.1 on the "
        "plant and 0.2 for the dashboard"
    ), p_log
    assert "coop dashboard: error: the plant refused the dashboard: object.mass_kg is 0.2 here" in d_log, (
        d_log
    )
    _nothing_ran(out, p_log)
    assert not dash_out.exists(), list(dash_out.iterdir())  # the refused dashboard left nothing


def test_a_late_dashboard_on_another_scenario_stops_alone(tmp_path):
    """A dashboard that joins a run under way is checked when its token appears: it stops
    (exit 2), the run goes on and completes. To have it join during the loop whatever its
    start-up takes, agent a255 is stopped (SIGSTOP) once the run is under way, so that the
    lockstep plant waits for its torque (--timeout 120), and resumed once the dashboard left."""
    run, port, out = keys.new_run_id(), free_port(), tmp_path / "out"
    plant = coop(*role_args(run, port, "plant", "--out", str(out), "--timeout", "120"))
    agents = {r: coop(*role_args(run, port, "agent", "--robot", r)) for r in ROBOTS}
    wait_for_steps(port, run, 100, plant)
    agents["a255"].send_signal(signal.SIGSTOP)
    try:
        dash_out = tmp_path / "dash"
        dash = coop(
            *role_args(
                run,
                port,
                "dashboard",
                "--viewer",
                "none",
                "--set",
                "object.mass_kg=0.2",
                "--out",
                str(dash_out),
            )
        )
        d_code, d_log = finish(dash)
        in_loop = plant.poll() is None
    finally:
        agents["a255"].send_signal(signal.SIGCONT)
    results = [finish(p) for p in (plant, *agents.values())]
    assert in_loop, results[0]
    assert d_code == 2 and "the plant refused the dashboard: object.mass_kg is 0.2 here" in d_log, d_log
    assert not dash_out.exists(), list(dash_out.iterdir())  # refused: no recording.rrd, no dashboard.json
    assert [c for c, _ in results] == [0, 0, 0], results
    assert "warning: the dashboard does not run what the plant runs" in results[0][1], results[0][1]
    assert rundir.read_metrics(out)["steps"] == 6000


@pytest.mark.bus  # real Zenoh sessions in the test's own process
def test_no_answer_or_a_bad_one_refuses_and_a_bad_question_changes_nothing():
    """The plant refuses a role that does not answer (an older build without the queryable),
    or whose answer does not decode; a role counts a query payload that does not decode as a
    rejection, answers its fields, and does not stop."""
    from bus_schema import DigestMsg, RejectCounter
    from coop.runtime import agreement
    from coop.runtime.session import local_endpoint, make_config, open_session
    from coop.scenario import load_scenario
    from coop.scenarios import resolve_scenario_path

    short = load_scenario(resolve_scenario_path("short"))
    run, ep = keys.new_run_id(), local_endpoint(free_port())
    expected = agreement.agent_check(short, "a465")
    with open_session(make_config(listen=[ep])) as plant, open_session(make_config(connect=[ep])) as role:
        key_a465, key_a255 = keys.digest(run, "a465"), keys.digest(run, "a255")
        nobody = agreement.ask(plant, key_a465, expected, "agent a465", timeout_s=0.5)
        assert nobody is not None and nobody.startswith(
            "agent a465 did not answer the plant's scenario check within 0.5 s"
        ), nobody
        bad = role.declare_queryable(key_a465, lambda query: query.reply(key_a465, b"\x80"))
        rejects, refused = RejectCounter(), []
        mine = agreement.agent_check(short, "a255")
        good = agreement.serve(role, key_a255, mine, "agent a255", refused.append, rejects)
        time.sleep(0.3)
        garbled = agreement.ask(plant, key_a465, expected, "agent a465", timeout_s=0.5)
        assert garbled is not None and "did not answer" in garbled, garbled
        answers = [r.ok.payload.to_bytes() for r in plant.get(key_a255, payload=b"junk", timeout=1.0) if r.ok]
        assert [DigestMsg.decode(a, key=key_a255) for a in answers] == [mine]
        assert rejects.as_dict()["not_msgpack"] == 1 and refused == []
        assert agreement.ask(plant, key_a255, agreement.agent_check(short, "a255"), "agent a255") is None
        del bad, good

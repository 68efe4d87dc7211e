"""Nothing starts and nothing is written before every check has passed (issue 32, item 3).

Each wrong value of a flag class (durations, periods, counts, paths, endpoints) is given to the
real ``coop`` command's entry point, :func:`coop.cli.main.main`, in this process: it must
return 2 at once with one sentence naming the flag, leave no run directory, and start no child.
``capfd`` captures at the file-descriptor level, so a child process started by mistake (which
inherits fds 1 and 2) would show up in the captured output; the run directory, which the
launcher writes before it starts its children, must not exist. Whether the refusal is quick is
not timed: a refusal that started the processes would have made the directory.

Two cases run the real command as a child process (the issue's ``coop run --duration -1``, over
Zenoh and in process), and a child that refuses its input after the launcher started it (a
fingertip target out of reach, found only by the plant's inverse kinematics) must stop the run
at once and leave no directory either (tests/system/test_lost_object_zenoh.py has the run that starts).
"""

from __future__ import annotations

import socket

import pytest

from coop.cli.main import main
from tests.processes import cli

SHORT = ("--scenario", "short", "--viewer", "none", "--no-progress")


def _refused(capfd, argv: list[str], flag: str) -> str:
    """Run ``coop ARGV`` in this process; assert exit 2 and one sentence naming ``flag``."""
    status = main(argv)
    out, err = capfd.readouterr()
    assert status == 2, (out, err)
    assert out == "", out  # no progress bar, no child's line
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"coop: error: {flag} = "), err
    return lines[0]


@pytest.fixture
def out(tmp_path):
    """The run directory a refused run must not make."""
    d = tmp_path / "run"
    yield d
    assert not d.exists(), f"a refused run left {sorted(p.name for p in d.iterdir())}"


@pytest.mark.parametrize("transport", ["zenoh", "inproc"])
@pytest.mark.parametrize(
    "flag, value",
    [("--duration", "-1"), ("--duration", "nan"), ("--duration", "inf"), ("--duration", "0.0001")]
    + [("--timeout", "0"), ("--timeout", "nan"), ("--linger", "-1"), ("--linger", "inf")],
)
def test_durations(capfd, out, transport, flag, value):
    _refused(capfd, ["run", *SHORT, "--transport", transport, "--out", str(out), flag, value], flag)


@pytest.mark.parametrize(
    "argv, flag",
    [
        (("--control-period", "nan"), "--control-period"),
        (("--control-period", "0"), "control_period_s"),  # the scenario's own check names its field
        (("--mode", "realtime", "--deadline", "0.5"), "--deadline"),  # longer than the 1 ms period
        (("--mode", "realtime", "--deadline", "-0.0005"), "--deadline"),
        (("--mode", "realtime", "--deadline", "nan"), "--deadline"),
    ],
)
def test_periods(capfd, out, argv, flag):
    _refused(capfd, ["run", *SHORT, "--out", str(out), *argv], flag)


@pytest.mark.parametrize(
    "flag, value, named",
    [
        ("--truth-every", "-1", "--truth-every"),
        ("--physics-substeps", "0", "physics_substeps"),
        ("--rt-priority", "100", "--rt-priority"),
        ("--seed", "-1", "sensing.seed"),
        ("--net-loss", "2", "--net-keys"),  # a loss without the kinds it applies to
    ],
)
def test_counts(capfd, out, flag, value, named):
    _refused(capfd, ["run", *SHORT, "--out", str(out), flag, value], named)


def test_paths(capfd, tmp_path):
    a_file = tmp_path / "a-file"
    a_file.write_text("not a directory\n")
    for target in (a_file, a_file / "run"):
        line = _refused(capfd, ["run", *SHORT, "--out", str(target)], "--out")
        assert "a-file" in line
    assert a_file.read_text() == "not a directory\n"
    missing = tmp_path / "no-such.toml"
    _refused(capfd, ["run", "--scenario", str(missing), "--out", str(tmp_path / "run")], "--scenario")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]
    _refused(
        capfd,
        ["plant", "--run", "r1", *SHORT[:2], "--listen", "tcp/127.0.0.1:1", "--out", str(a_file)],
        "--out",
    )


def test_endpoints(capfd, out):
    _refused(capfd, ["run", *SHORT, "--out", str(out), "--port", "70000"], "--port")
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        line = _refused(capfd, ["run", *SHORT, "--out", str(out), "--port", str(port)], "--port")
    assert "give a free port" in line


@pytest.mark.parametrize(
    "role, argv, flag",
    [
        ("plant", ("--listen", "127.0.0.1:7447"), "--listen"),  # no protocol
        ("agent", ("--robot", "a465", "--connect", "tcp/"), "--connect"),
        ("dashboard", ("--zenoh-config", "/nonexistent/zenoh.json5"), "--zenoh-config"),
        ("agent", ("--robot", "a465"), "--connect"),  # no way to the bus at all
        (
            "agent",
            ("--robot", "a465", "--connect", "tcp/127.0.0.1:1", "--startup-timeout", "nan"),
            "--startup-timeout",
        ),
        ("plant", ("--listen", "tcp/127.0.0.1:1", "--duration", "-1"), "--duration"),
    ],
)
def test_roles_check_their_endpoints_and_times_first(capfd, tmp_path, role, argv, flag):
    where = () if role == "agent" else ("--out", str(tmp_path / "run"))  # an agent writes nothing
    _refused(capfd, [role, "--run", "r1", *SHORT[:2], *where, *argv], flag)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("transport", ["zenoh", "inproc"])
def test_the_command_refuses_a_negative_duration_without_starting(tmp_path, transport):
    """The issue's case, as a user types it: one line on stderr, nothing on stdout, no folder."""
    out = tmp_path / "run"
    p = cli("run", *SHORT, "--transport", transport, "--duration", "-1", "--out", str(out), timeout=60)
    assert (p.returncode, p.stdout) == (2, ""), p.stderr
    assert p.stderr.splitlines() == [
        "coop: error: --duration = -1.0 is invalid: give a positive number of seconds, at least one "
        "control period (0.001 s)"
    ]
    assert not out.exists()


def test_a_child_that_refuses_stops_the_run_at_once_and_leaves_no_folder(tmp_path):
    """A value only a role can check (the fingertip target out of reach: the plant's inverse
    kinematics of the arms' start) is refused by the plant after the launcher started it: the
    launcher stops the others at once (they would wait --startup-timeout, 30 s, for the plant)
    and removes the run directory it made. Children killed before their end print nothing; an
    agent that reaches the same inverse kinematics before the launcher stops it says the same
    sentence, so every line is that refusal, and no Zenoh error follows."""
    out = tmp_path / "run"
    p = cli("run", *SHORT, "--out", str(out), "--set", "robots[0].ik_seed_rad=[3.0, 1.5, 1.5]", timeout=120)
    assert p.returncode == 2, p.stderr
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert lines and all(line.startswith("coop: error: inverse kinematics failed") for line in lines), (
        p.stderr
    )
    assert "Unable to connect" not in p.stderr and p.stdout == ""
    assert not out.exists()

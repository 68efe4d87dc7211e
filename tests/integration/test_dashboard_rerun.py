"""The Rerun dashboard: the .rrd of a real short run over Zenoh, and the worker's bookkeeping.

The .rrd is read back with ``rerun.chunk.RrdReader`` (Rerun 0.41): it must hold the
expected entities, every control step (written from the plant's truth.npz at the end of the
run, dashboards.truth_file), and the same values as truth.npz.
"""

from __future__ import annotations

import json
import os
import re
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from bus_schema import DiagMsg, RobotTruth, TruthMsg
from coop.results import rundir
from coop.scenario import load_scenario
from coop.scenarios import bundled
from dashboards import live as live_mod
from dashboards import process as dashboard_process
from dashboards.live import LiveDashboard
from tests.processes import ENV, HANG_GUARD_S, cli

ROBOTS = ("a465", "a255")
TRUTH_EVERY = 50  # coop run's --truth-every (coop.options.RUN_TRUTH_EVERY)


def read_rrd(path: Path) -> dict[str, dict]:
    """entity path -> {"rows": temporal rows, "static": static rows, "t": sim times [s], "values": list}."""
    from rerun.chunk import RrdReader

    out: dict[str, dict] = defaultdict(lambda: {"rows": 0, "static": 0, "t": [], "values": []})
    for chunk in RrdReader(str(path)).stream().collect().stream():
        e = out[str(chunk.entity_path)]
        if chunk.is_static:
            e["static"] += chunk.num_rows
            continue
        e["rows"] += chunk.num_rows
        rb = chunk.to_record_batch()
        if "sim_time" in rb.schema.names:
            e["t"] += [v.value / 1e9 for v in rb.column("sim_time")]
        if "Scalars:scalars" in rb.schema.names:
            e["values"] += rb.column("Scalars:scalars").to_pylist()
    return dict(out)


#: What each module run printed (stdout + stderr), by its run directory.
PRINTED: dict[Path, str] = {}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("dash-short")
    p = cli(
        "run",
        "--scenario",
        "short",
        "--out",
        str(out),
        "--no-progress",
        "--viewer",
        "none",
        timeout=HANG_GUARD_S,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    PRINTED[out] = p.stdout + p.stderr
    return out, read_rrd(out / "recording.rrd")


def test_the_dashboards_last_line_says_what_dashboard_json_holds(short_run):
    """Every count the dashboard prints is the one dashboard.json records: with --viewer none
    it logs every truth and sends none live (it once printed "120 samples came live" beside
    "live_samples": 0, issue 32)."""
    out, _ = short_run
    stats = json.loads((out / "dashboard.json").read_text())
    line = next(x for x in PRINTED[out].splitlines() if x.startswith("coop dashboard: run ended"))
    counts = re.search(r"(\d+) samples logged, (\d+) of them sent to the live viewer", line)
    assert counts is not None, line
    assert (int(counts[1]), int(counts[2])) == (stats["logged_samples"], stats["live_samples"])
    assert stats["live_samples"] == 0 < stats["logged_samples"]
    assert all(f"{v} {k}" in line for k, v in stats["received"].items()), line
    assert f"{stats['rejected']} payloads rejected, {stats['dropped']} dropped" in line
    assert line.endswith(f"recording.rrd from the {stats['recording_from']}")


def test_the_dashboard_runs_niced(short_run):
    """It yields the cores to the control loop (dashboards.process.NICE = 10), on top of the
    nice the launcher runs at (this test's own, 0 unless the suite itself is niced; Linux caps
    the sum at 19)."""
    out, _ = short_run
    stats = json.loads((out / "dashboard.json").read_text())
    assert dashboard_process.NICE == 10
    assert stats["nice"] == min(19, dashboard_process.NICE + os.nice(0))


def test_rrd_has_every_entity_and_every_step(short_run):
    out, rrd = short_run
    stats = json.loads((out / "dashboard.json").read_text())
    steps = rundir.read_metrics(out)["steps"]
    assert stats["recording_from"] == "truth"
    assert stats["dropped"] == 0 and stats["rejected"] == 0
    # what came live (the fallback, and the lag): Zenoh is reliable on localhost, ~all of them
    assert stats["logged_samples"] >= 0.95 * steps / TRUTH_EVERY, stats
    for r in ROBOTS:
        for a in "xyz":
            assert rrd[f"/forces/{r}/f{a}/measured"]["rows"] == steps
            assert rrd[f"/forces/{r}/f{a}/measured"]["static"] == 1  # the series style
            # one dot per DESIRED_DT_S (0.04 s, 40 steps): dotted
            assert rrd[f"/forces/{r}/f{a}/desired"]["rows"] == -(-steps // 40)
        assert rrd[f"/torques/{r}"]["rows"] == steps  # truth.npz's row k, at t_k
        for e in (
            f"/errors/{r}/tracking_mm",
            f"/errors/{r}/velocity",
            f"/world/forces/{r}/measured",
            f"/world/forces/{r}/desired",
            f"/world/geoms/{r}/forearm_geom",
            f"/world/geoms/{r}/fingertip",
        ):
            assert rrd[e]["rows"] == steps, e
        assert rrd[f"/world/path/{r}"]["static"] == 1
        base = rrd[f"/world/geoms/{r}/base_geom"]  # welded to the world: placed once
        assert base["rows"] == 0 and base["static"] >= 2, base  # its shape and its pose
        assert len(rrd[f"/errors/{r}/velocity"]["values"][0]) == 3  # one series per joint
    assert rrd["/world/geoms/object"]["rows"] == steps
    assert rrd["/world/geoms/stand"]["static"] >= 1 and rrd["/world/geoms/stand"]["rows"] == 0
    assert rrd["/phase"]["rows"] == 5  # approach, lift, circles, put_down, return
    metrics = rundir.read_metrics(out)
    assert metrics["dashboard_dropped"] == 0 and metrics["dashboard_unpaired"] == stats["unpaired"]


def test_the_dashboards_cpu_in_the_loop_and_after(short_run):
    """dashboard.json's "loop_cpu_s" (first TruthMsg to EndMsg, every thread) is what the run
    costs the dashboard per step; "finish_cpu_s" the recording of every step after it.
    Measured 2026-12-21 (short, lockstep, --viewer none, 2 shared cores): loop 20 µs a step
    (0.121 s), finish 0.36 s; at commit 3b3380b (every truth logged live), 37 µs a step."""
    out, _ = short_run
    stats = json.loads((out / "dashboard.json").read_text())
    steps = rundir.read_metrics(out)["steps"]
    metrics = rundir.read_metrics(out)
    assert metrics["dashboard_loop_cpu_s"] == stats["loop_cpu_s"]
    # Speed is a benchmark (BENCHMARKS.md), not a test: only that the figures are there and
    # consistent. metrics.json's "cpu_us_per_step" is the loop's CPU per control period.
    assert stats["loop_cpu_s"] > 0 and stats["finish_cpu_s"] > 0, stats
    assert metrics["cpu_us_per_step"]["dashboard"] == pytest.approx(
        1e6 * stats["loop_cpu_s"] / steps, rel=1e-12
    )
    assert all(v > 0 for v in metrics["cpu_us_per_step"].values()), metrics["cpu_us_per_step"]
    assert stats["cpu_s"] >= stats["loop_cpu_s"] + stats["finish_cpu_s"]
    assert stats["live_hz"] is None and stats["live_samples"] == 0  # no viewer: no Rerun call live


def test_the_view_starts_with_the_run(short_run):
    """`coop run` starts its plant with --await-dashboard, and the dashboard holds its token
    only once it can record: the plant waits for it, so the live samples start at k = 0
    (lockstep, on localhost Zenoh loses none), instead of catching up on the seconds its
    start-up took (the lag of 1.2-2.1 s that a real-time run showed at its start,
    BENCHMARKS.md): a dashboard that subscribed after the plant's first truths would have
    missed them, and logged fewer. The file has every step from k = 0 anyway. How far behind
    the plant the view is, "lag_s", is a speed and a benchmark's (bench_runtime.py, bench_soak.py):
    a bound of 0.25 s on its p99 here failed beside another run, at 0.69 s (benchmarks/stress,
    2026-12-25, ac2805c)."""
    out, rrd = short_run
    steps = rundir.read_metrics(out)["steps"]
    stats = json.loads((out / "dashboard.json").read_text())
    assert stats["logged_samples"] == -(-steps // TRUTH_EVERY)  # k = 0, 50, ..., every truth published
    assert stats["lag_s"]["p50"] <= stats["lag_s"]["p99"] <= stats["lag_s"]["max"], stats["lag_s"]
    t = rrd["/forces/a465/fx/measured"]["t"]
    assert t[0] == 0.0 and len(t) == steps


def test_rrd_values_are_the_truth_at_every_step(short_run):
    out, rrd = short_run
    truth = rundir.read_truth(out)
    e = rrd["/forces/a465/fx/measured"]
    t = np.array(e["t"])
    k = np.rint(t / 0.001).astype(int)
    np.testing.assert_array_equal(k, np.arange(len(truth["t"])))
    np.testing.assert_allclose(np.array(e["values"])[:, 0], truth["a465.force_world"][k, 0], atol=1e-9)
    assert np.max(np.abs(truth["a465.force_world"][k, 0])) > 5  # the run did push
    # torques: truth.npz's row k (applied over [t_k, t_k + T)), logged at t_k
    tau, t_tau = np.array(rrd["/torques/a255"]["values"]), np.array(rrd["/torques/a255"]["t"])
    np.testing.assert_array_equal(np.rint(t_tau / 0.001).astype(int), k)
    np.testing.assert_allclose(tau, truth["a255.tau"], atol=1e-9)
    # observation error: qdot_hat - qdot of the same step, truth.npz's R.qdot_est - R.qdot
    v = np.array(rrd["/errors/a465/velocity"]["values"])
    np.testing.assert_allclose(v, truth["a465.qdot_est"] - truth["a465.qdot"], atol=1e-9)
    track = np.array(rrd["/errors/a255/tracking_mm"]["values"])[:, 0]
    ref = 1e3 * np.linalg.norm(truth["a255.tip_pos"] - truth["a255.tip_pos_desired"], axis=1)
    np.testing.assert_allclose(track, ref, atol=1e-6)


# --- the worker alone, with a fake logger: no Zenoh, no Rerun -----------------------------
class _Sample:
    def __init__(self, payload: bytes):
        self.payload = self
        self._b = payload

    def to_bytes(self) -> bytes:
        return self._b


class _Logger:
    def __init__(self):
        self.batches = []

    def send(self, batch):
        self.batches.append(batch)


def _truth(k: int) -> bytes:
    z = np.zeros(3)
    rob = {r: RobotTruth(q=z + k, qdot=z + 1, tau=z, force_world=z, tip_pos=z) for r in ROBOTS}
    return TruthMsg(
        seq=k,
        sim_time_s=k * 1e-3,
        phase="lift",
        robots=rob,
        object_pos=z,
        object_quat=np.array([1.0, 0, 0, 0]),
    ).encode()


def _diag(k: int, v: float) -> bytes:
    z = np.zeros(3)
    return DiagMsg(
        seq=k,
        sim_time_s=k * 1e-3,
        q_hat=z,
        qdot_hat=z + v,
        z=z,
        s=z,
        r=z,
        q_d=z,
        lambda_d=np.zeros(1),
        compute_s=0.0,
    ).encode()


def _live(live_hz=None):
    scenario = load_scenario(bundled("short"))
    logger = _Logger()
    return LiveDashboard(scenario, "testrun", logger, live_hz=live_hz), logger


def test_the_live_viewer_gets_live_hz_samples_and_kept_has_them_all():
    """The live viewer is thinned to the first sample of every 1 / LIVE_HZ of sim time (20 Hz:
    every 5th of the 100 Hz truths); every sample is kept for the recording's fallback."""
    live, logger = _live(live_hz=live_mod.LIVE_HZ)
    for k in range(0, 1000, 10):
        live.on_truth(_Sample(_truth(k)))
    live.close()
    sent = [s.seq for b in logger.batches for s in b]
    assert sent == list(range(0, 1000, 50))
    assert [s.seq for s in live.kept] == list(range(0, 1000, 10))
    stats = live.stats()
    assert stats["live_samples"] == 20 and stats["logged_samples"] == 100 and stats["live_hz"] == 20.0


def test_with_no_viewer_the_samples_are_only_kept():
    live, _ = _live()
    live.logger, live.attached = None, False
    live.attach(None)
    for k in range(0, 50, 10):
        live.on_truth(_Sample(_truth(k)))
    live.close()
    assert [s.seq for s in live.kept] == [0, 10, 20, 30, 40] and live.sent_live == 0
    assert live.stats()["live_hz"] is None


def test_worker_pairs_diag_of_same_seq_and_counts_hostile_payloads():
    live, logger = _live()
    cb = {r: live.diag_callback(r) for r in ROBOTS}
    for k in range(0, 50):
        for r in ROBOTS:
            cb[r](_Sample(_diag(k, 0.5 + k)))
        if k % 10 == 0:
            live.on_truth(_Sample(_truth(k)))
    live.on_truth(_Sample(b"\xc1 not msgpack"))
    cb["a465"](_Sample(_truth(50)))  # a TruthMsg on a diag key, of a seq still to come: decoded, rejected
    cb["a465"](_Sample(_truth(51)))  # ... of a seq no truth will have: only its seq is read
    live.close()
    samples = [s for b in logger.batches for s in b]
    assert [s.seq for s in samples] == [0, 10, 20, 30, 40]
    for s in samples:
        for r in ROBOTS:
            assert s.qdot_hat[r][0] == 0.5 + s.seq  # the estimate of that very step
    assert live.rejects.total == 2 and live.dropped == 0 and live.unpaired == 0
    # diag 0-10 are kept before the truth stride is known; then only every 10th is decoded
    assert live.skipped == 2 * (49 - 10 - 3) + 1


def test_a_step_an_agent_skipped_is_sent_without_waiting_for_its_diag():
    """A real-time agent that skips to the newest state never sends the DiagMsg of the steps it
    skipped: once its DiagMsg of a later step arrives, the sample goes out unpaired at the next
    flush instead of after PAIR_WAIT_S (1 s), which made the live view lag 0.44 s (p50)."""
    live, logger = _live()
    cb = {r: live.diag_callback(r) for r in ROBOTS}
    for k in (0, 10, 20):
        live.on_truth(_Sample(_truth(k)))
        for r in ROBOTS:
            if not (k == 10 and r == ROBOTS[1]):  # the second robot skipped step 10
                cb[r](_Sample(_diag(k, 0.5 + k)))
    deadline = time.monotonic() + 5
    while live.logged < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    live.close()
    samples = [s for b in logger.batches for s in b]
    assert [s.seq for s in samples] == [0, 10, 20]
    assert samples[1].qdot_hat == {ROBOTS[0]: samples[1].qdot_hat[ROBOTS[0]]}  # only the first
    assert live.unpaired == 1
    # sent at the first flushes (FLUSH_S = 0.1 s), not after the 1 s pairing wait
    assert max(live.lags_s) < 0.5 * live_mod.PAIR_WAIT_S, live.lags_s


class _SlowLogger(_Logger):
    """A logger whose send takes SEND_S, as Rerun's calls do when the roles hold the cores."""

    SEND_S = 0.05

    def send(self, batch):
        time.sleep(self.SEND_S)
        super().send(batch)


def test_flush_s_is_each_sent_batchs_wall_time():
    """dashboard.json's "flush_s": p50 / p99 / max of the flushes that sent a batch, the send
    included (what a slow flush adds to the lag); None before any batch."""
    scenario = load_scenario(bundled("short"))
    logger = _SlowLogger()
    live = LiveDashboard(scenario, "testrun", logger, live_hz=None)
    assert live.stats()["flush_s"] is None
    for k in (0, 10, 20):
        live.on_truth(_Sample(_truth(k)))
    live.close()
    flush = live.stats()["flush_s"]
    assert len(live.flush_s) == len(logger.batches) >= 1
    assert _SlowLogger.SEND_S <= flush["p50"] <= flush["p99"] <= flush["max"], flush


def test_worker_drops_and_counts_when_the_queue_is_full(monkeypatch):
    monkeypatch.setattr(live_mod, "QUEUE_MAX", 5)
    live, logger = _live()
    live._stop.set()  # stop the worker, so that the queue fills up
    live.thread.join(5)
    for k in range(0, 100, 10):
        live.on_truth(_Sample(_truth(k)))
    assert live.dropped == 5 and len(live.queue) == 5
    live._stop.clear()
    live.thread = __import__("threading").Thread(target=live._work, daemon=True)
    live.thread.start()
    time.sleep(0.05)
    live.close()
    assert [s.seq for b in logger.batches for s in b] == [0, 10, 20, 30, 40]
    assert live.unpaired == 5  # no DiagMsg at all: sent with NaN observation error, counted
    assert live.stats()["dropped"] == 5


def test_wrong_viewer_is_one_sentence(tmp_path):
    env = {k: v for k, v in ENV.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    for viewer, words in (("bogus", "use one of spawn, web, none"), ("spawn", "no display")):
        p = cli(
            "run",
            "--scenario",
            "short",
            "--viewer",
            viewer,
            "--out",
            str(tmp_path / viewer),
            timeout=HANG_GUARD_S,
            env=env,
        )
        assert p.returncode == 2 and words in p.stderr and "Traceback" not in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1

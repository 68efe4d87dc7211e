"""The real-time hold logic as units (issue 12, section 2): scripted replies on a fake clock.

- :class:`plant.zenoh_exchange.ZenohExchange` in ``mode="realtime"``: zero torque before the
  first valid reply, zero-order hold of the latest valid torque on a miss, a late reply used
  if it is the newest (and counted as late), the "deadline" fault after ``silence_s`` of
  silence, and after ``FIRST_REPLY_S`` when no reply ever came.
- :class:`agents.process.AgentProcess` with ``latest_only`` (real time): it skips to the
  newest queued state, and the velocity sources integrate over the periods skipped.

Two tests guard defects they found and that are fixed: a late *first* reply was dropped, and
the plant's first poll drifted to the deadline when sleeps overshoot.

The fakes, and what each stands in for:

- :class:`FakeClock` stands in for the wall clock of ``plant.zenoh_exchange`` (its module
  ``time``: ``perf_counter``, ``sleep``, ``time``): a ``sleep`` advances it, nothing else does,
  so the timing of each scripted reply relative to the step's deadline is exact.
- :class:`FakeSession` stands in for the plant's ``zenoh.Session``: its publishers record
  what is put, and a state put lets the test's script schedule this step's torque replies
  ("the agent answers after d seconds"); its subscribers are :class:`TimedChannel`, which
  stands in for the Zenoh FIFO channel of a torque subscription (``try_recv`` returns a
  sample once the fake clock has reached its arrival time).
- For the agent, a real (local) Zenoh session is opened, but its state subscription is
  replaced by :class:`BatchChannel`, which stands in for the FIFO channel of the state
  subscriber with a scripted backlog; its torque and diag publishers by recorders.

The end-to-end counterpart (a real-time run in which one agent is frozen for 100 ms and
catches up by skipping) is in tests/system/test_faults.py.
"""

from __future__ import annotations

import heapq
import types

import numpy as np
import pytest

from bus_schema import DiagMsg, StateMsg, TorqueMsg, keys
from coop.scenario import load_scenario
from coop.scenario.io import with_overrides
from coop.scenarios import bundled
from plant import zenoh_exchange
from plant.zenoh_exchange import FIRST_REPLY_S, ExchangeFault, ZenohExchange

SHORT = load_scenario(bundled("short"))
ROBOTS = tuple(SHORT.robot_names)  # ("a465", "a255")
T = SHORT.control_period_s  # 1 ms
DEADLINE = 0.5 * T  # the exchange's default deadline: torque k due T/2 into step k
N = 3


class FakeClock:
    """Stands in for the module ``time`` of plant.zenoh_exchange (see the module docstring)."""

    def __init__(self):
        self.now = 100.0

    def perf_counter(self) -> float:
        return self.now

    def sleep(self, dt: float) -> None:
        self.now += max(float(dt), 1e-9)  # never stalls: a zero sleep still moves on

    def time(self) -> float:
        return self.now


class Sample:
    def __init__(self, key: str, payload: bytes):
        self.key_expr = key
        self.payload = types.SimpleNamespace(to_bytes=lambda: payload)
        self.attachment = None


class TimedChannel:
    """Stands in for a torque subscriber's FIFO channel: samples arrive at scripted times."""

    def __init__(self, clock: FakeClock, key: str):
        self.clock, self.key, self.queue, self.n = clock, key, [], 0

    def deliver(self, at: float, payload: bytes) -> None:
        self.n += 1
        heapq.heappush(self.queue, (at, self.n, payload))

    def try_recv(self):
        if self.queue and self.queue[0][0] <= self.clock.now:
            return Sample(self.key, heapq.heappop(self.queue)[2])
        return None

    def recv(self):  # pragma: no cover - lockstep only, never called in real time
        raise AssertionError("real time must never block in recv()")


class Recorder:
    def __init__(self, on_put=None):
        self.got, self.on_put = [], on_put

    def put(self, payload, **kw) -> None:
        self.got.append(payload)
        if self.on_put is not None:
            self.on_put(payload)


class FakeSession:
    """Stands in for the plant's zenoh.Session (see the module docstring).

    ``script(robot, k)`` is called when state k of ``robot`` is published; it returns a list
    of (delay after the publication [s], TorqueMsg) to deliver on that robot's torque key.
    """

    def __init__(self, clock: FakeClock, run: str, script):
        self.clock, self.run, self.script = clock, run, script
        self.channels: dict[str, TimedChannel] = {}

    def declare_publisher(self, key, **kw):
        for r in ROBOTS:
            if key == keys.state(self.run, r):
                return Recorder(lambda payload, r=r: self._answer(r, payload))
        return Recorder()

    def declare_subscriber(self, key):
        self.channels[key] = TimedChannel(self.clock, key)
        return self.channels[key]

    def _answer(self, robot: str, payload: bytes) -> None:
        k = StateMsg.decode(payload, key=keys.state(self.run, robot)).seq
        for delay, msg in self.script(robot, k) or ():
            self.channels[keys.torque(self.run, robot)].deliver(self.clock.now + delay, msg.encode())


def tau_of(k: int) -> TorqueMsg:
    """The scripted agent's torque for step k: distinct for every k."""
    return TorqueMsg(seq=k, tau=np.full(N, float(k + 1)), compute_s=0.0)


@pytest.fixture
def clock(monkeypatch):
    c = FakeClock()
    monkeypatch.setattr(zenoh_exchange, "time", c)
    return c


def make_exchange(clock, script, **kw) -> ZenohExchange:
    run = keys.new_run_id()
    ex = ZenohExchange(
        FakeSession(clock, run, script),
        run,
        SHORT,
        dict.fromkeys(ROBOTS, N),
        mode="realtime",
        truth_every=0,
        **kw,
    )
    return ex


def step(ex: ZenohExchange, k: int) -> dict[str, TorqueMsg]:
    states = {r: StateMsg(seq=k, sim_time_s=k * T, q=np.zeros(N)) for r in ROBOTS}
    return {r: tau for r, (tau, _) in ex(states, {}).items()}


ON_TIME = 0.2 * T  # well before the deadline, T/2
LATE = 0.8 * T  # after the deadline of its step, before the next step starts


def test_zero_torque_before_the_first_valid_reply(clock):
    """No reply, then a malformed one (NaN, rejected): the plant applies zero torque, never a
    guess; the first valid reply is used from its own step on."""

    def script(robot, k):
        if k == 1:
            return [(ON_TIME, TorqueMsg._trusted(1, np.full(N, np.nan), 0.0, None, None, None, 0))]
        return [(ON_TIME, tau_of(k))] if k >= 2 else []

    ex = make_exchange(clock, script)
    for k in (0, 1):
        got = step(ex, k)
        for r in ROBOTS:
            assert np.array_equal(got[r].tau, np.zeros(N)), got[r]
    assert ex.rejects.as_dict()["non_finite"] == len(ROBOTS)
    got = step(ex, 2)
    assert all(np.array_equal(got[r].tau, tau_of(2).tau) for r in ROBOTS)
    assert ex.miss == dict.fromkeys(ROBOTS, 2) and ex.late == dict.fromkeys(ROBOTS, 0)


def test_a_period_that_starts_late_is_measured(clock):
    """period_start_late_us: when step k's states go out, after start + k T. On the fake
    clock a sleep ends exactly on time, so every step is 0 µs late but step 3, which the
    test starts 300 µs after its time (the plant's previous step overran)."""
    ex = make_exchange(clock, lambda robot, k: [(ON_TIME, tau_of(k))])
    for k in range(6):
        if k == 3:
            clock.now = ex.clock.start + 3 * T + 300e-6  # type: ignore[operator]
        step(ex, k)
    late = ex.timing_metrics()["period_start_late_us"]
    assert late["max"] == pytest.approx(300.0, abs=1e-3)
    assert late["p50"] == pytest.approx(0.0, abs=1e-3)
    assert ex.miss == dict.fromkeys(ROBOTS, 0)  # 0.3 ms late + 0.2 ms answer: inside 0.5 ms


def test_a_miss_holds_the_latest_valid_torque(clock):
    """Step 1's reply never comes: step 1 applies step 0's torque (zero-order hold)."""
    ex = make_exchange(clock, lambda robot, k: [] if k == 1 else [(ON_TIME, tau_of(k))])
    assert step(ex, 0)["a465"].seq == 0
    got = step(ex, 1)
    assert all(got[r].seq == 0 and np.array_equal(got[r].tau, tau_of(0).tau) for r in ROBOTS)
    assert step(ex, 2)["a465"].seq == 2
    assert ex.miss == dict.fromkeys(ROBOTS, 1)


def test_a_late_reply_is_used_if_it_is_the_newest(clock):
    """Reply 1 misses its deadline and arrives during step 2, whose own reply never comes:
    step 1 holds torque 0, step 2 applies the late torque 1 (the newest valid one), and it is
    counted as late. Then reply 3 is late too but step 4's own reply is on time: step 4 uses
    its own, not the older late one; and step 5 (no reply) holds torque 4, not 3."""

    def script(robot, k):
        if robot == "a255":
            return [(ON_TIME, tau_of(k))]
        return {
            0: [(ON_TIME, tau_of(0))],
            1: [(T + 0.1 * T, tau_of(1))],
            2: [],
            3: [(T + 0.1 * T, tau_of(3))],
            4: [(ON_TIME, tau_of(4))],
            5: [],
        }[k]

    ex = make_exchange(clock, script)
    applied = [step(ex, k)["a465"].seq for k in range(6)]
    assert applied == [0, 0, 1, 1, 4, 4], applied
    assert ex.late["a465"] == 2 and ex.miss["a465"] == 4  # late: replies 1, 3; missed: 1, 2, 3, 5
    assert ex.late["a255"] == 0 and ex.miss["a255"] == 0


def test_a_late_first_reply_replaces_the_zero_placeholder(clock):
    """Reply 0 misses its deadline (a cold first step) and arrives during step 1, whose own
    reply never comes: it is the newest valid torque, so step 1 should apply it rather than
    go on with zero torque."""
    ex = make_exchange(clock, lambda robot, k: [(LATE + 0.5 * T, tau_of(0))] if k == 0 else [])
    assert not step(ex, 0)["a465"].tau.any()
    got = step(ex, 1)
    assert ex.late["a465"] == 1  # it did arrive, and was counted
    assert np.array_equal(got["a465"].tau, tau_of(0).tau), got["a465"]


class OversleepingClock(FakeClock):
    """A FakeClock whose sleep overshoots by 60 us, as Linux's does (timer slack and the
    wake-up: 50-100 us measured on this VM, BENCHMARKS.md)."""

    def sleep(self, dt: float) -> None:
        self.now += max(float(dt), 1e-9) + 60e-6


def test_the_first_poll_tracks_the_arrival_of_the_torques(monkeypatch):
    """Torques always arrive 200 us after the state. With an exact clock the latency the
    plant records is 205 us; with a sleep that overshoots by 60 us it should stay within
    that overshoot of the arrival, not drift to the deadline (500 us at T = 1 ms)."""
    clock = OversleepingClock()
    monkeypatch.setattr(zenoh_exchange, "time", clock)
    ex = make_exchange(clock, lambda robot, k: [(200e-6, tau_of(k))])
    for k in range(3000):
        step(ex, k)
    assert ex.miss == dict.fromkeys(ROBOTS, 0)
    latency_us = np.median(ex.latency_s["a465"][-500:]) * 1e6
    assert latency_us < 260, latency_us  # measured 206 us (before the fix: 500 us, the deadline)


def test_an_older_late_reply_never_replaces_a_newer_held_one(clock):
    """Reply 1 arrives after reply 2 (reordered): the sequence guard rejects it as stale and
    the held torque stays 2's."""

    def script(robot, k):
        return {0: [(ON_TIME, tau_of(0))], 1: [(2 * T + LATE, tau_of(1))], 2: [(ON_TIME, tau_of(2))]}.get(
            k, []
        )

    ex = make_exchange(clock, script)
    applied = [step(ex, k)["a465"].seq for k in range(5)]
    assert applied == [0, 0, 2, 2, 2], applied
    assert ex.rejects.as_dict()["stale_seq"] == len(ROBOTS)


def test_silence_after_valid_replies_is_a_deadline_fault(clock):
    """Replies stop after step 2 (a frozen agent): a "deadline" fault once no valid torque
    came for silence_s, with the hold applied until then."""
    silence = 0.05
    ex = make_exchange(clock, lambda robot, k: [(ON_TIME, tau_of(k))] if k <= 2 else [], silence_s=silence)
    last_ok = None
    with pytest.raises(ExchangeFault) as fault:
        for k in range(1000):
            got = step(ex, k)
            assert got["a465"].seq == min(k, 2)
            last_ok = k
    # Reply 2 came at 2 T + 0.2 T; the fault is the first deadline (k T + T/2) more than
    # silence_s after it.
    expected = int(np.floor((2 * T + ON_TIME + silence - DEADLINE) / T)) + 1
    assert fault.value.kind == "deadline" and fault.value.step == expected == last_ok + 1, (
        fault.value.step,
        expected,
    )
    assert fault.value.role == f"agent/{ROBOTS[0]}"  # both silent: the first in the scenario's order


def test_no_first_reply_within_first_reply_s_is_a_deadline_fault(clock):
    """No agent ever answers: zero torque until FIRST_REPLY_S (2 s), then the fault."""
    ex = make_exchange(clock, lambda robot, k: [])
    with pytest.raises(ExchangeFault) as fault:
        for k in range(round(2 * FIRST_REPLY_S / T)):
            got = step(ex, k)
            assert not got["a465"].tau.any()
    expected = int(np.floor((FIRST_REPLY_S - DEADLINE) / T)) + 1
    assert fault.value.kind == "deadline" and abs(fault.value.step - expected) <= 1, fault.value.step


# --- the agent: skip to the newest state, integrate over the periods skipped ---


class BatchChannel:
    """Stands in for the agent's state subscriber (a Zenoh FIFO channel) with a scripted
    backlog: ``batches`` is a list of lists of samples; ``recv()`` returns the first sample of
    the next batch, ``try_recv()`` the rest of that batch, then None (what arrived while the
    agent computed). After the last batch, ``recv()`` ends the run as an EndMsg would."""

    def __init__(self, agent, batches):
        self.agent, self.batches, self.current = agent, [list(b) for b in batches], []

    def recv(self):
        if not self.batches:
            self.agent.finish(0, "end of the scripted states")
            return None
        self.current = self.batches.pop(0)
        return self.current.pop(0)

    def try_recv(self):
        return self.current.pop(0) if self.current else None


def states_for(scenario, robot: str, seqs):
    """Plausible measured positions: q_d(0) plus a slow ramp, per seq."""
    from agents.controller import initial_joint_positions

    q0 = initial_joint_positions(scenario, robot)
    ramp = np.array([0.3, -0.2, 0.1])  # rad/s
    return {k: StateMsg(seq=k, sim_time_s=k * T, q=q0 + ramp * k * T) for k in seqs}


def run_agent(scenario, robot, batches_of_seqs, monkeypatch):
    """An AgentProcess (real-time: latest_only) served the scripted states; what it published."""
    from agents.process import AgentProcess
    from coop.runtime.session import free_port, local_endpoint, make_config, open_session

    run = keys.new_run_id()
    seqs = sorted({k for b in batches_of_seqs for k in b})
    msgs = states_for(scenario, robot, seqs)
    with open_session(make_config(listen=[local_endpoint(free_port())])) as session:
        agent = AgentProcess(session, run, scenario, robot, latest_only=True)
        key = keys.state(run, robot)
        agent.state_sub = BatchChannel(
            agent, [[Sample(key, msgs[k].encode()) for k in b] for b in batches_of_seqs]
        )
        agent.tau_pub, agent.diag_pub = Recorder(), Recorder()  # stand in for the publishers
        assert agent.wait(5.0) == 0
    torques = [TorqueMsg.decode(p, key=keys.torque(run, robot), n=N) for p in agent.tau_pub.got]
    diags = [DiagMsg.decode(p, key=keys.diag(run, robot), n=N) for p in agent.diag_pub.got]
    return agent, msgs, torques, diags


@pytest.mark.bus  # a real Zenoh session in this process
def test_the_agent_skips_to_the_newest_state_and_the_observer_is_carried_over_the_gap(monkeypatch):
    """States 1-4 queue up while the agent computes state 0: it answers 0 and 4 only. Each
    observer update is one period, and before it measures state 4 the observer is carried
    over the 3 periods without a measurement along the desired path (agents/observer.py):
    by q_d(4 T) - q_d(T). Its torque is bit-identical to a node that was given states 0 and 4
    alone, and differs from one that processed every state and from one that saw no gap."""
    from agents.node import AgentNode
    from agents.observer import Observer
    from agents.process import own_part

    robot = "a465"
    calls = []
    update = Observer.update
    monkeypatch.setattr(
        Observer,
        "update",
        lambda self, z, qh, qdd, periods=1: (calls.append(periods), update(self, z, qh, qdd, periods))[1],
    )
    skips = []
    skip = Observer.skip
    monkeypatch.setattr(
        Observer, "skip", lambda self, dq, dqd: (skips.append(dq.copy()), skip(self, dq, dqd))[1]
    )
    agent, msgs, torques, _ = run_agent(SHORT, robot, [[0], [1, 2, 3, 4], [5]], monkeypatch)
    assert [t.seq for t in torques] == [0, 4, 5] and agent.skipped == 3 and agent.steps == 3
    assert calls == [1, 1, 1], calls
    parts = agent.node.controller.time_parts
    assert len(skips) == 1
    np.testing.assert_array_equal(skips[0], parts(4 * T).desired.q_d - parts(1 * T).desired.q_d)

    def node_tau(seqs, periods_one=False):
        node = AgentNode(own_part(SHORT, robot), robot)
        out = None
        for k in seqs:
            if periods_one and k == 4:
                node.last_seq = 3  # pretend state 3 was processed: step 4 spans one period
            out, _ = node.on_state(msgs[k], defer=True)
            node.prepare(k + 1)
        return out.tau

    # The torque of step 5 depends on the carry before step 4 (and step 4's own update).
    tau5 = torques[-1].tau
    assert np.array_equal(tau5, node_tau([0, 4, 5]))
    assert not np.allclose(tau5, node_tau([0, 1, 2, 3, 4, 5]), rtol=0, atol=1e-6)
    # At rest near t = 0 the desired path hardly moves over the gap, so a node that saw no gap
    # (the one-period updates alone) computes nearly this torque: the carry is the path's motion.
    assert np.abs(skips[0]).max() < 1e-9
    np.testing.assert_allclose(tau5, node_tau([0, 4, 5], periods_one=True), rtol=0, atol=1e-6)


@pytest.mark.bus  # a real Zenoh session in this process
def test_the_difference_over_skipped_states_divides_by_the_whole_gap(monkeypatch):
    """The difference variant after a skip from state 0 to state 5: qdot_hat is
    (q_5 - q_0) / (5 T), the ramp's slope, in the torque and the diag it sent (not 5x it)."""
    scenario = with_overrides(SHORT, velocity="difference")
    agent, msgs, torques, diags = run_agent(scenario, "a255", [[0], [1, 2, 3, 4, 5]], monkeypatch)
    assert [t.seq for t in torques] == [0, 5] and agent.skipped == 4
    slope = (msgs[5].q - msgs[0].q) / (5 * T)
    np.testing.assert_allclose(slope, [0.3, -0.2, 0.1], rtol=1e-9)
    np.testing.assert_allclose(torques[-1].qdot_hat, slope, rtol=0, atol=1e-12)
    np.testing.assert_allclose(diags[-1].qdot_hat, slope, rtol=0, atol=1e-12)

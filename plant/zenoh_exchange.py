"""The plant's side of the bus: the exchange that :class:`plant.loop.PlantLoop` calls each step.

Each step k it publishes every robot's StateMsg k on that robot's own key, then collects
TorqueMsg k from every agent (it carries the agent's qdot_hat and q_d, which the plant
records; the DiagMsgs go to the dashboard only). The torque subscribers are FIFO channels
that the plant's own thread drains: no Python callback thread sits between Zenoh and the
loop (each one cost a thread wake-up and two GIL hand-offs per message, BENCHMARKS.md), and
all decoding and checking happens on the plant's thread, so the bookkeeping needs no lock.
Lockstep blocks in ``recv()``; real time polls with ``try_recv()`` and sleeps, since ``recv()``
has no timeout and the deadline must be kept to the tens of µs (:mod:`plant.period_clock`
says when). Rare events (an agent's liveliness token gone, a lockstep timeout) wake a blocked
``recv()`` with a session-local sample (:data:`WAKE`), which never leaves this process.

Two modes:

- ``lockstep``: wait for every reply of step k; a reply missing after ``timeout_s`` is a
  fault (:class:`ExchangeFault`). The numbers are the in-process ones, bit for bit.
- ``realtime``: step k starts at wall time start + k T. Replies of step k are awaited until
  start + k T + deadline; a robot whose torque k is not there by then keeps its latest valid
  torque (zero-order hold) and counts a deadline miss. Replies of step k that arrive later
  are counted as late and still used if they are the newest.

Every payload is untrusted: a failed decode or sequence check is counted in ``rejects`` and
the payload dropped, never applied; a sample whose key is not the one subscribed to counts
as "wrong_key". Only a well-formed message whose seq is exactly the step being collected can
be used: replays (stale or duplicate seq) and messages from the future are rejected. What
this layer cannot tell apart is a forged, well-formed message with the right seq that
arrives before the agent's own; keeping strangers off the torque keys is the job of
Zenoh's access control (README, "Safety and security").

Faults (:class:`ExchangeFault`, with the role, the kind and the wall time it was detected):
"agent_gone" (the agent's liveliness token disappeared: a SIGKILLed process's within a few
ms), "timeout" (lockstep: a reply missing after ``timeout_s``), "deadline" (real time: no
valid torque at all, late ones included, from one agent for ``silence_s``, i.e. a frozen
agent, whose token would only go at its lease). Deadline misses alone are not a fault:
on 2 shared cores a slow but alive agent misses many, and the zero-order hold covers them.
"""

from __future__ import annotations

import threading
import time
from collections import deque

import numpy as np
import zenoh

from bus_schema import (
    BusSchemaError,
    RejectCounter,
    RobotTruth,
    SequenceGuard,
    TorqueMsg,
    TruthMsg,
    keys,
    topology,
)
from coop.results.percentiles import KEYS, percentiles
from plant.exchange import ExchangeFault
from plant.period_clock import PeriodClock
from plant.zero_order_hold import ZeroOrderHold

__all__ = ["ExchangeFault", "ZenohExchange"]

TAU, GONE = "tau", "gone"


#: Real time: an agent from which no valid torque (late ones included) arrived for this
#: long is frozen: a fault [s]. libfranka stops after 20 lost packets in a row (20 ms at
#: 1 kHz); an agent on 2 shared cores can be late for longer and still be alive.
SILENCE_S = 0.25
#: Real time: the agents' first torque may take this long after the first state [s].
FIRST_REPLY_S = 2.0
#: Lockstep: how often the watchdog looks for a reply overdue by ``timeout_s`` [s]; the
#: timeout is thus kept to within this.
WATCHDOG_S = 0.05
#: Lockstep: how long close() waits for the watchdog's last wake-up put to return [s] (a guard:
#: a session-local put, microseconds).
WATCHDOG_JOIN_S = 5.0
#: Attachment of the session-local samples that wake the plant's blocked ``recv()``.
WAKE = b"coop-wake"


class ZenohExchange:
    """Publish states, collect torques and diagnostics, over one Zenoh session.

    Args:
        session: an open zenoh.Session.
        run: run id (key namespace).
        scenario: the scenario (robot names, control period T [s], phases).
        n: robot name -> number of joints.
        mode: ``"lockstep"`` or ``"realtime"``.
        timeout_s: lockstep: longest wait for a reply [s].
        deadline_s: realtime: time after the start of step k by which torque k must be in [s].
        truth_every: publish a TruthMsg every this many steps (0: never) [steps].
        object_pose: callable returning the object's (pos [m], quat wxyz), for the TruthMsg.
        net: :class:`coop.runtime.netfault.NetFaults` to inject on the state and truth puts, or None.
        plant_slip: realtime: ``"pause"`` (a plant that wakes more than a period late pauses
            the simulated world) or ``"catch-up"`` (strict wall clock), :mod:`plant.period_clock`.
    """

    def __init__(
        self,
        session,
        run: str,
        scenario,
        n: dict[str, int],
        *,
        mode: str = "lockstep",
        timeout_s: float = 1.0,
        deadline_s: float | None = None,
        truth_every: int = 10,
        object_pose=None,
        silence_s: float = SILENCE_S,
        net=None,
        plant_slip: str = "pause",
    ):
        self._object_pose = object_pose
        self.run, self.scenario, self.n, self.mode = run, scenario, n, mode
        self.realtime = mode == "realtime"  # read at every step: decided once
        self.names = tuple(scenario.robot_names)
        self.timeout_s = timeout_s
        self.T = scenario.control_period_s
        self.deadline_s = 0.5 * self.T if deadline_s is None else deadline_s
        self.truth_every = truth_every
        self.rejects = RejectCounter()
        self._events: deque = deque()  # (GONE, robot, detected_unix_s), from Zenoh's threads
        bus = topology.role_keys(run, topology.PLANT, self.names)  # the plant's row of the table
        block = zenoh.CongestionControl.BLOCK  # lockstep must never lose a state silently
        # express: sent at once, not batched with what follows (BENCHMARKS.md, the floor)
        self.state_pubs = {
            r: session.declare_publisher(key, congestion_control=block, express=True)
            for r, key in bus.publishes[keys.STATE].items()
        }
        self.truth_pub = session.declare_publisher(bus.publishes[keys.TRUTH][None])
        if net is not None:  # injected network faults (coop.runtime.netfault), off by default
            self.state_pubs = {r: net.wrap(p, "state", r) for r, p in self.state_pubs.items()}
            self.truth_pub = net.wrap(self.truth_pub, "truth")
        self.guards = {}
        self.subs = {}
        self._wakes = {}
        local = zenoh.Locality.SESSION_LOCAL
        for r in self.names:
            key = bus.subscribes[keys.TORQUE][r]
            self.guards[TAU, r] = SequenceGuard(key)
            self.subs[r] = session.declare_subscriber(key)  # FIFO channel, drained in _collect
            self._wakes[r] = session.declare_publisher(key, allowed_destination=local)
        self._waiting_since: float | None = None  # perf_counter when the wait began
        self.plant_slip = plant_slip
        pause = plant_slip == "pause"
        self.clock = PeriodClock(self.T, self.deadline_s, time.perf_counter, time.sleep, pause)  # real time
        self._closed = threading.Event()
        self._watchdog_thread: threading.Thread | None = None
        if mode == "lockstep":
            watchdog = threading.Thread(target=self._watchdog, name="exchange-watchdog", daemon=True)
            watchdog.start()
            self._watchdog_thread = watchdog
        # Step bookkeeping [s on time.perf_counter's clock].
        self.sent_at: dict[int, float] = {}
        self.latency_s: dict[str, list[float]] = {r: [] for r in self.names}
        self.hold = ZeroOrderHold(n, silence_s, FIRST_REPLY_S)  # real time
        self.miss, self.late = self.hold.miss, self.hold.late
        self.k = -1
        self.wait_s = 0.0  # wall time spent waiting for torques [s]

    def agent_gone(self, robot: str) -> None:
        """Called (from any thread) when an agent's liveliness token disappears."""
        self._events.append((GONE, robot, time.time()))
        self._wake_all()

    def _wake_all(self) -> None:
        for pub in self._wakes.values():
            pub.put(b"", attachment=WAKE)

    def _watchdog(self) -> None:
        # Lockstep's recv() has no timeout: wake it once a reply is overdue.
        while not self._closed.wait(WATCHDOG_S):
            since = self._waiting_since
            if since is not None and time.perf_counter() - since > self.timeout_s:
                self._wake_all()

    def close(self) -> None:
        """Stop the watchdog and wait for it (the session's close ends the subscriptions): a
        daemon thread still inside a put() at the interpreter's end is killed in Zenoh's Rust
        frames, an abort (the agent's start-up timer did so: BENCHMARKS.md, 2026-12-24)."""
        self._closed.set()
        if self._watchdog_thread is not None:
            self._watchdog_thread.join(WATCHDOG_JOIN_S)

    # --- one step ---
    def __call__(self, states: dict, truths: dict, during=None) -> dict:
        """Step k: publish the states, run ``during()`` (the plant's recording) and the
        TruthMsg while the agents compute, then collect the torques."""
        k = next(iter(states.values())).seq
        self.k = k
        if self.realtime:
            slip_s = self.clock.slip_s
            now = self.clock.period_start(k)
            if self.clock.pause and self.clock.slip_s > slip_s:
                # The world paused: the agents' silence during the plant's own stall is none.
                self.hold.paused(self.clock.slip_s - slip_s)
        else:
            now = time.perf_counter()
        self.sent_at[k] = now
        self.sent_at.pop(k - 1000, None)  # keep a second of history for late replies
        for r in self.names:
            self.state_pubs[r].put(states[r].encode())
        if during is not None:
            during()
        if self.truth_every and k % self.truth_every == 0:
            self._publish_truth(k, truths)
        until = self.clock.deadline(k) if self.realtime else now + self.timeout_s
        waited = time.perf_counter()
        got = self._collect(k, until)
        self.wait_s += time.perf_counter() - waited
        replies = {}
        for r in self.names:
            tau = got.get((TAU, r))
            if tau is None:  # only in real time: lockstep raised already
                tau = self.hold.at_deadline(r, k, self.clock.start, time.perf_counter())  # type: ignore[arg-type]
            else:
                tau = self.hold.in_time(r, tau)
            replies[r] = (tau, None)
        return replies

    def _collect(self, k: int, until: float) -> dict:
        """Replies of step k, until all are in or the wall clock reaches ``until``."""
        want = set(self.names)
        got: dict = {}
        self._waiting_since = time.perf_counter()
        if self.realtime:
            self.clock.begin_wait(self._waiting_since)
        try:
            while want:
                for r in tuple(want):
                    sub = self.subs[r]
                    while r in want and (sample := sub.try_recv()) is not None:
                        self._take(k, r, sample, got, want)
                self._check_events(k)
                if not want:
                    break
                now = time.perf_counter()
                if now >= until:
                    if self.realtime:
                        return got
                    missing = ", ".join(f"tau of {r}" for r in sorted(want))
                    raise ExchangeFault(
                        f"no {missing} for step {k} within {self.timeout_s:g} s",
                        role=f"agent/{min(want)}",
                        kind="timeout",
                        step=k,
                        waited_s=now - self.sent_at[k],
                    )
                if self.realtime:
                    self.clock.poll(now, until)
                else:  # block on one missing robot; the watchdog or agent_gone wakes us
                    r = min(want)
                    self._take(k, r, self.subs[r].recv(), got, want)
        finally:
            self._waiting_since = None
        return got

    def _check_events(self, k: int) -> None:
        if self._events:
            _, r, detected = self._events.popleft()
            raise ExchangeFault(
                f"the agent of {r} went away at step {k}",
                role=f"agent/{r}",
                kind="agent_gone",
                step=k,
                detected_unix_s=detected,
            )

    def _take(self, k: int, r: str, sample, got: dict, want: set) -> None:
        """Handle one sample from robot r's torque channel while collecting step k."""
        arrived = time.perf_counter()
        payload = sample.payload.to_bytes()
        if not payload:
            att = sample.attachment
            if att is not None and att.to_bytes() == WAKE:
                self._check_events(k)  # a wake carries nothing; what woke us is looked at
                return
        msg = self._decode(TAU, r, str(sample.key_expr), payload, k)
        if msg is None:
            return
        self.hold.heard_from(r, arrived)
        sent = self.sent_at.get(msg.seq)
        if sent is not None:
            self.latency_s[r].append(arrived - sent)
        if msg.seq == k:
            got[TAU, r] = msg
            want.discard(r)
            if self.realtime:
                self.clock.found(arrived)
        elif msg.seq < k:  # a late reply of an earlier step (real time only: lockstep waits)
            self.hold.late_reply(r, msg)

    def _decode(self, kind: str, r: str, key: str, payload: bytes, k: int):
        guard = self.guards[kind, r]
        try:
            if key != guard.key:  # Zenoh delivers only what matches; checked all the same
                raise BusSchemaError(key, "wrong_key", f"expected {guard.key!r}")
            msg = TorqueMsg.decode(payload, key=key, n=self.n[r])
            guard.check(msg.seq, expected=k)
        except BusSchemaError as error:
            self.rejects.add(error)
            return None
        guard.accept(msg.seq)
        return msg

    def _publish_truth(self, k: int, truths: dict) -> None:
        t = k * self.T
        robots = {
            r: RobotTruth(q=tr.q, qdot=tr.qdot, tau=tr.tau, force_world=tr.force_world, tip_pos=tr.tip_pos)
            for r, tr in truths.items()
        }
        pos, quat = self._object_pose() if self._object_pose else (np.zeros(3), np.array([1.0, 0, 0, 0]))
        msg = TruthMsg(
            seq=k,
            sim_time_s=t,
            phase=self.scenario.phase_at(t).name,
            robots=robots,
            object_pos=pos,
            object_quat=quat,
        )
        self.truth_pub.put(msg.encode())

    # --- for metrics.json ---
    def timing_metrics(self) -> dict:
        """Latency percentiles [µs] and (real time) deadline misses."""
        lat = np.concatenate([np.asarray(v) for v in self.latency_s.values()])
        out = {"latency_us": _percentiles_us(lat)}
        steps = self.k + 1
        if self.realtime:
            count = sum(self.miss.values())
            out["deadline_miss"] = {
                "count": count,
                "ratio": count / (steps * len(self.names)) if steps > 0 else 0.0,
                "per_robot": dict(self.miss),  # type: ignore[dict-item]
                "late": dict(self.late),  # type: ignore[dict-item]
                "deadline_s": self.deadline_s,
            }
            out["period_start_late_us"] = _percentiles_us(self.clock.start_late_s)
            out["plant_polls_per_step"] = self.clock.polls / steps if steps > 0 else 0.0  # type: ignore[assignment]
            out["plant_slip"] = {  # type: ignore[assignment]
                "count": self.clock.slips,
                "total_s": self.clock.slip_s,
                "mode": self.plant_slip,
            }
        out["bus_rejects"] = self.rejects.as_dict()  # type: ignore[assignment]
        out["plant_wait_s"] = self.wait_s  # type: ignore[assignment]
        return out


def _percentiles_us(seconds) -> dict:
    """p50, p99 and max of durations in seconds, in µs (None each for no sample: the keys
    of metrics.json are there whatever the run)."""
    return percentiles(seconds, 1e6) or dict.fromkeys(KEYS)

"""The plant's side of the bus: the exchange that :class:`plant.loop.PlantLoop` calls each step.

Each step k it publishes every robot's StateMsg k on that robot's own key, then collects
TorqueMsg k and DiagMsg k from every agent. Zenoh calls the subscribers' callbacks on its
own threads; they only stamp the arrival time and queue the raw bytes, and all decoding and
checking happens here on the plant's thread, so the bookkeeping needs no lock.

Two modes:

- ``lockstep``: wait for every reply of step k; a reply missing after ``timeout_s`` is a
  fault (:class:`ExchangeFault`). The numbers are the in-process ones, bit for bit.
- ``realtime``: step k starts at wall time start + k T. Replies of step k are awaited until
  start + k T + deadline; a robot whose torque k is not there by then keeps its latest valid
  torque (zero-order hold) and counts a deadline miss. Replies of step k that arrive later
  are counted as late and still used if they are the newest.

Every payload is untrusted: a failed decode or sequence check is counted in ``rejects`` and
the payload dropped, never applied.
"""

from __future__ import annotations

import queue
import time

import numpy as np

import zenoh
from bus_schema import (BusSchemaError, DiagMsg, RejectCounter, RobotTruth, SequenceGuard,
                        TorqueMsg, TruthMsg, keys)
from coop.errors import CoopError

TAU, DIAG, GONE = "tau", "diag", "gone"


class ExchangeFault(CoopError):
    """The plant cannot go on: a reply timed out in lockstep, or an agent went away."""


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
    """

    def __init__(self, session, run: str, scenario, n: dict[str, int], *, mode: str = "lockstep",
                 timeout_s: float = 1.0, deadline_s: float | None = None, truth_every: int = 10,
                 object_pose=None):
        self._object_pose = object_pose
        self.run, self.scenario, self.n, self.mode = run, scenario, n, mode
        self.names = tuple(scenario.robot_names)
        self.timeout_s = timeout_s
        self.T = scenario.control_period_s
        self.deadline_s = 0.5 * self.T if deadline_s is None else deadline_s
        self.truth_every = truth_every
        self.rejects = RejectCounter()
        self.inbox: queue.SimpleQueue = queue.SimpleQueue()
        block = zenoh.CongestionControl.BLOCK  # lockstep must never lose a state silently
        self.state_pubs = {r: session.declare_publisher(keys.state(run, r), congestion_control=block)
                           for r in self.names}
        self.truth_pub = session.declare_publisher(keys.truth(run))
        self.guards = {}
        self.subs = []
        for r in self.names:
            for kind, key in ((TAU, keys.torque(run, r)), (DIAG, keys.diag(run, r))):
                self.guards[kind, r] = SequenceGuard(key)
                self.subs.append(session.declare_subscriber(key, self._callback(kind, r, key)))
        # Step bookkeeping [s on time.perf_counter's clock].
        self.sent_at: dict[int, float] = {}
        self.latency_s = {r: [] for r in self.names}
        self.held: dict[str, tuple] = {}
        self.miss = dict.fromkeys(self.names, 0)
        self.late = dict.fromkeys(self.names, 0)
        self.start: float | None = None
        self.k = -1

    def _callback(self, kind: str, robot: str, key: str):
        put = self.inbox.put

        def on_sample(sample) -> None:
            # Zenoh's thread: no decoding here, just hand the bytes over with their time.
            put((kind, robot, key, sample.payload.to_bytes(), time.perf_counter()))

        return on_sample

    def agent_gone(self, robot: str) -> None:
        """Called (from any thread) when an agent's liveliness token disappears."""
        self.inbox.put((GONE, robot, "", b"", time.perf_counter()))

    # --- one step ---
    def __call__(self, states: dict, truths: dict) -> dict:
        k = next(iter(states.values())).seq
        self.k = k
        if self.truth_every and k % self.truth_every == 0:
            self._publish_truth(k, truths)
        if self.mode == "realtime":
            if self.start is None:
                self.start = time.perf_counter()
            pause = self.start + k * self.T - time.perf_counter()
            if pause > 0:
                time.sleep(pause)
        now = time.perf_counter()
        self.sent_at[k] = now
        self.sent_at.pop(k - 1000, None)  # keep a second of history for late replies
        for r in self.names:
            self.state_pubs[r].put(states[r].encode())
        if self.mode == "realtime":
            until = self.start + k * self.T + self.deadline_s
        else:
            until = now + self.timeout_s
        got = self._collect(k, until)
        replies = {}
        for r in self.names:
            tau, diag = got.get((TAU, r)), got.get((DIAG, r))
            if tau is None:  # only in real time: lockstep raised already
                self.miss[r] += 1
                tau = self.held.get(r, (None, None))[0]
                if tau is None:  # nothing valid yet: no torque rather than a guess
                    tau = self._zero_torque(k, r)
            replies[r] = (tau, diag if diag is not None else self.held.get(r, (None, None))[1])
            self.held[r] = replies[r]
        return replies

    def _zero_torque(self, k: int, robot: str) -> TorqueMsg:
        return TorqueMsg(seq=k, tau=np.zeros(self.n[robot]), compute_s=0.0)

    def _collect(self, k: int, until: float) -> dict:
        """Replies of step k, until all are in or the wall clock reaches ``until``."""
        want = {(kind, r) for r in self.names for kind in (TAU, DIAG)}
        got: dict = {}
        while want:
            remaining = until - time.perf_counter()
            try:
                item = self.inbox.get(timeout=remaining) if remaining > 0 else self.inbox.get_nowait()
            except queue.Empty:
                if self.mode == "realtime":
                    return got
                missing = ", ".join(f"{kind} of {r}" for kind, r in sorted(want))
                raise ExchangeFault(f"no {missing} for step {k} within {self.timeout_s:g} s") from None
            kind, r, key, payload, arrived = item
            if kind == GONE:
                raise ExchangeFault(f"the agent of {r} went away at step {k}")
            msg = self._decode(kind, r, key, payload, k)
            if msg is None:
                continue
            if kind == TAU:
                sent = self.sent_at.get(msg.seq)
                if sent is not None:
                    self.latency_s[r].append(arrived - sent)
                if msg.seq < k:  # real time only: a late reply of an earlier step
                    self.late[r] += 1
            if msg.seq == k:
                got[kind, r] = msg
                want.discard((kind, r))
            elif self.mode == "realtime":
                self._hold_newer(kind, r, msg)
        return got

    def _hold_newer(self, kind: str, r: str, msg) -> None:
        # A late reply is still the newest valid one: zero-order hold uses it from now on.
        tau, diag = self.held.get(r, (None, None))
        if kind == TAU and (tau is None or msg.seq > tau.seq):
            self.held[r] = (msg, diag)
        elif kind == DIAG and (diag is None or msg.seq > diag.seq):
            self.held[r] = (tau, msg)

    def _decode(self, kind: str, r: str, key: str, payload: bytes, k: int):
        guard = self.guards[kind, r]
        try:
            if kind == TAU:
                msg = TorqueMsg.decode(payload, key=key, n=self.n[r])
            else:
                msg = DiagMsg.decode(payload, key=key, n=self.n[r])
            guard.check(msg.seq, expected=k)
        except BusSchemaError as error:
            self.rejects.add(error)
            return None
        guard.accept(msg.seq)
        return msg

    def _publish_truth(self, k: int, truths: dict) -> None:
        t = k * self.T
        robots = {r: RobotTruth(q=tr.q, qdot=tr.qdot, tau=tr.tau, force_world=tr.force_world,
                                tip_pos=tr.tip_pos) for r, tr in truths.items()}
        pos, quat = self._object_pose() if self._object_pose else (np.zeros(3), np.array([1.0, 0, 0, 0]))
        msg = TruthMsg(seq=k, sim_time_s=t, phase=self.scenario.phase_at(t).name, robots=robots,
                       object_pos=pos, object_quat=quat)
        self.truth_pub.put(msg.encode())

    # --- for metrics.json ---
    def timing_metrics(self) -> dict:
        """Latency percentiles [µs] and (real time) deadline misses."""
        lat = np.concatenate([np.asarray(v) for v in self.latency_s.values()]) * 1e6
        out = {"latency_us": {
            "p50": float(np.percentile(lat, 50)) if lat.size else None,
            "p99": float(np.percentile(lat, 99)) if lat.size else None,
            "max": float(lat.max()) if lat.size else None,
        }}
        steps = self.k + 1
        if self.mode == "realtime":
            count = sum(self.miss.values())
            out["deadline_miss"] = {
                "count": count,
                "ratio": count / (steps * len(self.names)) if steps > 0 else 0.0,
                "per_robot": dict(self.miss),
                "late": dict(self.late),
                "deadline_s": self.deadline_s,
            }
        out["bus_rejects"] = self.rejects.as_dict()
        return out

"""The agent process (``coop agent --robot NAME``): one robot's controller over Zenoh.

:func:`main` is its entry point: it takes :class:`coop.options.AgentOptions` and parses no
flag (the ``coop`` command does, :mod:`coop.cli`).

It knows only its own robot: its AgentNode constructs the robot's controller
(``robots[i].controller``, :mod:`agents.controller_api`) on a copy of the scenario that holds
only that robot (:func:`own_part`), after the start-up check of that choice
(:mod:`agents.controller_loader`, before any session is opened); it subscribes to that robot's
state key and nothing else of any robot, and publishes that robot's torque and diagnostics.
The other subscriptions are run-wide control keys: the end message and the plant's
liveliness token.

Order of declarations, which start-up relies on: pid, rejects and digest queryables,
publishers, subscribers, then the liveliness token. Zenoh keeps one session's declarations
in order on its link, so when the plant sees the token, the state subscription is already
routed and the first StateMsg is not lost.

Untrusted input: every payload is decoded and checked before it touches the node, and a
rejected one is counted per kind (:class:`bus_schema.RejectCounter`, logged once per kind);
the plant fetches the counts at the end (:mod:`coop.runtime.queries`) into metrics.json. The state's
seq must grow: in lockstep by exactly 1 (anything further ahead is "future_seq"), in real
time by at most ``SequenceGuard.max_gap``. An EndMsg is honoured only if its seq is
plausible, i.e. not older than the last state accepted ("stale_seq") and not ahead of it by
more than that gap ("future_seq"): the plant's end carries the seq of the last state it
published. A forged but well-formed state or end with a plausible seq cannot be told from
the plant's own here; access control on the bus keeps strangers from publishing them.

Before its loop the plant checks that the agent runs what it runs (its digest queryable,
:mod:`coop.runtime.agreement`): if not, the agent stops with one sentence naming the first
field that differs.

Exit status: 0 after an EndMsg "complete"; 2 when the plant's check refused this agent, or
after an EndMsg "refused" (another role differs, the run never started); 1 after any other
EndMsg, when the plant's token disappears after it was seen (within a few ms of the plant's
death), or when the plant does not appear within ``--startup-timeout``; 130 on Ctrl-C.
"""

from __future__ import annotations

import gc
import os
import sys
import threading
import time
from typing import TYPE_CHECKING

import zenoh

from agents import controller_loader
from agents.controller_loader import own_part as own_part  # re-exported: its old home
from agents.node import AgentNode
from bus_schema import BusSchemaError, EndMsg, RejectCounter, SequenceGuard, StateMsg, keys, topology
from coop.options import AgentOptions
from coop.runtime import agreement, cpu_latency, rt_priority
from coop.runtime.liveliness import RunMember, sigterm_as_interrupt
from coop.runtime.queries import serve_pid, serve_rejects
from coop.runtime.session import open_session
from coop.scenario.overrides import load_with_overrides

if TYPE_CHECKING:
    from coop.runtime.netfault import NetFaults
    from coop.scenario import Scenario


def agent_keys(run: str, robot: str) -> dict[str, list[str]]:
    """Every key expression the agent of ``robot`` subscribes to, by purpose.

    ``data``: the only per-robot subscription, its own state; ``control``: run-wide keys
    that carry no robot data; ``liveliness``: tokens it watches. The agent declares exactly
    these (tests check the list); they are the agent's row of :data:`bus_schema.topology.TOPOLOGY`.
    """
    bus = topology.role_keys(run, topology.AGENT, (robot,), robot)
    subs = bus.subscribes
    return {
        "data": [key for by_robot in subs.values() for r, key in by_robot.items() if r is not None],
        "control": [key for by_robot in subs.values() for r, key in by_robot.items() if r is None],
        "liveliness": bus.keys_of("watches"),
    }


class AgentProcess(RunMember):
    """The bus side of one agent; :meth:`wait` runs it on the calling thread and returns the
    exit status.

    The path from state to torque stays on one thread: the state subscriber is a FIFO channel
    that :meth:`wait` drains with ``recv()`` (Zenoh's Rust side wakes this thread directly;
    a Python callback would add a thread hand-off and two GIL transfers, measured in
    BENCHMARKS.md, "The bus's floor"). The rare run-wide events, the end and the plant's
    liveliness, arrive on callbacks, which wake the loop with a session-local sample on the
    state key (:attr:`_wake`: it never leaves this process).

    Per state: decode and check, compute, publish the torque (which carries what the plant
    records), then, off the critical path, a DiagMsg every ``diag_every`` steps and the
    desired trajectory of the next step.
    """

    def __init__(
        self,
        session,
        run: str,
        scenario: Scenario,
        robot: str,
        latest_only: bool = False,
        net: NetFaults | None = None,
        diag_every: int = 1,
    ):
        super().__init__(run)
        self.robot = robot
        # Real time: the plant may have to go on without us for a while (agents.feedforward).
        # The node hands the controller its own part of the scenario only (own_part).
        self.node = AgentNode(scenario, robot, horizon=latest_only)
        self.n = self.node.n
        self.keys = agent_keys(run, robot)
        self.rejects = RejectCounter()
        bus = topology.role_keys(run, topology.AGENT, (robot,), robot)
        self.state_key = bus.subscribes[keys.STATE][robot]
        self.end_key = bus.subscribes[keys.END][None]
        self.latest_only = latest_only
        self.diag_every = max(1, int(diag_every))
        # Lockstep: the plant sends every step, so the next state is exactly last + 1.
        self.guard = SequenceGuard(self.state_key, max_gap=1000 if latest_only else 1)
        self.steps = 0
        self.skipped = 0
        self.cpu_at_first_state: float | None = None  # time.process_time() [s]
        block = zenoh.CongestionControl.BLOCK
        self._pid = serve_pid(session, run, robot, os.getpid())
        self._rejects_q = serve_rejects(session, run, robot, self.rejects, self.loop_cpu)
        # The plant's start-up check (coop.runtime.agreement): what this agent runs, its own part.
        self._digest_q = agreement.serve(
            session,
            bus.serves[keys.DIGEST][robot],
            agreement.agent_check(scenario, robot),
            f"agent {robot}",
            lambda sentence: self.finish(2, sentence),
            self.rejects,
        )
        self.tau_pub = session.declare_publisher(
            bus.publishes[keys.TORQUE][robot], congestion_control=block, express=True
        )
        self.diag_pub = session.declare_publisher(bus.publishes[keys.DIAG][robot], congestion_control=block)
        if net is not None:  # injected network faults (coop.runtime.netfault), off by default
            self.tau_pub = net.wrap(self.tau_pub, "torque", robot)
            self.diag_pub = net.wrap(self.diag_pub, "diag", robot)
        (data_key,), (end_key,), (plant_key,) = (self.keys[k] for k in ("data", "control", "liveliness"))
        self.state_sub = session.declare_subscriber(data_key)
        self._wake = session.declare_publisher(data_key, allowed_destination=zenoh.Locality.SESSION_LOCAL)
        self.subs = [
            session.declare_subscriber(end_key, self._on_end),
            session.liveliness().declare_subscriber(plant_key, self.on_plant, history=True),
        ]
        self.token = session.liveliness().declare_token(bus.holds[keys.ALIVE][robot])

    def loop_cpu(self) -> tuple[float | None, int | None]:
        """This process's CPU [s] (every thread, Zenoh's included) since its first state,
        and the states answered since, for metrics.json's "cpu_us_per_step"."""
        if self.cpu_at_first_state is None:
            return None, None
        return max(0.0, time.process_time() - self.cpu_at_first_state), self.steps

    def finish(self, status: int, message: str) -> None:
        first = not self.done.is_set()
        super().finish(status, message)
        if first:
            self._wake.put(b"")  # the loop may be blocked in recv(): wake it

    def wait(self, startup_timeout_s: float) -> int:
        """Serve states until the run ends, or no plant appeared in ``startup_timeout_s``."""
        timer = threading.Timer(startup_timeout_s, self.check_startup, (startup_timeout_s,))
        timer.daemon = True
        timer.start()
        try:
            recv, try_recv = self.state_sub.recv, self.state_sub.try_recv
            while not self.done.is_set():
                sample = recv()
                if self.latest_only:  # real time: only the newest state is worth computing
                    while (newer := try_recv()) is not None:
                        self.skipped += 1
                        sample = newer
                if self.done.is_set():
                    break  # woken by the end or by the plant's departure
                self._on_state(sample)
        finally:
            timer.cancel()
            # A timer that fired may still be in its wake-up put() when the loop has woken: if
            # the interpreter then ends first, it kills that thread inside Zenoh's Rust frames,
            # and the process aborts ("FATAL: exception not rethrown", status -6: 1 in 5 with
            # three CPU hogs on one core, 2026-12-24).
            timer.join()
        return self.status

    def _on_state(self, sample) -> None:
        if self.cpu_at_first_state is None:
            self.cpu_at_first_state = time.process_time()
        try:
            if str(sample.key_expr) != self.state_key:
                raise BusSchemaError(str(sample.key_expr), "wrong_key", f"expected {self.state_key!r}")
            msg = StateMsg.decode(sample.payload.to_bytes(), key=self.state_key, n=self.n)
            # Lockstep starts at step 0: a first "state" further ahead is not the plant's.
            first = self.guard.last is None and not self.latest_only
            self.guard.check(msg.seq, expected=0 if first else None)
        except BusSchemaError as error:
            self.rejects.add(error)
            return
        try:
            want_diag = msg.seq % self.diag_every == 0
            torque, diag = self.node.on_state(msg, diag=want_diag, defer=True)
            self.guard.accept(msg.seq)
            self.tau_pub.put(torque.encode())  # first: the plant waits for it
            if diag is not None:
                self.diag_pub.put(diag.encode())
            self.steps += 1
            self.node.prepare(msg.seq + 1)  # while the torque travels
        except Exception as error:  # a bug or a numerical failure: stop loudly, not silently
            self.finish(1, f"step {msg.seq} failed: {type(error).__name__}: {error}")

    def _check_end_seq(self, seq: int) -> None:
        """The plant's end carries the seq of its last state: refuse an implausible one."""
        last = self.guard.last
        if last is not None and seq < last:
            raise BusSchemaError(
                self.end_key, "stale_seq", f"end at seq {seq} is older than the last state {last}"
            )
        if seq > (last if last is not None else 0) + self.guard.max_gap:
            raise BusSchemaError(
                self.end_key, "future_seq", f"end at seq {seq} is too far ahead of the last state {last}"
            )

    def _on_end(self, sample) -> None:
        try:
            if str(sample.key_expr) != self.end_key:
                raise BusSchemaError(str(sample.key_expr), "wrong_key", f"expected {self.end_key!r}")
            end = EndMsg.decode(sample.payload.to_bytes(), key=self.end_key)
            self._check_end_seq(end.seq)
        except BusSchemaError as error:
            self.rejects.add(error)
            return
        if end.reason == "complete":
            self.finish(0, f"end of run at t = {end.sim_time_s:.3f} s")
        elif end.reason == "refused":  # the run never started: a role runs something else
            self.finish(2, f"the plant refused the run: {end.detail}")
        else:
            self.finish(1, f"the plant ended the run ({end.reason}: {end.detail})")


def main(options: AgentOptions) -> int:
    """Entry point of the agent process (``coop agent``); returns the exit status."""
    sigterm_as_interrupt()
    scenario = load_with_overrides(options.scenario)
    net = options.validate(scenario)  # every refusal before any session is opened
    controller_loader.check(scenario, options.robot)
    run, robot = options.run, options.robot
    cpu_latency.hold(options.cpu_dma_latency, f"agent {robot}")
    # Before the session: its threads inherit the scheduling.
    priority = rt_priority.take(options.mode, options.rt_priority, f"agent {robot}")
    conf = options.endpoints.config(connect_timeout_s=options.startup_timeout)
    with open_session(conf) as session:
        agent = AgentProcess(
            session,
            run,
            scenario,
            robot,
            latest_only=options.mode == "realtime",
            net=net,
            diag_every=options.diag_every,
        )
        gc.freeze()  # the model and the tables live to the end: out of the collector's sight
        try:
            status = agent.wait(options.startup_timeout)
        except KeyboardInterrupt:
            print(f"coop agent {robot}: interrupted", file=sys.stderr)
            return 130
    if status == 2:  # refused by the plant's start-up check: one sentence, no run
        print(f"coop agent {robot}: error: {agent.message}", file=sys.stderr)
        return 2
    rejected = agent.rejects.total
    kinds = ", ".join(f"{c} {k}" for k, c in agent.rejects.as_dict().items() if c)
    print(
        f"coop agent {robot}: {agent.message}; {agent.steps} steps ({agent.skipped} stale states "
        f"skipped), {rejected} payloads rejected"
        + (f" ({kinds})" if kinds else "")
        + (f"; SCHED_FIFO priority {priority}" if priority else "")
        + (f"; injected network faults {net.stats}" if net is not None else ""),
        file=sys.stderr if status else sys.stdout,
    )
    return status

"""The live side of the dashboard: cheap bus callbacks, and a worker thread that logs to Rerun.

The Zenoh callbacks only append ``(robot or None, payload bytes, arrival time)`` to a
bounded queue, so they never hold Zenoh's threads, and so never the control loop. A worker
thread wakes every FLUSH_S (LIVE_FLUSH_S with a live viewer), decodes what came (every
payload is untrusted: a BusSchemaError is counted and the payload dropped), pairs each
TruthMsg with the DiagMsg of the same seq from every robot (for the observation error and a
controller's named diagnostics),
keeps every sample (:attr:`LiveDashboard.kept`: the recording's fallback when no truth.npz
comes, :mod:`dashboards.truth_file`) and, if there is a live viewer, sends it a thinned
view: the first sample of every 1 / LIVE_HZ of sim time, in columns, at each flush.
With ``--viewer none`` no Rerun call is made during the run at all.

If the worker falls behind and the queue is full, new payloads are dropped and counted
(``dropped``); a truth sample whose DiagMsg never arrives is logged with a NaN observation
error and counted (``unpaired``). :meth:`LiveDashboard.stats` is what goes into
``DIR/dashboard.json``.

Decimation: agents may publish a DiagMsg more often than the plant a TruthMsg (``coop run``
gives both the same stride, coop.options.RUN_TRUTH_EVERY). The
worker reads only the seq of a DiagMsg (a msgpack unpack, itself checked) and fully decodes
and validates it only if a TruthMsg of that seq is waiting, or may still come (same stride as
the last two truths); the others are counted in ``received`` and ``skipped``.
"""

from __future__ import annotations

import threading
import time
from collections import deque

from bus_schema import SCHEMA_VERSION, BusSchemaError, DiagMsg, RejectCounter, TruthMsg, keys
from bus_schema.codec import read_seq, unpack_map
from coop.results.percentiles import percentiles
from dashboards.series import Sample

#: Most payloads waiting for the worker; beyond this they are dropped (and counted).
QUEUE_MAX = 100_000
#: Wall time between two flushes without a live viewer [s]: samples are only kept then, and
#: "lag_s" (stats()) says how far behind the plant a view would have been.
FLUSH_S = 0.1
#: ... and with a live viewer [s]: the view is at most about this much behind the plant (issue
#: 10 asks for 0.25 s; measured, "lag_s"). Each flush costs 33 Rerun chunks (one per entity),
#: about 13 ms of CPU however few samples they hold (Rerun's encoding of each chunk included,
#: 2026-12-21, BENCHMARKS.md): 0.2 s halves that against 0.1 s.
LIVE_FLUSH_S = 0.2
#: Samples sent to the live viewer per second of sim time [1/s]: a person sees at most about
#: 60 frames a second, and the recording gets every step from truth.npz anyway.
LIVE_HZ = 20.0
#: Before the first TruthMsg, DiagMsgs of seq up to this are kept for pairing [steps].
DIAG_BEFORE_TRUTH = 1000
#: A truth sample waits at most this long [s] for its DiagMsgs before being sent without them.
PAIR_WAIT_S = 1.0


class LiveDashboard:
    """Decodes, pairs and logs what arrives; see the module docstring.

    Args:
        scenario: the run's scenario (robot names).
        run: the run id (key names in error messages).
        logger: the live viewer's :class:`dashboards.series.SeriesLogger` (its ``send``
            takes a batch), or None until :meth:`attach`: the subscriptions can start before
            the recording (a viewer may take seconds to start), the samples wait in
            ``pending``. ``attach(None)``: no live viewer, the samples are only kept.
        live_hz: samples per second of sim time sent to ``logger`` [1/s]; None: every one.
    """

    def __init__(self, scenario, run: str, logger=None, live_hz: float | None = LIVE_HZ):
        self.run, self.logger = run, logger
        self.attached = logger is not None
        self.live_hz = live_hz
        self.last_live_slot = -1  # the 1 / live_hz slot of sim time of the last sample sent live
        self.kept: list[Sample] = []  # every sample, in seq order
        self.sent_live = 0
        self.robots = tuple(scenario.robot_names)
        self.truth_key = keys.truth(run)
        self.diag_keys = {r: keys.diag(run, r) for r in self.robots}
        self.queue: deque = deque()
        self.dropped = 0
        self.unpaired = 0
        self.rejects = RejectCounter()
        self.counts = {"truth": 0, **{f"{r}.diag": 0 for r in self.robots}}
        self.pending: dict[int, tuple[float, Sample]] = {}  # seq -> (arrival wall time, sample)
        self.diag: dict[str, dict[int, DiagMsg]] = {r: {} for r in self.robots}
        # Newest seq decoded per robot: an agent answers in seq order, so once it is past a
        # sample's seq, that sample's DiagMsg will never come (a real-time agent skipped the step).
        self.newest_diag = {r: -1 for r in self.robots}
        self.last_sent_seq = -1
        self.newest_truth = -1
        self.stride = 1  # gap between the last two truth seqs [steps]
        self.skipped = 0
        self.logged = 0
        self.busy_s = 0.0  # worker time spent decoding and logging [s]
        self.lags_s: list[float] = []  # per sample sent: wall time from its truth's arrival [s]
        self.flush_s: list[float] = []  # per batch sent: wall time of its flush [s]
        # This process's CPU (time.process_time(), every thread) at the first TruthMsg [s]:
        # where "loop_cpu_s" starts, after the start-up (imports, scene, viewer).
        self.first_truth_cpu_s: float | None = None
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._work, name="dashboard-worker", daemon=True)
        self.thread.start()

    # --- Zenoh callbacks: O(1), no decoding -------------------------------------------------
    def _push(self, item) -> None:
        if len(self.queue) >= QUEUE_MAX:
            self.dropped += 1
        else:
            self.queue.append(item)

    def on_truth(self, sample) -> None:
        if self.first_truth_cpu_s is None:
            self.first_truth_cpu_s = time.process_time()
        self._push((None, sample.payload.to_bytes(), time.monotonic()))

    def diag_callback(self, robot: str):
        def on_diag(sample) -> None:
            self._push((robot, sample.payload.to_bytes(), time.monotonic()))

        return on_diag

    # --- worker ------------------------------------------------------------------------------
    def _decode(self, robot, payload: bytes, arrived: float) -> None:
        try:
            if robot is None:
                msg = TruthMsg.decode(payload, key=self.truth_key, robots=self.robots)
            else:
                key = self.diag_keys[robot]
                seq = read_seq(unpack_map(payload, key, SCHEMA_VERSION), key)
                if not self._wanted(seq):
                    self.counts[f"{robot}.diag"] += 1
                    self.skipped += 1
                    return
                msg = DiagMsg.decode(payload, key=key)  # type: ignore[assignment]
        except BusSchemaError as error:
            self.rejects.add(error)
            return
        if robot is not None:
            self.counts[f"{robot}.diag"] += 1
            self.diag[robot][msg.seq] = msg  # type: ignore[assignment]
            self.newest_diag[robot] = max(self.newest_diag[robot], msg.seq)
            return
        self.counts["truth"] += 1
        if msg.seq > self.newest_truth:
            if self.newest_truth >= 0:
                self.stride = msg.seq - self.newest_truth
            self.newest_truth = msg.seq
        if msg.seq <= self.last_sent_seq or msg.seq in self.pending:
            return  # late or repeated: the timeline already went past it
        rt = msg.robots
        s = Sample(
            seq=msg.seq,
            t=msg.sim_time_s,
            phase=msg.phase,
            q={r: rt[r].q for r in self.robots},
            qdot={r: rt[r].qdot for r in self.robots},
            tau={r: rt[r].tau for r in self.robots},
            force_world={r: rt[r].force_world for r in self.robots},
            tip_pos={r: rt[r].tip_pos for r in self.robots},
            object_pos=msg.object_pos,
            object_quat=msg.object_quat,
            qdot_hat={},
        )
        self.pending[msg.seq] = (arrived, s)

    def _wanted(self, seq: int) -> bool:
        """Whether the DiagMsg of step ``seq`` can pair with a TruthMsg (waiting or to come)."""
        if seq in self.pending:
            return True
        if self.newest_truth < 0 and seq > DIAG_BEFORE_TRUTH:
            return False  # no truth yet (maybe never: --truth-every 0): don't hoard diagnostics
        return seq > self.newest_truth and (seq - max(self.newest_truth, 0)) % self.stride == 0

    def _ready(self, final: bool) -> list[Sample]:
        """Pending samples that can be sent now, in seq order, paired where possible."""
        now, out = time.monotonic(), []
        for seq in sorted(self.pending):
            arrived, s = self.pending[seq]
            for r in self.robots:
                if r not in s.named and seq in self.diag[r]:
                    diag = self.diag[r][seq]
                    s.named[r] = diag.named
                    if diag.qdot_hat is not None:  # the paper's, or a controller's own estimate
                        s.qdot_hat[r] = diag.qdot_hat
            missing = [r for r in self.robots if r not in s.named]
            if (
                missing
                and not final
                and now - arrived < PAIR_WAIT_S
                and any(self.newest_diag[r] < seq for r in missing)
            ):
                break  # keep the order: wait for this one's diagnostics
            if missing:
                self.unpaired += 1
            self.lags_s.append(now - arrived)
            out.append(s)
            del self.pending[seq]
            self.last_sent_seq = seq
        for r in self.robots:  # forget the diagnostics nobody will ask for
            d = self.diag[r]
            for seq in [k for k in d if k <= self.last_sent_seq]:
                del d[seq]
        return out

    def attach(self, logger) -> None:
        """Start flushing, to the live viewer's ``logger`` or, if None, to :attr:`kept` only
        (what arrived before goes out at the next flush)."""
        self.logger = logger
        self.attached = True

    def _thin(self, batch: list[Sample]) -> list[Sample]:
        """The samples of ``batch`` the live viewer gets: the first of each 1 / live_hz of sim time."""
        if self.live_hz is None:
            return batch
        out = []
        for s in batch:
            slot = int(s.t * self.live_hz + 1e-9)
            if slot > self.last_live_slot:
                self.last_live_slot = slot
                out.append(s)
        return out

    def _flush(self, final: bool = False) -> None:
        if not self.attached:
            return
        start = time.monotonic()
        batch = self._ready(final)
        if batch:
            self.kept.extend(batch)
            self.logged += len(batch)
            live = self._thin(batch) if self.logger is not None else []
            if live:
                self.logger.send(live)
                self.sent_live += len(live)
            self.flush_s.append(time.monotonic() - start)

    def _work(self) -> None:
        while True:
            stopping = self._stop.is_set()
            start = time.perf_counter()
            for _ in range(len(self.queue)):
                self._decode(*self.queue.popleft())
            self._flush(final=stopping)
            self.busy_s += time.perf_counter() - start
            if stopping and not self.queue:
                return
            # Decoding waits for the flush too: the thread wakes once every FLUSH_S, not every
            # 10 ms to poll (the lag is counted from each payload's arrival, in the callback).
            # FLUSH_S after this flush ended, not on a fixed beat: every flush costs the same
            # 35 Rerun calls however few samples it holds, and on a fixed beat a starved
            # dashboard flushed back to back, with 35 % more CPU (BENCHMARKS.md).
            self._stop.wait(FLUSH_S if self.logger is None else LIVE_FLUSH_S)

    def close(self, timeout_s: float = 30.0) -> None:
        """Drain the queue, send what is left, and stop the worker."""
        self._stop.set()
        self.thread.join(timeout_s)

    def stats(self) -> dict:
        """Counters for ``DIR/dashboard.json``."""
        return {
            "dropped": self.dropped,
            "unpaired": self.unpaired,
            "logged_samples": self.logged,
            "live_samples": self.sent_live,
            "live_hz": self.live_hz if self.logger is not None else None,
            "skipped_diag": self.skipped,
            "rejected": self.rejects.total,
            "received": dict(self.counts),
            "worker_busy_s": round(self.busy_s, 3),
            "lag_s": self.lag_summary(),
            # a flush's wall time, its wait for the cores included: what adds to the lag
            "flush_s": percentiles(self.flush_s),
        }

    def lag_summary(self) -> dict | None:
        """p50, p99 and max [s] of the lag from a TruthMsg's arrival to its batch's send
        to Rerun (the view's delay behind the plant, Rerun's own drawing excluded)."""
        return percentiles(self.lags_s)

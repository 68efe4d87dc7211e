"""Network faults injected in our own bus layer: seeded loss, delay and jitter on chosen keys.

The kernel of these machines has no netem, so faults are made where we publish: a
:class:`FaultyPublisher` wraps a Zenoh publisher, and each ``put`` is

1. dropped with probability ``loss`` (a Bernoulli draw), else
2. sent after ``delay_s + U(-jitter_s, +jitter_s)`` (clipped at 0) [s] by one
   :class:`DelayLine` thread per process (a heap ordered by due time), or at once when
   both are 0.

With jitter, a later put can overtake an earlier one, as on a lossy datagram link; the
receivers' sequence checks then reject the stale one. Every draw comes from a
``numpy.random.default_rng([seed, crc32("<kind>/<robot>")])`` of its own, so a run with the
same seed drops the same messages whatever the run id (which draws happen still depends
on how many puts a role makes, i.e. on timing in real time).

Off by default. Flags (``coop run``, ``coop plant``, ``coop agent``)::

    --net-loss 0.01 --net-delay-ms 2 --net-jitter-ms 1 --net-keys state,torque --net-seed 0

Kinds: "state" and "truth" (published by the plant), "torque" and "diag" (by the agents);
``coop run`` passes the flags on to every role, and each wraps only the kinds it publishes.
Loss needs ``--mode realtime``: in lockstep a lost message stops the run at ``--timeout``.

A host's latency without flags: the environment variable ``COOP_NET_DELAY_MS`` (unset: off)
delays every put of every kind by ``MS`` ms, or by ``U(LO, HI)`` ms when it is ``LO-HI``
(``COOP_NET_DELAY_MS=1-3``: ``--net-delay-ms 2 --net-jitter-ms 1 --net-keys
state,torque,diag,truth``). It is read where each role turns its flags into faults
(:meth:`NetOptions.faults`), so the roles that a test or a launcher starts get it by
inheritance without a flag; the flags win: any of ``--net-loss``, ``--net-delay-ms``,
``--net-jitter-ms`` or ``--net-keys`` and the variable is ignored (``--net-seed`` seeds both). The
stress harness (benchmarks/stress) sets it for its "bus-delay" condition.
"""

from __future__ import annotations

import heapq
import itertools
import os
import threading
import time
import zlib
from dataclasses import dataclass, field

import numpy as np

from coop.errors import ConfigError

#: Kinds of key a fault can be put on.
NET_KINDS = ("state", "torque", "diag", "truth")
#: The environment variable of a delay on every kind when no ``--net-*`` flag is given.
DELAY_ENV = "COOP_NET_DELAY_MS"


@dataclass(frozen=True)
class NetFaults:
    """What to do to the puts of the chosen kinds.

    Attributes:
        loss: probability that a put is dropped, in [0, 1).
        delay_s: mean extra delay of a put [s].
        jitter_s: half-width of the uniform spread around ``delay_s`` [s].
        kinds: kinds of key affected (subset of :data:`NET_KINDS`).
        seed: seed of every draw.
    """

    loss: float = 0.0
    delay_s: float = 0.0
    jitter_s: float = 0.0
    kinds: tuple = ()
    seed: int = 0
    stats: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if not (0.0 <= self.loss < 1.0):
            raise ConfigError("--net-loss", self.loss, "give a probability in [0, 1)")
        if self.delay_s < 0 or self.delay_s > 1.0:
            raise ConfigError("--net-delay-ms", self.delay_s * 1e3, "give 0 to 1000 ms")
        if self.jitter_s < 0 or self.jitter_s > self.delay_s:
            raise ConfigError(
                "--net-jitter-ms",
                self.jitter_s * 1e3,
                "give 0 up to --net-delay-ms (a delay is never negative)",
            )
        bad = [k for k in self.kinds if k not in NET_KINDS]
        if bad:
            raise ConfigError("--net-keys", ",".join(self.kinds), f"use kinds among {list(NET_KINDS)}")

    @property
    def active(self) -> bool:
        return bool(self.kinds) and (self.loss > 0 or self.delay_s > 0)

    def wrap(self, publisher, kind: str, robot: str = ""):
        """``publisher`` itself if ``kind`` is not affected, else a :class:`FaultyPublisher`."""
        if not self.active or kind not in self.kinds:
            return publisher
        counts = self.stats.setdefault(kind, {"sent": 0, "dropped": 0, "delayed": 0})
        rng = np.random.default_rng([self.seed, zlib.crc32(f"{kind}/{robot}".encode())])
        return FaultyPublisher(publisher, self, rng, counts)

    def as_dict(self) -> dict:
        """The settings and this process's counts, for metrics.json ("net_faults")."""
        return {
            "loss": self.loss,
            "delay_ms": self.delay_s * 1e3,
            "jitter_ms": self.jitter_s * 1e3,
            "kinds": list(self.kinds),
            "seed": self.seed,
            "counts": self.stats,
        }


class DelayLine:
    """One thread that sends delayed puts at their due time (``time.perf_counter`` clock)."""

    _lock = threading.Lock()
    _shared: DelayLine | None = None

    def __init__(self):
        self._heap: list = []
        self._order = itertools.count()
        self._cv = threading.Condition()
        self._thread = threading.Thread(target=self._run, name="net-delay", daemon=True)
        self._thread.start()

    @classmethod
    def shared(cls) -> DelayLine:
        with cls._lock:
            if cls._shared is None:
                cls._shared = DelayLine()
            return cls._shared

    def schedule(self, due: float, publisher, payload: bytes) -> None:
        with self._cv:
            heapq.heappush(self._heap, (due, next(self._order), publisher, payload))
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._heap or self._heap[0][0] > time.perf_counter():
                    wait = self._heap[0][0] - time.perf_counter() if self._heap else None
                    self._cv.wait(wait)
                _, _, publisher, payload = heapq.heappop(self._heap)
            try:
                publisher.put(payload)
            except Exception:  # the session closed under a late put: the put is lost
                pass


class FaultyPublisher:
    """A publisher whose ``put`` drops or delays (see the module docstring)."""

    def __init__(self, publisher, faults: NetFaults, rng, counts: dict):
        self._pub, self._f, self._rng, self.counts = publisher, faults, rng, counts
        self._line = DelayLine.shared() if faults.delay_s > 0 else None

    def put(self, payload) -> None:
        self.counts["sent"] += 1
        lost = self._rng.random() < self._f.loss
        delay = self._f.delay_s + self._f.jitter_s * (2.0 * self._rng.random() - 1.0)
        if lost:
            self.counts["dropped"] += 1
            return
        if self._line is None or delay <= 0:
            self._pub.put(payload)
            return
        self.counts["delayed"] += 1
        self._line.schedule(time.perf_counter() + delay, self._pub, payload)

    def __getattr__(self, name):  # everything else is the publisher's
        return getattr(self._pub, name)


@dataclass(frozen=True)
class NetOptions:
    """The ``--net-*`` flags as given (all off by default); :meth:`faults` checks them.

    Attributes:
        loss: ``--net-loss``, drop probability.
        delay_ms: ``--net-delay-ms`` [ms].
        jitter_ms: ``--net-jitter-ms`` [ms].
        keys: ``--net-keys``, comma-separated kinds.
        seed: ``--net-seed``.
    """

    loss: float = 0.0
    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    keys: str = ""
    seed: int = 0

    @property
    def requested(self) -> bool:
        """Whether any fault is asked for (the run then needs the bus)."""
        return bool(self.loss or self.delay_ms or self.jitter_ms)

    def faults(self, mode: str) -> NetFaults | None:
        """The NetFaults of the flags, or None when they ask for no fault at all; without
        any flag, those of ``COOP_NET_DELAY_MS`` (:func:`env_delay`) if it is set."""
        if not self.requested and self.keys == "":
            return env_delay(os.environ.get(DELAY_ENV, ""), self.seed)
        kinds = tuple(k.strip() for k in self.keys.split(",") if k.strip())
        if not kinds and self.requested:
            raise ConfigError("--net-keys", "", f"name the kinds to fault, among {','.join(NET_KINDS)}")
        faults = NetFaults(
            loss=self.loss,
            delay_s=self.delay_ms * 1e-3,
            jitter_s=self.jitter_ms * 1e-3,
            kinds=kinds,
            seed=self.seed,
        )
        if faults.active and faults.loss > 0 and mode == "lockstep":
            raise ConfigError(
                "--net-loss",
                self.loss,
                "lockstep waits for every message, so a lost one stops the run: use --mode realtime",
            )
        return faults if faults.active else None


def env_delay(value: str, seed: int = 0) -> NetFaults | None:
    """The faults of ``COOP_NET_DELAY_MS=value``: "" -> None, "MS" -> a delay of MS ms, "LO-HI"
    -> a delay uniform in [LO, HI] ms (delay (LO + HI) / 2, jitter (HI - LO) / 2); every kind."""
    if not value.strip():
        return None
    lo_s, sep, hi_s = value.strip().partition("-")
    try:
        lo_ms = float(lo_s)
        hi_ms = float(hi_s) if sep else lo_ms
    except ValueError:
        lo_ms = hi_ms = float("nan")
    if not 0 <= lo_ms <= hi_ms <= 1000:  # NaN included
        raise ConfigError(DELAY_ENV, value, "give MS or LO-HI in ms, 0 <= LO <= HI <= 1000, e.g. 1-3")
    faults = NetFaults(
        delay_s=(lo_ms + hi_ms) / 2 * 1e-3, jitter_s=(hi_ms - lo_ms) / 2 * 1e-3, kinds=NET_KINDS, seed=seed
    )
    return faults if faults.active else None


def net_argv(faults: NetFaults | None) -> list[str]:
    """The flags of ``faults`` as a command line for a child role ([] when off)."""
    if faults is None:
        return []
    return [
        "--net-loss",
        repr(faults.loss),
        "--net-delay-ms",
        repr(faults.delay_s * 1e3),
        "--net-jitter-ms",
        repr(faults.jitter_s * 1e3),
        "--net-keys",
        ",".join(faults.kinds),
        "--net-seed",
        str(faults.seed),
    ]

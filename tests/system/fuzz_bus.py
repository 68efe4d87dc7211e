"""A seeded generator of hostile bus messages, and a process that sends them during a run.

Usage (a separate process, as the test does)::

    python tests/system/fuzz_bus.py --connect tcp/127.0.0.1:PORT --run RUN --robots a465,a255 \\
        --count 10000 --seed 1 --by-step 3000

It joins the run as a plain client, waits for the plant's first TruthMsg, then sends
``--count`` hostile messages paced to the run itself: with ``--by-step N``, by the time the
plant has published state k it has sent ``count * (k + 1) / N`` of them (all of them by step
N), whatever the host's speed (a lockstep run takes as long as its host needs: a wall-clock
rate sent 5 714 of 10 000 before a 4 s run ended on a fast host, 2026-12-24, c045272). With
``--rate R`` instead, at about R a second. They are spread over every key of the
run: each robot's state (q), torque (tau) and diagnostics (diag), the truth and the end key,
plus keys nobody subscribes to. It stops early when the plant's liveliness token goes, and
prints one JSON line: how many it sent, per key kind and per category, and whether it sent
them all before the plant ended.

What it sends (:data:`CATEGORIES`), each built from the newest genuine payload it observed
on that key (or a synthetic one for the end key):

- ``not_msgpack`` (0xc1, a byte msgpack never uses, then random bytes), ``truncated``;
- ``not_a_map``, ``schema_version`` (2, "1", or no "v"), ``missing_field``, ``bad_type``;
- ``shape`` (one entry too many), ``dtype`` (a 7-byte float), ``non_finite`` (NaN / inf in
  an array or a float), ``too_large`` (over MAX_PAYLOAD_BYTES), ``bad_seq`` (-1, true, 1.5);
- well-formed messages with a wrong seq: ``duplicate`` (a replay of the newest genuine
  payload), ``stale`` (older than it) and ``future`` (a million steps ahead).

It never sends a well-formed message with a plausible seq: such a forgery is
indistinguishable from the genuine sender at the schema level, and keeping it off the bus
is the job of access control (README, "Safety and security"). Every random choice comes
from ``random.Random(seed)``.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import threading
import time

import msgpack

from bus_schema import MAX_PAYLOAD_BYTES, MESSAGE_TYPES, SCHEMA_VERSION, EndMsg, keys

CATEGORIES = (
    "not_msgpack",
    "truncated",
    "not_a_map",
    "schema_version",
    "missing_field",
    "bad_type",
    "shape",
    "dtype",
    "non_finite",
    "too_large",
    "bad_seq",
    "duplicate",
    "stale",
    "future",
)
#: Key kinds the generator spreads its messages over.
KEY_KINDS = ("state", "torque", "diag", "truth", "end", "unrouted")
_END_CATEGORIES = tuple(c for c in CATEGORIES if c != "duplicate")  # nothing to replay


def _pack(m) -> bytes:
    return msgpack.packb(m, use_bin_type=True)


class HostileGenerator:
    """Seeded hostile payloads for the keys of one run.

    Args:
        run: run id.
        robots: robot names.
        seed: seed of every random choice.

    ``observe(key, payload)`` gives it a genuine payload seen on ``key``; ``next()`` returns
    ``(key, payload, key_kind, category)``, or None while nothing genuine was observed yet.
    """

    def __init__(self, run: str, robots, seed: int):
        self.rng = random.Random(seed)
        self.run, self.robots = run, tuple(robots)
        self.latest: dict[str, tuple[bytes, dict]] = {}
        self._lock = threading.Lock()
        self.targets = []  # (key, key kind)
        for r in self.robots:
            self.targets += [
                (keys.state(run, r), "state"),
                (keys.torque(run, r), "torque"),
                (keys.diag(run, r), "diag"),
            ]
        self.targets += [
            (keys.truth(run), "truth"),
            (keys.end(run), "end"),
            (f"coop/{run}/{self.robots[0]}/bogus", "unrouted"),
            (f"coop/{run}/nobody/q", "unrouted"),
        ]

    def observe(self, key: str, payload: bytes) -> None:
        """Keep ``payload`` as the template of ``key`` if it is a genuine, newer message.

        The sender's own publications never come back (they go to remote sessions only),
        and a payload that does not decode, or whose seq does not grow by at most 1000, is
        not taken as a template either: a template with a forged seq would make the
        "stale" seqs drawn from it plausible ones.
        """
        try:
            kind, _ = keys.parse(self.run, key)
            msg = MESSAGE_TYPES[kind].decode(payload, key=key)
            m = msgpack.unpackb(payload, raw=False)
        except Exception:
            return
        with self._lock:
            old = self.latest.get(key)
            if old is None or old[1]["k"] < msg.seq <= old[1]["k"] + 1000:
                self.latest[key] = (payload, m)

    def newest_seq(self) -> int:
        """The newest seq of a genuine state observed so far (-1 before the first)."""
        states = {keys.state(self.run, r) for r in self.robots}
        with self._lock:
            return max((m["k"] for k, (_, m) in self.latest.items() if k in states), default=-1)

    def _template(self, key: str, kind: str):
        if kind == "end":
            seq = max((m["k"] for _, m in self.latest.values()), default=0)
            m = msgpack.unpackb(EndMsg(seq=seq, sim_time_s=0.0, reason="complete").encode())
            return None, m
        if kind == "unrouted":
            key = keys.state(self.run, self.robots[0])
        with self._lock:
            return self.latest.get(key)

    def next(self):
        key, kind = self.targets[self.rng.randrange(len(self.targets))]
        got = self._template(key, kind)
        if got is None:
            return None
        raw, m = got
        cats = _END_CATEGORIES if kind == "end" else CATEGORIES
        cat = cats[self.rng.randrange(len(cats))]
        return key, self._make(cat, raw, dict(m)), kind, cat

    def _make(self, cat: str, raw: bytes | None, m: dict) -> bytes:
        rng = self.rng
        arrays = [f for f, v in m.items() if isinstance(v, bytes) and len(v) >= 8]
        floats = [f for f, v in m.items() if isinstance(v, float)]
        if cat == "not_msgpack":
            return b"\xc1" + rng.randbytes(rng.randrange(0, 64))
        if cat == "truncated":
            full = _pack(m)
            return full[: rng.randrange(1, len(full))]
        if cat == "not_a_map":
            return _pack(rng.choice([[1, 2, 3], 7, "q", None, 1.5]))
        if cat == "schema_version":
            choice = rng.randrange(3)
            if choice == 2:
                m.pop("v", None)
            else:
                m["v"] = (SCHEMA_VERSION + 1, str(SCHEMA_VERSION))[choice]
        elif cat == "missing_field":
            m.pop(rng.choice(sorted(f for f in m if f != "v")), None)
        elif cat == "bad_type":
            # A list is the wrong type for every field (a str would pass as a phase name).
            m[rng.choice(sorted(f for f in m if f not in ("v", "k")))] = ["not", "this"]
        elif cat == "shape" and arrays:
            f = rng.choice(arrays)
            m[f] = m[f] + m[f][:8]
        elif cat == "dtype" and arrays:
            f = rng.choice(arrays)
            m[f] = m[f][:-1]
        elif cat == "non_finite":
            bad = rng.choice([float("nan"), float("inf"), float("-inf")])
            if arrays and (not floats or rng.random() < 0.7):
                f = rng.choice(arrays)
                a = bytearray(m[f])
                i = 8 * rng.randrange(len(a) // 8)
                a[i : i + 8] = msgpack.packb(bad)[1:][::-1]  # big-endian float64 -> little
                m[f] = bytes(a)
            elif floats:
                m[rng.choice(floats)] = bad
        elif cat == "too_large":
            m["pad"] = rng.randbytes(MAX_PAYLOAD_BYTES + rng.randrange(1, 4096))
        elif cat == "bad_seq":
            m["k"] = rng.choice([-1, True, 1.5, -(2**40)])
        elif cat == "duplicate" and raw is not None:
            return raw
        elif cat == "stale":
            m["k"] = rng.randrange(0, max(1, m["k"] - 1)) if m["k"] >= 2 else -1
        elif cat == "future" or cat == "duplicate":
            m["k"] = m["k"] + 10**6 + rng.randrange(10**6)
        else:  # shape/dtype of a message without arrays
            m["k"] = -1
        return _pack(m)


def main(argv=None) -> int:
    import zenoh

    from coop.runtime.session import make_config, open_session

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--connect", required=True)
    p.add_argument("--run", required=True)
    p.add_argument("--robots", required=True)
    p.add_argument("--count", type=int, default=10000)
    p.add_argument("--seed", type=int, default=1)
    pace = p.add_mutually_exclusive_group()
    pace.add_argument("--rate", type=float, default=2000.0, help="messages per second")
    pace.add_argument("--by-step", type=int, help="send them all by the plant's state N, in proportion")
    # A hang guard: the wait for the first truth also ends when the plant's token goes. 60 s
    # was overrun beside another run, where the roles' start-up took that long (2026-12-24).
    p.add_argument("--wait", type=float, default=600.0, help="longest wait for the run [s]")
    a = p.parse_args(argv)
    robots = a.robots.split(",")
    gen = HostileGenerator(a.run, robots, a.seed)
    started, ended = threading.Event(), threading.Event()
    sent = {"total": 0, "by_key": dict.fromkeys(KEY_KINDS, 0), "by_category": dict.fromkeys(CATEGORIES, 0)}
    block = zenoh.CongestionControl.BLOCK  # every hostile message is delivered, none dropped
    with open_session(make_config(connect=[a.connect], connect_timeout_s=a.wait)) as s:

        def on_plant(sample):
            if sample.kind == zenoh.SampleKind.DELETE:
                ended.set()

        # Templates only need the newest genuine message of each key: one-slot ring channels,
        # read by this loop. Callbacks on every message (4 kHz of states and torques) fell
        # seconds behind on 2 busy cores, and saw the run's first truth only at its end.
        rings = [
            s.declare_subscriber(k, zenoh.handlers.RingChannel(1))
            for r in robots
            for k in (keys.state(a.run, r), keys.torque(a.run, r), keys.diag(a.run, r))
        ]
        rings.append(s.declare_subscriber(keys.truth(a.run), zenoh.handlers.RingChannel(1)))
        subs = [*rings, s.liveliness().declare_subscriber(keys.alive(a.run, keys.PLANT_ROLE), on_plant)]

        def watch() -> None:
            for ring in rings:
                sample = ring.try_recv()
                if sample is not None:
                    gen.observe(str(sample.key_expr), sample.payload.to_bytes())
                    if str(sample.key_expr) == keys.truth(a.run):
                        started.set()

        pubs = {
            k: s.declare_publisher(k, congestion_control=block, allowed_destination=zenoh.Locality.REMOTE)
            for k, _ in gen.targets
        }
        print("fuzz_bus: connected", file=sys.stderr, flush=True)  # the test starts the agents now
        deadline = time.monotonic() + a.wait
        while not started.is_set() and not ended.is_set() and time.monotonic() < deadline:
            watch()
            time.sleep(0.001)
        if not started.is_set():
            print(json.dumps({"error": "no truth seen", **sent}))
            return 1
        t0 = time.perf_counter()
        while sent["total"] < a.count and not ended.is_set():
            watch()
            item = gen.next()
            if item is None:
                time.sleep(0.001)
                continue
            key, payload, kind, cat = item
            pubs[key].put(payload)
            sent["total"] += 1
            sent["by_key"][kind] += 1
            sent["by_category"][cat] += 1
            if a.by_step:
                # Ahead of the run: wait for its next state (polled: the rings are one slot).
                while sent["total"] * a.by_step >= a.count * (gen.newest_seq() + 1) and not ended.is_set():
                    time.sleep(0.0005)
                    watch()
            else:
                ahead = t0 + sent["total"] / a.rate - time.perf_counter()
                if ahead > 0:
                    time.sleep(ahead)
        sent["last_step_seen"] = gen.newest_seq()
        sent["all_before_end"] = sent["total"] >= a.count and not ended.is_set()
        sent["seconds"] = time.perf_counter() - t0
        del subs
    print(json.dumps(sent))
    return 0


if __name__ == "__main__":
    sys.exit(main())

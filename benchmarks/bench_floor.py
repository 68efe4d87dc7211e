"""The bus's own floor: a bare fan-out round trip, the least one lockstep step can cost.

A router session (the plant's place) publishes a 48-byte payload, the size of a StateMsg with
n = 3, to each of ``--clients`` client processes (the agents' places) on its own key; each
answers at once on its own reply key, and the router waits for every answer. One round is one
lockstep step with no physics and no control law. Per round, p50 / p99 / p99.9 / max [µs].

Variants (all but the handler settings are the project's own, from :mod:`coop.runtime.session`):

- ``--plant queue``: Python callbacks push into a ``queue.SimpleQueue`` (the design before
  issue 10); ``recv``: one FIFO subscriber per reply key, ``recv()`` on the main thread;
  ``direct``: callbacks run on Zenoh's own thread (``Callback(f, indirect=False)``) and push
  into the queue, whose ``get(timeout)`` keeps a precise deadline. It lost replies here
  (a 5 s wait ran out with the tuned runtime), so ``--all`` leaves it out.
  (A fourth way, ``try_recv()`` with 20 µs sleeps, hung within seconds here: not measured.)
- ``--client callback|recv``: the clients answer from a Python callback or from ``recv()``.
- ``--tuned``: what the roles of ``coop run`` use: express publishers, fewer runtime threads
  (:data:`coop.runtime.session.LATENCY_RUNTIME`), the CPUs kept out of deep idle states
  (:mod:`coop.runtime.cpu_latency`) and, since a031867 (2026-12-17), SCHED_FIFO at the roles' default
  priority (:mod:`coop.runtime.rt_priority`; normal scheduling where it is refused);
  ``--low-latency`` adds Zenoh's low-latency transport, which the roles leave off (see
  :func:`coop.runtime.session.make_config`).

Run: ``.venv/bin/python benchmarks/bench_floor.py [--rounds 5000] [--all]`` (``--all``: every
variant, alternated, about 1 min).
"""

from __future__ import annotations

import argparse
import json
import os
import queue
import statistics
import subprocess
import sys
import time

import numpy as np
import zenoh

from coop.runtime import cpu_latency, rt_priority
from coop.runtime.session import LATENCY_RUNTIME, free_port, local_endpoint, make_config, open_session

PAYLOAD = bytes(48)
BLOCK = zenoh.CongestionControl.BLOCK


def client(port: int, index: int, mode: str, tuned: bool, low_latency: bool = False) -> None:
    """One client: answer every ping on its own key until told to stop."""
    if tuned:
        cpu_latency.hold(0, "bench client")
        rt_priority.apply(rt_priority.DEFAULT_PRIORITY, "bench client", quiet=True)
    conf = make_config(connect=[local_endpoint(port)], low_latency=low_latency)
    with open_session(conf, latency_runtime=tuned) as s:
        pub = s.declare_publisher(f"floor/{index}/pong", express=tuned, congestion_control=BLOCK)
        if mode == "callback":
            stop = queue.SimpleQueue()
            sub = s.declare_subscriber(
                f"floor/{index}/ping",
                lambda smp: pub.put(smp.payload.to_bytes()) if smp.payload.to_bytes() else stop.put(1),
            )
            token = s.liveliness().declare_token(f"floor/alive/{index}")  # after the subscriber
            stop.get()
        else:
            sub = s.declare_subscriber(f"floor/{index}/ping")
            token = s.liveliness().declare_token(f"floor/alive/{index}")  # after the subscriber
            while True:
                payload = sub.recv().payload.to_bytes()
                if not payload:
                    break
                pub.put(payload)
        del sub, token


def measure(
    rounds: int, clients: int, plant: str, client_mode: str, tuned: bool, low_latency: bool = False
) -> np.ndarray:
    """Round times [s] of one variant, after 300 rounds of warm-up."""
    if tuned:
        cpu_latency.hold(0, "bench")
        rt_priority.apply(rt_priority.DEFAULT_PRIORITY, "bench", quiet=True)
    port = free_port()
    env = {k: v for k, v in os.environ.items() if k != "ZENOH_RUNTIME"}
    if tuned:
        env["ZENOH_RUNTIME"] = LATENCY_RUNTIME
    conf = make_config(listen=[local_endpoint(port)], low_latency=low_latency)
    with open_session(conf, latency_runtime=tuned) as s:
        alive = s.liveliness().declare_subscriber("floor/alive/*", history=True)
        procs = [
            subprocess.Popen(
                [
                    sys.executable,
                    __file__,
                    "--client",
                    str(port),
                    str(i),
                    client_mode,
                    str(int(tuned)),
                    str(int(low_latency)),
                ],
                env=env,
            )
            for i in range(clients)
        ]
        for _ in range(clients):
            alive.recv()
        pubs = [
            s.declare_publisher(f"floor/{i}/ping", express=tuned, congestion_control=BLOCK)
            for i in range(clients)
        ]
        if plant == "queue":
            inbox = queue.SimpleQueue()
            subs = [
                s.declare_subscriber(f"floor/{i}/pong", lambda smp: inbox.put(smp.payload.to_bytes()))
                for i in range(clients)
            ]
            wait = lambda: [inbox.get(timeout=5) for _ in range(clients)]  # noqa: E731
        elif plant == "direct":
            inbox = queue.SimpleQueue()
            subs = [
                s.declare_subscriber(
                    f"floor/{i}/pong",
                    zenoh.handlers.Callback(lambda smp: inbox.put(smp.payload.to_bytes()), indirect=False),
                )
                for i in range(clients)
            ]
            wait = lambda: [inbox.get(timeout=5) for _ in range(clients)]  # noqa: E731
        else:
            subs = [s.declare_subscriber(f"floor/{i}/pong") for i in range(clients)]
            wait = lambda: [sub.recv() for sub in subs]  # noqa: E731
        out = np.empty(rounds)
        for k in range(rounds + 300):
            t0 = time.perf_counter()
            for pub in pubs:
                pub.put(PAYLOAD)
            wait()
            if k >= 300:
                out[k - 300] = time.perf_counter() - t0
        for pub in pubs:
            pub.put(b"")
        for p in procs:
            p.wait(timeout=10)
        del subs, alive
    return out


#: (plant wait, client, tuned, low-latency transport). "direct" is left out: it lost replies
#: here once (a 5 s wait ran out), see the docstring. ("recv", "recv", True, False) is what
#: the roles of `coop run` do in lockstep.
VARIANTS = [
    ("queue", "callback", False, False),
    ("recv", "recv", False, False),
    ("queue", "recv", True, False),
    ("recv", "recv", True, False),
    ("recv", "recv", True, True),
]
ROLES = ("recv", "recv", True, False)


def summary(x: np.ndarray) -> dict:
    """p50, p99, p99.9 and max of round times, in µs."""
    us = x * 1e6
    return {
        "p50": float(np.percentile(us, 50)),
        "p99": float(np.percentile(us, 99)),
        "p999": float(np.percentile(us, 99.9)),
        "max": float(us.max()),
    }


def run_variant(rounds: int, clients: int, variant: tuple = ROLES) -> dict:
    """One variant in a process of its own: Zenoh's runtime settings are per process."""
    plant, cmode, tuned, low = variant
    cmd = [
        sys.executable,
        __file__,
        "--rounds",
        str(rounds),
        "--clients",
        str(clients),
        "--plant",
        plant,
        "--client-mode",
        cmode,
        "--json",
    ]
    cmd += (["--tuned"] if tuned else []) + (["--low-latency"] if low else [])
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=5000)
    p.add_argument("--clients", type=int, default=2)
    p.add_argument("--plant", choices=("queue", "direct", "recv"), default="queue")
    p.add_argument("--client-mode", choices=("callback", "recv"), default="recv")
    p.add_argument("--tuned", action="store_true")
    p.add_argument("--low-latency", action="store_true")
    p.add_argument("--all", action="store_true", help="every variant, alternated 3 times")
    p.add_argument("--json", action="store_true", help="print one JSON line of the summary")
    p.add_argument("--client", nargs=5, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.client:
        port, index, mode, tuned, low = args.client
        return client(int(port), int(index), mode, bool(int(tuned)), bool(int(low)))
    if not args.all:
        result = summary(
            measure(args.rounds, args.clients, args.plant, args.client_mode, args.tuned, args.low_latency)
        )
        if args.json:
            print(json.dumps(result))
            return
        results = {(args.plant, args.client_mode, args.tuned, args.low_latency): [result]}
    else:
        results = {v: [] for v in VARIANTS}
        for _ in range(3):
            for v in VARIANTS:  # alternated, so that every variant sees the same machine
                results[v].append(run_variant(args.rounds, args.clients, v))
    repeats = len(next(iter(results.values())))
    print(
        f"fan-out to {args.clients} clients, {args.rounds} rounds x {repeats}, medians of repeats; "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    print("| plant wait | client | tuned | low-latency | p50 [µs] | p99 [µs] | p99.9 [µs] | max [µs] |")
    print("|---|---|---|---|---|---|---|---|")
    for (plant, cmode, tuned, low), rs in results.items():
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
        print(
            f"| {plant} | {cmode} | {'yes' if tuned else 'no'} | {'yes' if low else 'no'} | "
            f"{med['p50']:.0f} | {med['p99']:.0f} | {med['p999']:.0f} | {med['max']:.0f} |"
        )


if __name__ == "__main__":
    main()

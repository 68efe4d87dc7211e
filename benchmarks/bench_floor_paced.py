"""The bus's floor in real time: a bare fan-out round every 1 ms, and the CPU it costs each process.

``bench_floor.py`` runs its rounds back to back and reports latency. A real-time step is paced
by the clock instead: every process sleeps between two rounds and pays a wake-up for each
message. This script paces the rounds at ``--period`` (1 ms, like ``coop run --mode
realtime``) and reports, besides latency, the CPU each process spends per round, every thread
counted (``time.process_time``): the least CPU per step the plant (router) and the agents
(clients) can cost over Zenoh, with the roles' settings (express publishers,
:data:`coop.runtime.session.LATENCY_RUNTIME`, ``/dev/cpu_dma_latency`` held at 0, SCHED_FIFO
where allowed).

Variants, alternated ``--repeats`` times:

- ``recv``: the clients answer from ``recv()`` on their main thread (what the agents do);
- ``direct``: the clients answer inside a Zenoh callback that runs on Zenoh's own thread
  (``Callback(f, indirect=False)``): one thread hand-off fewer per message, one GIL
  acquisition from a foreign thread more;
- ``unix``: as ``recv``, over a Unix socket (``unixsock-stream/``) instead of TCP loopback;
- ``peer``: as ``recv``, with every session in Zenoh's "peer" mode instead of a router and its
  clients (the clients still connect to the listening process only; multicast scouting off).

Run: ``.venv/bin/python benchmarks/bench_floor_paced.py [--rounds 5000] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import zenoh

from coop.runtime import cpu_latency, rt_priority
from coop.runtime.session import LATENCY_RUNTIME, free_port, local_endpoint, make_config, open_session

PAYLOAD = bytes(48)  # a StateMsg of n = 3
BLOCK = zenoh.CongestionControl.BLOCK
WARMUP = 300
VARIANTS = ("recv", "direct", "unix", "peer")


def endpoint(variant: str, port: int) -> str:
    return (
        f"unixsock-stream/{tempfile.gettempdir()}/coop-floor-{port}.sock"
        if variant == "unix"
        else local_endpoint(port)
    )


def _mode(variant: str) -> str | None:
    return "peer" if variant == "peer" else None  # None: router when listening, else client


def _tune(name: str) -> None:
    cpu_latency.hold(0, name)
    rt_priority.apply(rt_priority.DEFAULT_PRIORITY, name, quiet=True)


def client(variant: str, port: int, index: int, out: str) -> None:
    """Answer every ping on its own key; write this process's CPU per round [µs] to ``out``."""
    _tune("bench client")
    with open_session(
        make_config(connect=[endpoint(variant, port)], mode=_mode(variant)), latency_runtime=True
    ) as s:
        pub = s.declare_publisher(f"floor/{index}/pong", express=True, congestion_control=BLOCK)
        rounds, cpu_at_warm, done = [0], [0.0], threading.Event()

        def answer(payload: bytes) -> None:
            if not payload:
                done.set()
                return
            if rounds[0] == WARMUP:
                cpu_at_warm[0] = time.process_time()
            rounds[0] += 1
            pub.put(payload)

        if variant == "direct":
            handler = zenoh.handlers.Callback(lambda smp: answer(smp.payload.to_bytes()), indirect=False)
            sub = s.declare_subscriber(f"floor/{index}/ping", handler)
            token = s.liveliness().declare_token(f"floor/alive/{index}")  # after the subscriber
            done.wait()
        else:
            sub = s.declare_subscriber(f"floor/{index}/ping")
            token = s.liveliness().declare_token(f"floor/alive/{index}")
            while not done.is_set():
                answer(sub.recv().payload.to_bytes())
        cpu_us = (time.process_time() - cpu_at_warm[0]) / (rounds[0] - WARMUP) * 1e6
        with open(out, "w") as fh:
            json.dump({"cpu_us": cpu_us}, fh)
        del sub, token


def measure(variant: str, rounds: int, clients: int, period_s: float) -> dict:
    """One variant: latency p50 / p99 [µs] and CPU per round [µs] of the router and each client."""
    _tune("bench")
    port = free_port()
    env = {**os.environ, "ZENOH_RUNTIME": LATENCY_RUNTIME}
    with tempfile.TemporaryDirectory() as tmp:
        outs = [os.path.join(tmp, f"client{i}.json") for i in range(clients)]
        with open_session(
            make_config(listen=[endpoint(variant, port)], mode=_mode(variant)), latency_runtime=True
        ) as s:
            alive = s.liveliness().declare_subscriber("floor/alive/*", history=True)
            cmd = [sys.executable, __file__, "--client", variant, str(port)]
            procs = [subprocess.Popen([*cmd, str(i), outs[i]], env=env) for i in range(clients)]
            for _ in range(clients):
                alive.recv()
            pubs = [
                s.declare_publisher(f"floor/{i}/ping", express=True, congestion_control=BLOCK)
                for i in range(clients)
            ]
            subs = [s.declare_subscriber(f"floor/{i}/pong") for i in range(clients)]
            latency = []
            start = time.perf_counter()
            for k in range(rounds + WARMUP):
                if k == WARMUP:
                    cpu0 = time.process_time()
                wait = start + k * period_s - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
                t0 = time.perf_counter()
                for pub in pubs:
                    pub.put(PAYLOAD)
                for sub in subs:
                    sub.recv()
                if k >= WARMUP:
                    latency.append(time.perf_counter() - t0)
            router_cpu = (time.process_time() - cpu0) / rounds * 1e6
            for pub in pubs:
                pub.put(b"")
            for p in procs:
                p.wait(timeout=30)
        clients_cpu = []
        for o in outs:
            with open(o) as fh:
                clients_cpu.append(json.load(fh)["cpu_us"])
    latency.sort()
    return {
        "variant": variant,
        "p50_us": latency[len(latency) // 2] * 1e6,
        "p99_us": latency[int(0.99 * len(latency))] * 1e6,
        "router_cpu_us": router_cpu,
        "clients_cpu_us": clients_cpu,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=5000)
    p.add_argument("--clients", type=int, default=2)
    p.add_argument("--period", type=float, default=0.001, help="time between two rounds [s]")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--variant", choices=VARIANTS, action="append", help="default: all, alternated")
    p.add_argument("--one", nargs=1, help=argparse.SUPPRESS)  # one variant, in a process of its own
    p.add_argument("--client", nargs=4, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.client:
        variant, port, index, out = args.client
        return client(variant, int(port), int(index), out)
    if args.one:
        print(json.dumps(measure(args.one[0], args.rounds, args.clients, args.period)))
        return
    results: dict[str, list[dict]] = {v: [] for v in args.variant or VARIANTS}
    for _ in range(args.repeats):
        for v in results:  # alternated: every variant sees the same machine
            cmd = [sys.executable, __file__, "--one", v, "--rounds", str(args.rounds)]
            cmd += ["--clients", str(args.clients), "--period", str(args.period)]
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=True)
            results[v].append(json.loads(out.stdout.strip().splitlines()[-1]))
    print(
        f"fan-out to {args.clients} clients every {args.period * 1e3:g} ms, {args.rounds} rounds x "
        f"{args.repeats}, each cell the repeats in order; load average {os.getloadavg()[0]:.2f}"
    )
    print("| variant | p50 [µs] | p99 [µs] | router CPU [µs/round] (median) | clients CPU (median) |")
    print("|---|---|---|---|---|")
    for v, rs in results.items():
        keys = ("p50_us", "p99_us", "router_cpu_us")
        p50, p99, router = (" / ".join(f"{r[k]:.0f}" for r in rs) for k in keys)
        clients = " / ".join(", ".join(f"{c:.0f}" for c in r["clients_cpu_us"]) for r in rs)
        router_med = statistics.median(r["router_cpu_us"] for r in rs)
        clients_med = statistics.median(c for r in rs for c in r["clients_cpu_us"])
        print(f"| {v} | {p50} | {p99} | {router} ({router_med:.0f}) | {clients} ({clients_med:.0f}) |")


if __name__ == "__main__":
    main()

"""Arrays on the wire: msgpack bin of float64 bytes, or msgpack list of floats?

Times the round trip ``decode(encode(msg))`` (decode includes every validation check)
of a StateMsg with n = 3 and a DiagMsg with n = 3, m = 3, for both array formats. The
formats are timed side by side in one process, alternating batch by batch, so both see
the same machine load; the figure is the median over batches of the time per round trip.

Run: ``/work/venv/bin/python benchmarks/bench_codec.py`` (about 3 s on 2 cores).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

import msgpack
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout

from bus_schema.codec import BIN_ARRAYS, LIST_ARRAYS, WIRE_ARRAYS  # noqa: E402
from bus_schema.messages import DiagMsg, StateMsg  # noqa: E402

KEY = "coop/bench/left/q"


def make_messages(rng: np.random.Generator) -> dict[str, tuple[object, dict]]:
    """Benchmark cases: name -> (message, decode keyword arguments)."""
    n, m = 3, 3
    state = StateMsg(seq=12345, sim_time_s=12.345, q=rng.standard_normal(n))
    diag = DiagMsg(12345, 12.345, *(rng.standard_normal(n) for _ in range(6)), rng.standard_normal(m), 2.5e-5)
    return {"StateMsg n=3": (state, {}), "DiagMsg n=3 m=3": (diag, {"m": m})}


def round_trip(msg, fmt, n: int, extra: dict):
    """One encode + validated decode with array format ``fmt``."""
    return type(msg)._decode(msg._encode(fmt), KEY, n, fmt, **extra)


def time_batch(msg, fmt, extra: dict, number: int) -> float:
    """Seconds per round trip, averaged over ``number`` calls."""
    start = time.perf_counter()
    for _ in range(number):
        round_trip(msg, fmt, 3, extra)
    return (time.perf_counter() - start) / number


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=31, help="batches per format and case")
    parser.add_argument("--number", type=int, default=2000, help="round trips per batch")
    args = parser.parse_args()

    formats = (BIN_ARRAYS, LIST_ARRAYS)
    cases = make_messages(np.random.default_rng(0))
    for msg, extra in cases.values():  # the comparison is moot if a format loses bits
        for fmt in formats:
            assert round_trip(msg, fmt, 3, extra) == msg, (type(msg).__name__, fmt.name)

    print(
        f"# Python {platform.python_version()}, numpy {np.__version__}, "
        f"msgpack {'.'.join(map(str, msgpack.version))}, {platform.machine()}"
    )
    print(f"# {args.repeats} batches x {args.number} round trips, median per round trip")
    print("| message | format | payload [B] | median [µs] | min [µs] |")
    print("|---|---|---|---|---|")
    winners = {}
    for case, (msg, extra) in cases.items():
        times: dict[str, list[float]] = {fmt.name: [] for fmt in formats}
        time_batch(msg, formats[0], extra, args.number // 4)  # warm caches and allocator
        for i in range(args.repeats):
            # Alternate which format goes first, so neither always follows the other.
            for fmt in formats if i % 2 == 0 else formats[::-1]:
                times[fmt.name].append(time_batch(msg, fmt, extra, args.number))
        medians = {name: statistics.median(t) for name, t in times.items()}
        for fmt in formats:
            size = len(msg._encode(fmt))
            print(
                f"| {case} | {fmt.name} | {size} | {medians[fmt.name] * 1e6:.2f} "
                f"| {min(times[fmt.name]) * 1e6:.2f} |"
            )
        winners[case] = min(medians, key=medians.get)
        ratio = max(medians.values()) / min(medians.values())
        print(f"# {case}: {winners[case]} is faster by x{ratio:.2f}")
    print(f"# wire format in bus_schema.codec: {WIRE_ARRAYS.name}")


if __name__ == "__main__":
    main()

"""The rows' messages of a bag serialized to CDR by rosbags, in blocks, on every core.

Per message, rosbags' CDR serializer (pure Python, generated per type) and building the message
take about as long as its MCAP writer (BENCHMARKS.md, 2026-12-24): the writer must stay in one
process, the serializing need not. So blocks of :data:`BLOCK_ROWS` rows can be serialized by
worker processes (by default one fewer than the cores, on a host of 3 cores or more: on 2, one
worker made the paper's bag slower than one process, :func:`worker_count`), each block one
``bytes`` of its messages back to back with their lengths, in row order and, within a row, in
the order of :meth:`coop.results.bag_topics.TopicBuilder.row_topics`; the writer takes them in
block order, so the bag is byte for byte the one a single process writes. A process that may
not start children (a daemon, such as a Dask worker) or a bag of one block serializes in
process.
"""

from __future__ import annotations

import multiprocessing
import os
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ProcessPoolExecutor

from coop.results.bag_topics import TopicBuilder

#: Rows per block: large enough that a block's round trip (~1 ms) is a small part of its
#: serializing (16 messages a row for two arms, 2000 rows: ~0.3 s), small enough to keep the
#: writer busy from the start.
BLOCK_ROWS = 2000

# The worker's builder, made once per worker process by _init.
_builder: TopicBuilder | None = None


def typestore():
    """The type store of every bag: rosbags' bundled ROS 2 Jazzy types."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def stamp_of(store, t_ns: int):
    """builtin_interfaces/msg/Time of ``t_ns`` [ns]."""
    return store.types["builtin_interfaces/msg/Time"](sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def serialize_block(builder: TopicBuilder, start: int, ns: list[int]) -> tuple[bytes, list[int]]:
    """Rows start, start + 1, ... (stamps ``ns`` [ns]) of ``builder``'s row topics as CDR: the
    messages back to back, and their lengths [bytes], row by row, topic by topic."""
    store = builder.typestore
    serialize = store.serialize_cdr
    topics = [(t.msgtype, t.build) for t in builder.row_topics()]
    parts, lengths = [], []
    for i, t_ns in enumerate(ns, start):
        stamp = stamp_of(store, t_ns)
        for msgtype, build in topics:
            data = serialize(build(i, stamp), msgtype)
            parts.append(data)
            lengths.append(len(data))
    return b"".join(parts), lengths


def _init(scenario, truth, scene) -> None:
    global _builder
    _builder = TopicBuilder(scenario, truth, scene, typestore())


def _block(start: int, ns: list[int]) -> tuple[bytes, list[int]]:
    assert _builder is not None, "a worker without its builder"
    return serialize_block(_builder, start, ns)


#: Cores this process must have for the writer to get worker processes by default: on the
#: project's shared 2-core host one worker and the writer waited on each other and took longer
#: than one process (BENCHMARKS.md, 2026-12-24), so two cores write in one process.
MIN_CORES_FOR_WORKERS = 3


def worker_count() -> int:
    """Serializing processes by default: one fewer than this process's cores if it has at least
    :data:`MIN_CORES_FOR_WORKERS`, else none (0: this process alone); none in a daemon process,
    which may not start children (a Dask worker)."""
    cores = len(os.sched_getaffinity(0))
    if multiprocessing.current_process().daemon or cores < MIN_CORES_FOR_WORKERS:
        return 0
    return cores - 1


def serialized_rows(
    builder: TopicBuilder, ns: list[int], workers: int | None = None, block_rows: int | None = None
) -> Iterator[tuple[int, list[memoryview]]]:
    """(row, its messages' CDR, one per row topic) of every row, in row order; ``ns``: the
    rows' stamps [ns]. ``workers``: processes that serialize (None: :func:`worker_count`; 0:
    this one alone); ``block_rows``: rows a block (None: :data:`BLOCK_ROWS`)."""
    workers = worker_count() if workers is None else workers
    block_rows = block_rows or BLOCK_ROWS
    starts = range(0, len(ns), block_rows)
    per_row = len(builder.row_topics())
    if workers == 0 or len(starts) <= 1:
        for a in starts:
            blob, lengths = serialize_block(builder, a, ns[a : a + block_rows])
            yield from _rows(a, blob, lengths, per_row)
        return
    args = (builder.scenario, builder.truth, builder.scene)
    with ProcessPoolExecutor(workers, initializer=_init, initargs=args) as pool:
        pending: deque[tuple[int, Future[tuple[bytes, list[int]]]]] = deque()
        for a in starts:
            pending.append((a, pool.submit(_block, a, ns[a : a + block_rows])))
            # at most two blocks a worker in flight: memory stays bounded, workers stay busy
            while len(pending) >= 2 * workers or (a == starts[-1] and pending):
                b, future = pending.popleft()
                blob, lengths = future.result()
                yield from _rows(b, blob, lengths, per_row)


def _rows(
    start: int, blob: bytes, lengths: list[int], per_row: int
) -> Iterator[tuple[int, list[memoryview]]]:
    view, pos = memoryview(blob), 0
    for k in range(0, len(lengths), per_row):
        row = []
        for n in lengths[k : k + per_row]:
            row.append(view[pos : pos + n])
            pos += n
        yield start + k // per_row, row

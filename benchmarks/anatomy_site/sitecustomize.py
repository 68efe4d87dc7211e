"""Timestamps of one lockstep step in each role, for benchmarks/bench_anatomy.py only.

Python imports this module at start-up when its folder is on PYTHONPATH. It does nothing
unless COOP_ANATOMY_DIR is set; then, in a ``coop plant`` or ``coop agent`` process, it wraps
a few methods with time.perf_counter() stamps (CLOCK_MONOTONIC: one clock for every process of
the machine) and time.thread_time() (CPU of the calling thread), and writes them to
COOP_ANATOMY_DIR/<role>.json at exit. The wrapped methods are private: this follows the code,
it is not an interface.
"""

import atexit
import json
import os
import sys
import time

_DIR = os.environ.get("COOP_ANATOMY_DIR")
_ARGV = f" {' '.join(sys.argv)} "
LOG: list = []
pc, cpu = time.perf_counter, time.thread_time


def _agent() -> str:
    import agents.node as node
    import agents.process as process

    on_state, init, step, prepare = (
        process.AgentProcess._on_state,
        process.AgentProcess.__init__,
        node.AgentNode.on_state,
        node.AgentNode.prepare,
    )

    class TimedPublisher:
        def __init__(self, pub):
            self.pub = pub

        def put(self, payload, **kw):
            w, c = pc(), cpu()
            self.pub.put(payload, **kw)
            LOG.append(("put", pc() - w, cpu() - c))

    def timed_init(self, *a, **kw):
        init(self, *a, **kw)
        self.tau_pub = TimedPublisher(self.tau_pub)

    def timed_on_state(self, sample):
        w, c = pc(), cpu()
        on_state(self, sample)
        LOG.append(("sample", w, pc(), cpu() - c))

    def timed_step(self, msg, *a, **kw):
        c = cpu()
        out = step(self, msg, *a, **kw)
        LOG.append(("step", msg.seq, pc(), cpu() - c))
        return out

    def timed_prepare(self, seq):
        w = pc()
        prepare(self, seq)
        LOG.append(("prepare", w, pc()))

    process.AgentProcess.__init__ = timed_init
    process.AgentProcess._on_state = timed_on_state
    node.AgentNode.on_state = timed_step
    node.AgentNode.prepare = timed_prepare
    return "agent_" + sys.argv[sys.argv.index("--robot") + 1]


def _plant() -> str:
    import plant.zenoh_exchange as zx

    call, collect, take = zx.ZenohExchange.__call__, zx.ZenohExchange._collect, zx.ZenohExchange._take

    def timed_call(self, states, truths, during=None):
        LOG.append(("call", pc()))

        def timed_during():
            LOG.append(("during", pc()))
            if during is not None:
                during()
            LOG.append(("during_end", pc()))

        out = call(self, states, truths, timed_during)
        LOG.append(("ret", pc()))
        return out

    def timed_collect(self, k, until):
        LOG.append(("col", pc()))
        out = collect(self, k, until)
        LOG.append(("col_end", pc()))
        return out

    def timed_take(self, k, r, sample, got, want):
        LOG.append(("take", r, pc()))
        return take(self, k, r, sample, got, want)

    zx.ZenohExchange.__call__ = timed_call
    zx.ZenohExchange._collect = timed_collect
    zx.ZenohExchange._take = timed_take
    return "plant"


if _DIR:
    _role = _agent() if " agent " in _ARGV else _plant() if " plant " in _ARGV else None
    if _role:
        atexit.register(lambda: json.dump(LOG, open(os.path.join(_DIR, f"{_role}.json"), "w")))

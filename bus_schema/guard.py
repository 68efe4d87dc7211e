"""Receiver-side bookkeeping: sequence checks and rejection counts.

Zenoh delivers each publisher's samples in order, but a receiver can still see old or
repeated steps (a restarted peer, a second plant on the same run by mistake) or a step
from far ahead (a peer of another run with a colliding id). :class:`SequenceGuard`
turns those into :class:`BusSchemaError`, and :class:`RejectCounter` counts every
rejection for ``metrics.json`` without flooding the log at the control rate.
"""

from __future__ import annotations

import logging

from .errors import REJECT_KINDS, BusSchemaError


class SequenceGuard:
    """Accept strictly increasing ``seq`` values on one key.

    Usage: ``guard.check(msg.seq)``, then handle the message, then
    ``guard.accept(msg.seq)``; a message that fails later checks is not recorded.

    Attributes:
        key: key expression guarded, used in error messages.
        max_gap: largest accepted jump ahead of the last accepted seq [steps]. The
            default, 1000 steps, is a second of lost messages at 1 kHz: past that the
            sender is not the peer we were talking to.
        last: last accepted seq, None before the first one.
    """

    def __init__(self, key: str, max_gap: int = 1000):
        self.key = key
        self.max_gap = max_gap
        self.last: int | None = None

    def check(self, seq: int, expected: int | None = None) -> None:
        """Raise if ``seq`` should not be processed.

        Args:
            seq: step index of the received message.
            expected: if given, the largest seq the receiver can legitimately get now,
                e.g. the plant expects a TorqueMsg for the step it just published.

        Raises:
            BusSchemaError: kind ``stale_seq`` (seq < last), ``duplicate_seq``
                (seq == last) or ``future_seq`` (seq > expected, or seq > last + max_gap).
        """
        last = self.last
        if expected is not None and seq > expected:
            reason = f"seq {seq} is ahead of expected {expected}"
            raise BusSchemaError(self.key, "future_seq", reason)
        if last is None:
            return
        if seq < last:
            reason = f"seq {seq} is older than last accepted {last}"
            raise BusSchemaError(self.key, "stale_seq", reason)
        if seq == last:
            raise BusSchemaError(self.key, "duplicate_seq", f"seq {seq} was already accepted")
        if seq > last + self.max_gap:
            raise BusSchemaError(
                self.key, "future_seq", f"seq {seq} jumps more than {self.max_gap} past {last}"
            )

    def accept(self, seq: int) -> None:
        """Record ``seq`` as the last processed step."""
        self.last = seq


class RejectCounter:
    """Count rejected messages per kind; log only the first of each kind.

    One bad peer at 1 kHz would write a thousand lines a second; the first line says
    what is wrong, the counts in ``metrics.json`` say how often.

    Args:
        logger: where the first rejection of each kind goes (warning level); defaults
            to the ``bus_schema`` logger.
    """

    def __init__(self, logger: logging.Logger | None = None):
        self._logger = logger if logger is not None else logging.getLogger("bus_schema")
        self._counts = dict.fromkeys(REJECT_KINDS, 0)

    def add(self, error: BusSchemaError) -> None:
        """Count one rejection, logging it if it is the first of its kind."""
        self._counts[error.kind] += 1
        if self._counts[error.kind] == 1:
            self._logger.warning(
                "rejected a message (%s): %s; further %r rejections are counted, not logged",
                error.kind,
                error,
                error.kind,
            )

    @property
    def total(self) -> int:
        """Number of rejections of every kind."""
        return sum(self._counts.values())

    def as_dict(self) -> dict[str, int]:
        """Kind -> count, every kind of REJECT_KINDS included (zeros too), for metrics.json."""
        return dict(self._counts)

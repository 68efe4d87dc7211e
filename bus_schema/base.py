"""What every message shares: the schema version, bit-exact equality, field normalisers.

Kept apart from the message classes so that :mod:`bus_schema.messages` (control loop)
and :mod:`bus_schema.monitoring` (dashboard) read as plain lists of messages.
"""

from __future__ import annotations

import operator
import struct
from dataclasses import fields

import numpy as np

#: Version of every wire map; bump it when an entry is removed or changes meaning.
SCHEMA_VERSION = 1


def _same(a: object, b: object) -> bool:
    """Bit-exact equality, so that ``decode(encode(m)) == m`` means "nothing lost"."""
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return isinstance(b, float) and struct.pack("<d", a) == struct.pack("<d", b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


class Message:
    """Base of the message dataclasses.

    Gives bit-exact ``==`` (numpy arrays have no truth value, and ``0.0 == -0.0``
    would hide a lost sign bit); messages are unhashable, like the arrays they hold.
    """

    __slots__ = ()

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))  # type: ignore[arg-type]

    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def _trusted(cls, *values: object):
        """Build from values that decode has already validated, skipping __post_init__.

        decode's checks are stricter than __post_init__'s, and running both made a
        DiagMsg decode 1.4 times slower (14 instead of 10 µs for n = 3, measured).
        """
        self = object.__new__(cls)
        for name, value in zip(cls.__match_args__, values, strict=True):  # type: ignore[attr-defined]  # field order
            object.__setattr__(self, name, value)
        return self

    # Normalisers for __post_init__: they catch sender bugs (ValueError, not a bus
    # error) and make every field a plain int, float or float64 array.
    def _vec(self, name: str, size: int | None = None) -> int:
        a = np.asarray(getattr(self, name), dtype=np.float64)
        if a.ndim != 1 or (size is not None and a.shape[0] != size):
            want = f"({size},)" if size is not None else "1-D"
            raise ValueError(f"{type(self).__name__}.{name} must have shape {want}, got {a.shape}")
        object.__setattr__(self, name, a)
        return a.shape[0]

    def _seq(self) -> None:
        seq = self.seq  # type: ignore[attr-defined]
        if isinstance(seq, bool) or operator.index(seq) < 0:
            raise ValueError(f"{type(self).__name__}.seq must be an int >= 0, got {seq!r}")
        object.__setattr__(self, "seq", operator.index(seq))

    def _float(self, name: str) -> None:
        object.__setattr__(self, name, float(getattr(self, name)))

    def _str(self, name: str) -> None:
        if not isinstance(getattr(self, name), str):
            raise ValueError(f"{type(self).__name__}.{name} must be a str")

    def _same_n(self, names: tuple[str, ...]) -> int:
        sizes = {name: self._vec(name) for name in names}
        if len(set(sizes.values())) > 1:
            raise ValueError(f"{type(self).__name__} arrays differ in length: {sizes}")
        return sizes[names[0]]

"""What a role runs, as named values, and their digest: the message of the start-up check.

Before its loop the plant asks every agent, and the dashboard, whether it runs what the plant
runs: it queries the role's digest key (``keys.digest(run, robot)``, ``keys.run_digest(run)``)
with a :class:`DigestMsg` of what the plant runs for that role as the query's payload, and the
role answers with a :class:`DigestMsg` of what it runs itself. Each side compares the two,
field by field (:meth:`DigestMsg.differences`): a role that differs stops with one sentence
naming the first field, and the plant refuses the run (the sentences are
:mod:`coop.runtime.agreement`'s, the fields :mod:`coop.scenario.digest`'s).

A field is a name and the canonical text of its value, e.g. ``("duration_s", "6.0")``,
``("robots.a465.gains.K_R", "[80.0,80.0,80.0]")``: values travel, not only a hash, so that the
sentence can give both. :attr:`DigestMsg.digest` is the SHA-256 of the fields, the one figure
to compare by eye; it is computed on each side, never sent. Like every payload from the bus,
one that arrives is untrusted: ``decode`` checks it and raises only
:class:`bus_schema.errors.BusSchemaError`.

Wire map: ``{"v": 1, "n": scenario name, "f": [field name, ...], "x": [value text, ...]}``
(``f`` and ``x`` of the same length, at most ``codec.MAX_ARRAY_LEN`` entries; names unique
and not empty). The scenario's name is sent for the sentence only: it is no field, so that
one file under two names is the same scenario.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

from .base import SCHEMA_VERSION, Message
from .codec import MAX_ARRAY_LEN, MAX_STR_LEN, pack_map, read_str, unpack_map
from .errors import BusSchemaError

#: A field as it travels: (name, canonical text of its value).
Field = tuple[str, str]
#: One difference: (name, this side's text, the other side's), None where a side has no such field.
Difference = tuple[str, str | None, str | None]


def _check_fields(fields: tuple) -> tuple[Field, ...]:
    """Sender-side normaliser: a tuple of unique (str, str) pairs (ValueError otherwise)."""
    out = tuple((name, text) for name, text in fields)
    if not all(isinstance(n, str) and n and isinstance(t, str) for n, t in out):
        raise ValueError("DigestMsg.fields must be (name, text) pairs of strings, names not empty")
    if len({n for n, _ in out}) != len(out):
        raise ValueError("DigestMsg.fields must have unique names")
    if len(out) > MAX_ARRAY_LEN or any(len(n) > MAX_STR_LEN or len(t) > MAX_STR_LEN for n, t in out):
        raise ValueError(f"DigestMsg: at most {MAX_ARRAY_LEN} fields of at most {MAX_STR_LEN} characters")
    return out


def _read_strings(m: dict, key: str, wire: str, name: str) -> list[str]:
    v = m.get(wire)
    if v is None:
        raise BusSchemaError(key, "missing_field", f"field {wire!r} ({name}) is missing")
    if type(v) is not list or not all(type(s) is str for s in v):
        raise BusSchemaError(key, "bad_type", f"{wire!r} ({name}) is not a list of str")
    return v


@dataclass(frozen=True, eq=False, slots=True)
class DigestMsg(Message):
    """What a role runs, plant -> role (query payload) and role -> plant (reply), on the
    role's digest key.

    Attributes:
        scenario: the scenario's name (for the sentence; not a field).
        fields: (name, canonical value text) pairs, in the order the first difference is
            looked for; names unique.

    Wire map: ``{"v": 1, "n": scenario, "f": [name, ...], "x": [text, ...]}``.
    """

    scenario: str
    fields: tuple[Field, ...]

    def __post_init__(self) -> None:
        self._str("scenario")
        object.__setattr__(self, "fields", _check_fields(self.fields))

    @property
    def digest(self) -> str:
        """SHA-256 (hex) of the fields, over their canonical JSON: equal fields, equal digest."""
        text = json.dumps([list(f) for f in self.fields], ensure_ascii=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def differences(self, other: DigestMsg) -> list[Difference]:
        """Every field whose text differs, in this message's order, then the fields only
        ``other`` has: (name, this text, other's text), None for an absent field."""
        mine, theirs = dict(self.fields), dict(other.fields)
        out = [(n, t, theirs.get(n)) for n, t in self.fields if theirs.get(n) != t]
        return out + [(n, None, t) for n, t in other.fields if n not in mine]

    def encode(self) -> bytes:
        """Payload bytes of this message."""
        names = [n for n, _ in self.fields]
        texts = [t for _, t in self.fields]
        return pack_map({"v": SCHEMA_VERSION, "n": self.scenario, "f": names, "x": texts})

    @classmethod
    def decode(cls, payload: bytes, *, key: str, n: int | None = None) -> DigestMsg:
        """Validate and decode; ``n`` is unused (every ``decode`` has the same signature)."""
        m = unpack_map(payload, key, SCHEMA_VERSION)
        scenario = read_str(m, key, "n", "scenario")
        names = _read_strings(m, key, "f", "field names")
        texts = _read_strings(m, key, "x", "field values")
        if len(names) != len(texts):
            raise BusSchemaError(key, "shape", f"'f' has {len(names)} names and 'x' {len(texts)} values")
        if not all(names) or len(set(names)) != len(names):
            raise BusSchemaError(key, "bad_type", "'f' (field names) has an empty or a repeated name")
        return cls._trusted(scenario, tuple(zip(names, texts, strict=True)))

"""Rerun columns built straight as Arrow arrays, for ``rec.send_columns``: about half the CPU.

``rr.Scalars.columns(...)``, ``rr.Transform3D.columns(...)`` and ``rr.TimeColumn(...)`` run
Rerun's per-archetype converters and then ``pa.ListArray.from_arrays`` for every call: 50-250
µs of Python each, before Rerun's own encoding of the chunk. The dashboard makes 33 such
calls a flush, so building the same arrays here (one ``from_buffers`` each) took a flush of a
live view from 13 to 7 ms of CPU (2026-12-21, BENCHMARKS.md).

The component descriptors and Arrow types are taken once from Rerun's own archetype columns
(so they follow the installed rerun-sdk), and ``tests/unit/test_dashboard_columns.py`` checks
that every array equals the one Rerun builds. The objects below implement the protocol that
``send_columns`` reads: ``component_descriptor()`` / ``timeline_name()`` and ``as_arrow_array()``.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr


class Column:
    """One component column: a descriptor and its Arrow list array (one list per row)."""

    __slots__ = ("descriptor", "array")

    def __init__(self, descriptor, array: pa.Array):
        self.descriptor, self.array = descriptor, array

    def component_descriptor(self):
        return self.descriptor

    def as_arrow_array(self) -> pa.Array:
        return self.array


class TimeIndex:
    """The ``sim_time`` timeline (a duration) of N rows."""

    __slots__ = ("array",)

    def __init__(self, t_s: np.ndarray):
        """``t_s``: sim times [s], (N,)."""
        ns = np.rint(np.asarray(t_s, float) * 1e9).astype(np.int64)
        self.array = pa.array(ns, type=pa.duration("ns"))

    def timeline_name(self) -> str:
        return "sim_time"

    def as_arrow_array(self) -> pa.Array:
        return self.array


def _template(columns) -> dict:
    """name -> (descriptor, Arrow list type) of Rerun's own columns (one row of data)."""
    out = {}
    for c in columns:
        d = c.component_descriptor()
        out[d.component] = (d, c.as_arrow_array().type)
    return out


_ONE = np.zeros((1, 3))
_SCALARS = _template(rr.Scalars.columns(scalars=[0.0]))["Scalars:scalars"]
_TRANSFORM = _template(rr.Transform3D.columns(translation=_ONE, quaternion=[[0.0, 0.0, 0.0, 1.0]]))
_ARROWS = _template(rr.Arrows3D.columns(vectors=_ONE, origins=_ONE))


def _lists(list_type: pa.DataType, child: pa.Array, n: int, width: int) -> pa.Array:
    """N rows of ``width`` items each of ``child``."""
    offsets = np.arange(0, n * width + 1, width, dtype=np.int32)
    return pa.Array.from_buffers(list_type, n, [None, pa.py_buffer(offsets)], children=[child])


def scalars(values: np.ndarray) -> list[Column]:
    """``rr.Scalars.columns(scalars=values)``: (N,) one series, (N, k) k series."""
    v = np.asarray(values, dtype=np.float64)
    n, width = len(v), (1 if v.ndim == 1 else v.shape[1])
    descriptor, list_type = _SCALARS
    return [Column(descriptor, _lists(list_type, pa.array(v.ravel()), n, width))]


def _vectors(spec: tuple, values: np.ndarray) -> Column:
    """One fixed-size float32 vector per row, (N, w)."""
    descriptor, list_type = spec
    item = list_type.value_type  # fixed_size_list<float32>[w]
    v = np.ascontiguousarray(values, dtype=np.float32)
    fixed = pa.FixedSizeListArray.from_arrays(pa.array(v.ravel()), type=item)
    return Column(descriptor, _lists(list_type, fixed, len(v), 1))


def transforms(translation: np.ndarray, quaternion: np.ndarray) -> list[Column]:
    """``rr.Transform3D.columns(translation=..., quaternion=...)``: (N, 3) [m], (N, 4) xyzw."""
    return [
        _vectors(_TRANSFORM["Transform3D:translation"], translation),
        _vectors(_TRANSFORM["Transform3D:quaternion"], quaternion),
    ]


def arrows(vectors: np.ndarray, origins: np.ndarray) -> list[Column]:
    """``rr.Arrows3D.columns(vectors=..., origins=...)``: (N, 3) each [m]."""
    return [_vectors(_ARROWS["Arrows3D:vectors"], vectors), _vectors(_ARROWS["Arrows3D:origins"], origins)]

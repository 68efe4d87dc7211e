"""dashboards.columns builds, as plain Arrow, the very columns Rerun's archetypes build: same
component descriptors, same Arrow types, same values (float32 vectors rounded as Rerun rounds
them), for one and for several rows and series."""

from __future__ import annotations

import numpy as np
import pytest
import rerun as rr

from dashboards import columns


def _by_name(cols) -> dict:
    return {c.component_descriptor().component: c for c in cols}


def _same(mine, rerun_cols) -> None:
    a, b = _by_name(mine), _by_name(rerun_cols)
    assert a.keys() == b.keys()
    for name in a:
        assert a[name].component_descriptor() == b[name].component_descriptor(), name
        x, y = a[name].as_arrow_array(), b[name].as_arrow_array()
        assert x.type == y.type, name
        assert x.to_pylist() == y.to_pylist(), name


@pytest.mark.parametrize("n", [1, 7])
def test_columns_equal_rerun_archetype_columns(n):
    rng = np.random.default_rng(n)
    v3, q = rng.normal(size=(n, 3)), rng.normal(size=(n, 4))
    _same(columns.scalars(v3[:, 0]), rr.Scalars.columns(scalars=v3[:, 0]))
    _same(columns.scalars(v3), rr.Scalars.columns(scalars=v3))
    _same(columns.transforms(v3, q), rr.Transform3D.columns(translation=v3, quaternion=q))
    _same(columns.arrows(v3, 2 * v3), rr.Arrows3D.columns(vectors=v3, origins=2 * v3))


def test_time_index_equals_rerun_time_column():
    t = np.arange(5) * 1e-3 + 12.0
    mine, theirs = columns.TimeIndex(t), rr.TimeColumn("sim_time", duration=t)
    assert mine.timeline_name() == theirs.timeline_name()
    assert mine.as_arrow_array().type == theirs.as_arrow_array().type
    assert mine.as_arrow_array().to_pylist() == theirs.as_arrow_array().to_pylist()

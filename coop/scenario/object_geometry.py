"""The held object's shape: a box, or a right prism with a vertical axis, as a convex polytope.

Everything is in the object's own frame: origin at its centre (the grasp centre of the path),
axes parallel to the world's while it rests on its stand [m].

- box: half extents (a, b, c) along x, y, z;
- prism: a convex polygon of vertices v_k = (x_k, y_k) counter-clockwise in the x-y plane,
  extruded over |z| <= h (``half_height_m``). Three vertices at 120 deg make the triangular
  prism that three fingers can squeeze with equal forces.

A face is the plane {x : m . x = d} with outward unit normal m; the polytope is
{x : m_j . x <= d_j for every face j}. For a polygon edge v_k -> v_k+1 (counter-clockwise) the
outward normal is m = (e_y, -e_x, 0) / |e| with e = v_k+1 - v_k, and d = m . v_k.

A finger's contact is consistent with the object when its push direction n (into the object)
is the inward normal of one face, n = -m_j, and its contact point (centre + contact_offset)
lies on that face: |m_j . c - d_j| and every m_k . c - d_k are at most CONTACT_TOLERANCE_M.
"""

from __future__ import annotations

import numpy as np

#: How far a contact point may be off its face, or outside the object [m].
CONTACT_TOLERANCE_M = 1e-6
#: How far a push direction may be from a face's inward normal (norm of the difference) [-].
NORMAL_TOLERANCE = 1e-6


def polygon_is_convex_ccw(vertices_xy: np.ndarray) -> bool:
    """True if the closed polygon turns left (positive cross product) at every vertex."""
    v = np.asarray(vertices_xy, dtype=float)
    e = np.roll(v, -1, axis=0) - v
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    return bool(np.all(cross > 0.0))


def vertices(obj) -> np.ndarray:
    """The polytope's vertices in the object frame, (V, 3) [m]: 8 for a box, 2 N for a prism."""
    if obj.shape == "box":
        a, b, c = obj.half_size_m
        return np.array([[sx * a, sy * b, sz * c] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    xy = np.asarray(obj.prism_vertices_xy_m, dtype=float)
    h = obj.half_height_m
    return np.vstack([np.column_stack([xy, np.full(len(xy), z)]) for z in (-h, h)])


def half_height_m(obj) -> float:
    """Half the object's height along z [m]: the centre is this far above the stand's top."""
    return float(obj.half_size_m[2]) if obj.shape == "box" else float(obj.half_height_m)


def face_planes(obj) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals m_j (F, 3) and offsets d_j (F,) [m] of every face (module doc)."""
    if obj.shape == "box":
        half = np.asarray(obj.half_size_m, dtype=float)
        normals = np.vstack([np.eye(3), -np.eye(3)])
        return normals, np.concatenate([half, half])
    xy = np.asarray(obj.prism_vertices_xy_m, dtype=float)
    e = np.roll(xy, -1, axis=0) - xy
    m = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1)[:, None]
    side = np.column_stack([m, np.zeros(len(m))])
    normals = np.vstack([side, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    offsets = np.concatenate([np.einsum("ij,ij->i", m, xy), [obj.half_height_m] * 2])
    return normals, offsets


def contact_face(obj, contact_offset_m, push_direction) -> int | None:
    """Index of the face that a finger pushing along ``push_direction`` at the point
    ``contact_offset_m`` (object frame) touches, or None if none matches (module doc)."""
    c = np.asarray(contact_offset_m, dtype=float)
    n = np.asarray(push_direction, dtype=float)
    normals, offsets = face_planes(obj)
    if np.any(normals @ c - offsets > CONTACT_TOLERANCE_M):
        return None  # outside the object
    for j, (m, d) in enumerate(zip(normals, offsets)):
        if np.linalg.norm(m + n) <= NORMAL_TOLERANCE and abs(m @ c - d) <= CONTACT_TOLERANCE_M:
            return j
    return None


def mesh_faces(obj) -> np.ndarray:
    """Triangles (T, 3) into :func:`vertices`, counter-clockwise seen from outside (prism only;
    MuJoCo takes the convex hull of the vertices anyway, this is for drawing)."""
    k = len(obj.prism_vertices_xy_m)
    tris = [[0, j + 1, j] for j in range(1, k - 1)]  # bottom, seen from below
    tris += [[k, k + j, k + j + 1] for j in range(1, k - 1)]  # top, seen from above
    for j in range(k):
        a, b = j, (j + 1) % k
        tris += [[a, b, k + b], [a, k + b, k + a]]
    return np.array(tris, dtype=np.int32)

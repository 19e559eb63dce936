"""Vertex normals in object space (docs/scene-format.md, "Vertex normals").

Vertices at exactly the same position are one vertex here, so a mesh whose
file splits vertices along seams (as OBJ files with texture coordinates do)
still gets smooth normals across the seam. A facet whose cross product
``(v1 - v0) x (v2 - v0)`` is exactly zero is left out. Everything is float64.
"""

from __future__ import annotations

import numpy as np

METHODS = ("average", "area", "angle")


def unit_rows(v: np.ndarray) -> np.ndarray:
    """Rows of ``v`` (N, 3) scaled to unit length; zero rows stay zero.

    Dividing by the largest component first keeps the squared length from
    underflowing (or overflowing) for vectors of size 1e-200 (or 1e200).
    """
    v = np.asarray(v, dtype=np.float64)
    scale = np.max(np.abs(v), axis=-1, keepdims=True)
    nonzero = scale > 0
    m = v / np.where(nonzero, scale, 1.0)
    length = np.sqrt(np.sum(m * m, axis=-1, keepdims=True))
    return np.where(nonzero, m / np.where(nonzero, length, 1.0), 0.0)


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N, 3) rows a x b: each component a product minus a product, as np.cross computes it (the same
    bits), without its copies of the operands (facet_cross of 10M faces: 1.0 s, 3.1 with np.cross)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    out = np.empty(a.shape, np.float64)
    np.subtract(a1 * b2, a2 * b1, out=out[:, 0])
    np.subtract(a2 * b0, a0 * b2, out=out[:, 1])
    np.subtract(a0 * b1, a1 * b0, out=out[:, 2])
    return out


def _edges(vertices: np.ndarray, faces: np.ndarray) -> tuple:
    """Each face's edges from its first corner, (v1 - v0, v2 - v0), (F, 3) float64 each."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    p0 = v[f[:, 0]]
    return v[f[:, 1]] - p0, v[f[:, 2]] - p0


def facet_cross(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) float64 cross products (v1 - v0) x (v2 - v0): twice the area times the unit normal."""
    # only "exactly zero or not" is read from this, so overflow to inf is harmless
    with np.errstate(over="ignore", invalid="ignore"):
        return cross_rows(*_edges(vertices, faces))


def _corner_angles(p: np.ndarray) -> np.ndarray:
    """(F, 3) interior angles in radians of triangles p (F, 3, 3) at each corner."""
    e1 = np.roll(p, -1, axis=1) - p  # corner k -> k + 1
    e2 = np.roll(p, -2, axis=1) - p  # corner k -> k + 2
    # atan2 does not care about scale, so unit-ise by the largest component to
    # keep tiny meshes out of underflow; it also stays accurate near 0 and pi
    # where acos(dot) does not.
    e1 = e1 / np.maximum(np.max(np.abs(e1), axis=-1, keepdims=True), np.finfo(float).tiny)
    e2 = e2 / np.maximum(np.max(np.abs(e2), axis=-1, keepdims=True), np.finfo(float).tiny)
    sin = np.linalg.norm(np.cross(e1, e2), axis=-1)
    cos = np.sum(e1 * e2, axis=-1)
    return np.arctan2(sin, cos)


def _facet_weights(vertices, faces, method):
    """(face rows kept, unit normals (G, 3), per-corner weights (G, 3, 3)) of the non-zero-area faces;
    the weights are None for "average", where each corner weighs its face's unit normal."""
    e1, e2 = _edges(vertices, faces)
    with np.errstate(over="ignore", invalid="ignore"):  # only "exactly zero or not" is read from it
        good = np.any(cross_rows(e1, e2) != 0.0, axis=1)
    face_index = np.nonzero(good)[0]
    # Directions come from edges divided by their largest component, so a
    # mesh of size 1e200 (whose raw cross products overflow) or 1e-160 (whose
    # squared lengths underflow) gets the same normals as a unit-sized one.
    if not good.all():
        e1, e2 = e1[good], e2[good]
    s1 = np.max(np.abs(e1), axis=1, keepdims=True)
    s2 = np.max(np.abs(e2), axis=1, keepdims=True)
    scaled_cross = cross_rows(e1 / s1, e2 / s2)
    unit = unit_rows(scaled_cross)
    if method == "average":
        weights = None
    elif method == "area":
        # raw cross = s1 s2 scaled_cross = normal * twice the area; dividing
        # by the largest edge scale keeps s1 s2 in range
        big = np.max(np.maximum(s1, s2)) if len(e1) else 1.0
        area_cross = scaled_cross * ((s1 / big) * (s2 / big))
        weights = np.repeat(area_cross[:, None, :], 3, axis=1)
    else:
        p = np.asarray(vertices, dtype=np.float64)[np.asarray(faces, dtype=np.int64)[face_index]]
        angles = _corner_angles(p)
        weights = unit[:, None, :] * angles[:, :, None]
    return face_index, unit, weights


MAX_CREASE_PAIRS = 50_000_000  # corner pairs compared at shared vertices (sum of degree squared)


def crease_normals(vertices: np.ndarray, faces: np.ndarray, method: str, crease_deg: float):
    """Normals split at creases: (vertices (V', 3), faces (F, 3), normals (V', 3)), object space.

    A corner's normal sums (by ``method``) only the facets at its vertex
    whose unit normal is within ``crease_deg`` degrees of its own facet's, so
    an edge sharper than the crease angle stays sharp; a vertex whose corners
    get different normals is split into one vertex per normal (new ones after
    the file's, in order of first use). Zero-area facets keep the vertex's
    first corner normal, or none.
    """
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    welded = weld(vertices)
    face_index, unit, weights = _facet_weights(vertices, faces, method)
    flat = welded[faces[face_index]].reshape(-1)  # welded vertex of each corner of the kept faces
    order = np.argsort(flat, kind="stable")
    sv = flat[order]
    count = np.bincount(sv)[sv]
    start = np.searchsorted(sv, sv, side="left")
    if int(count.sum()) > MAX_CREASE_PAIRS:
        from polyshade.errors import InputError

        raise InputError(f"crease_angle: {int(count.sum()):,d} corner pairs to compare (a vertex shared by "
                         f"{int(count.max()):,d} faces); at most {MAX_CREASE_PAIRS:,d}")
    rep = np.repeat(np.arange(len(sv)), count)
    offset = np.arange(len(rep)) - np.repeat(np.cumsum(count) - count, count)
    ci, cj = order[rep], order[start[rep] + offset]  # every pair of corners at one vertex
    close = np.einsum("kc,kc->k", unit[ci // 3], unit[cj // 3]) >= np.cos(np.radians(crease_deg)) - 1e-12
    w = np.repeat(unit, 3, axis=0) if weights is None else weights.reshape(-1, 3)
    summed = np.stack([np.bincount(ci[close], weights=w[cj[close], c], minlength=len(flat)) for c in range(3)],
                      axis=1)
    corner_n = unit_rows(summed)
    empty = ~np.any(corner_n != 0.0, axis=1)
    corner_n[empty] = unit[np.nonzero(empty)[0] // 3]  # a sum that cancels: the corner's own facet
    # every corner of every face: the kept ones as computed, a zero-area face's from its vertex's first corner
    all_n = np.zeros((len(faces) * 3, 3))
    rows = (face_index[:, None] * 3 + np.arange(3)).reshape(-1)
    all_n[rows] = corner_n
    dead = np.setdiff1d(np.arange(len(faces)), face_index)
    if len(dead):
        first = np.full(int(welded.max()) + 1, -1, np.int64)
        first[flat[::-1]] = rows[::-1]  # the lowest corner row of each welded vertex
        for k in range(3):
            src = first[welded[faces[dead, k]]]
            all_n[dead * 3 + k] = np.where((src >= 0)[:, None], all_n[np.maximum(src, 0)], 0.0)
    # one vertex per (file vertex, normal) pair
    key = np.concatenate([faces.reshape(-1, 1).astype(np.float64), all_n], axis=1)
    uniq, first_use, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    # number the vertices in order of first use, the file's own index order kept where unsplit
    rank = np.argsort(np.lexsort((first_use, uniq[:, 0])), kind="stable")
    new_faces = rank[inverse].reshape(-1, 3)
    out_vertices = np.empty((len(uniq), 3))
    out_normals = np.empty((len(uniq), 3))
    out_vertices[rank] = vertices[uniq[:, 0].astype(np.int64)]
    out_normals[rank] = uniq[:, 1:]
    return out_vertices, new_faces, out_normals


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume enclosed by the faces (positive: counter-clockwise seen from outside)."""
    p = np.asarray(vertices, dtype=np.float64)[np.asarray(faces, dtype=np.int64)]
    c = p.reshape(-1, 3).mean(axis=0) if len(p) else np.zeros(3)  # about the centre: less cancellation
    p = p - c
    return float(np.einsum("fc,fc->f", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def is_closed(faces: np.ndarray) -> bool:
    """Every edge used exactly twice, once in each direction (a closed, consistently wound surface).

    Each directed edge (a, b) is the integer a n + b (n the vertex count: below 2^62): no directed
    edge twice, and the sorted edges equal the sorted reversed ones. Sorting integers, not rows
    (np.unique(axis=0) compares rows bytewise), takes 0.7 s for 1.3M faces where rows took 7.
    """
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if not len(f):
        return False
    a, b = f.reshape(-1), f[:, [1, 2, 0]].reshape(-1)
    n = int(f.max()) + 1
    fwd, back = np.sort(a * n + b), np.sort(b * n + a)
    return bool(np.all(fwd[1:] != fwd[:-1]) and np.array_equal(fwd, back))


def weld(vertices: np.ndarray) -> np.ndarray:
    """(V,) int64: one label per distinct position (-0.0 and +0.0 the same), 0 .. distinct - 1.

    The rows sorted by x, then y, then z (np.lexsort on the columns) and numbered at each change:
    the grouping of np.unique(vertices, axis=0, return_inverse=True), which sorts the rows as
    bytes and took 1.2 s for 655k vertices where this takes 0.2.
    """
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3) + 0.0
    if not len(v):
        return np.zeros(0, np.int64)
    order = np.lexsort((v[:, 2], v[:, 1], v[:, 0]))
    s = v[order]
    new = np.ones(len(s), bool)
    new[1:] = np.any(s[1:] != s[:-1], axis=1)
    labels = np.empty(len(s), np.int64)
    labels[order] = np.cumsum(new) - 1
    return labels


def vertex_normals(vertices: np.ndarray, faces: np.ndarray, method: str = "average") -> np.ndarray:
    """Unit object-space vertex normals (V, 3) float64; a zero row = no normal.

    vertices: (V, 3) object-space positions; faces: (F, 3) vertex indices,
    counter-clockwise seen from outside. method: "average" (unit facet
    normals summed), "area" (weighted by facet area) or "angle" (weighted by
    the facet's angle at the vertex). Where the weighted sum is zero the
    vertex takes the unit normal of its lowest-index non-zero-area facet; a
    vertex with only zero-area facets (or none) gets a zero row.
    """
    if method not in METHODS:
        raise ValueError(f"unknown normal method {method!r}; expected one of {METHODS}")
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    n_vertices = len(vertices)
    if n_vertices == 0:
        return np.zeros((0, 3))

    welded = weld(vertices)
    n_welded = int(welded.max()) + 1

    face_index, unit, weights = _facet_weights(vertices, faces, method)
    corners = welded[faces[face_index]]  # (G, 3) welded vertex of each corner

    flat = corners.reshape(-1)
    # each corner's weight, component by component ("average": its face's unit normal, repeated
    # here a component at a time rather than held for every corner at once)
    w = None if weights is None else weights.reshape(-1, 3)
    summed = np.stack([np.bincount(flat, weights=np.repeat(unit[:, c], 3) if w is None else w[:, c],
                                   minlength=n_welded) for c in range(3)], axis=1)
    normals = unit_rows(summed)

    # fallback for a zero sum: the lowest-index non-degenerate facet
    first = np.full(n_welded, len(faces), dtype=np.int64)
    np.minimum.at(first, flat, np.repeat(face_index, 3))
    has_facet = first < len(faces)
    cancelled = has_facet & ~np.any(normals != 0.0, axis=1)
    if np.any(cancelled):
        unit_by_face = np.zeros((len(faces), 3))
        unit_by_face[face_index] = unit
        normals[cancelled] = unit_by_face[first[cancelled]]
    return normals[welded]

"""Chunks: a scene too large for one set of buffers, split into runs of faces.

No buffer a pass binds may pass the device's maxStorageBufferRange (128 MiB
on lavapipe): 16 bytes of face indices a triangle alone pass it at 8.4
million triangles. Such a scene is drawn in chunks: consecutive runs of its
faces, each with its own vertices (only those its faces use, renumbered)
and its own per-face and per-vertex buffers, every chunk rasterized into
one shared visibility buffer. Visibility keys hold scene-wide face numbers
(a chunk's first face is added to its own), so depth ties still go to the
lower face and every chunk's shade pass colours exactly its own pixels.

Every chunk, a whole scene in one chunk too, numbers its vertices in the
order its faces first use them. The facet and shade passes read a face's
three vertices by index; a mesh whose vertex order wanders (a subdivided
icosphere's new vertices come a level at a time) makes those reads miss
the caches, and in first-use order consecutive faces read nearby rows.
Each vertex's values are computed on their own, so the order changes no
result, only where the rows sit.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from polyshade.scene.prepared import Prepared
from polyshade.shading.modes import MODES


def grown(needed: int) -> int:
    """The room a chunk's list that the GPU fills (pieces, fan table, clip list, tile lists, span jobs)
    gets after a frame that needed ``needed`` entries: a quarter more and 16."""
    return int(needed * 1.25) + 16


def bytes_per_face(p: Prepared) -> int:
    """The largest per-face buffer's bytes per face (faces, tri_shade, facet_colors, tri_flags, small_tris)."""
    real = 8 if p.precision == "fp64" else 4
    # the tiled rasterizer's small-triangle list: 64 bytes a face (glsl/tiles/tiles.glsl SmallTri)
    tiled = 64 if p.rasterizer == "tiled" else 0
    return max(16, 12 * real if MODES[p.mode].weights else 4 * real, tiled)


def bytes_per_vertex(p: Prepared) -> int:
    """The largest per-vertex buffer's bytes per vertex (positions and clip: 32; Gouraud colours)."""
    real = 8 if p.precision == "fp64" else 4
    sides = 2 if p.n_objects and bool(np.any(p.two_sided)) else 1
    return max(32, 4 * real * sides if MODES[p.mode].light_at == "vertex" else 0)


def _used_vertices(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    used = np.zeros(n_vertices, bool)
    used[faces.ravel()] = True
    return used


def face_ranges(p: Prepared, limit: int, max_faces: int | None = None) -> list[tuple[int, int]]:
    """Face ranges ``[(first, end), ...]`` whose buffers each stay within ``limit`` bytes.

    ``max_faces`` caps a chunk's faces below what the limit allows (tests
    split small scenes with it). A scene that fits is one range.
    """
    nf, nv = len(p.faces), len(p.positions)
    per_face, per_vertex = bytes_per_face(p), bytes_per_vertex(p)
    step = max(1, limit // per_face)
    if max_faces:
        step = max(1, min(step, int(max_faces)))
    if nf <= step and nv * per_vertex <= limit:
        return [(0, nf)]
    ranges, a = [], 0
    while a < nf:
        b = min(nf, a + step)
        # a run's vertices: at most three per face, usually about half a face each
        while b - a > 1 and int(_used_vertices(p.faces[a:b], nv).sum()) * per_vertex > limit:
            b = a + (b - a) // 2
        ranges.append((a, b))
        a = b
    return ranges


def first_use_order(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """The vertices ``faces`` use, in the order the faces (row by row, corner by corner) first name them."""
    flat = faces.ravel()
    first = np.full(n_vertices, flat.size, np.int64)
    np.minimum.at(first, flat, np.arange(flat.size, dtype=np.int64))
    order = np.argsort(first, kind="stable")
    return order[: int(np.count_nonzero(first < flat.size))]


def chunk_prepared(p: Prepared, first: int, end: int) -> Prepared:
    """The faces ``first:end`` of ``p`` with only the vertices they use, renumbered in first-use order
    (``p`` itself where that is already its own order)."""
    faces = p.faces[first:end]
    order = first_use_order(faces, len(p.positions))
    if first == 0 and end == len(p.faces) and len(order) == len(p.positions) \
            and bool(np.all(order == np.arange(len(order)))):
        return p
    renumber = np.empty(len(p.positions), np.int64)
    renumber[order] = np.arange(len(order), dtype=np.int64)
    return dataclasses.replace(
        p,
        positions=p.positions[order],
        normals=p.normals[order],
        vertex_object=p.vertex_object[order],
        faces=renumber[faces],
        face_ids=p.face_ids[first:end],
        face_object=p.face_object[first:end],
    )


def split(p: Prepared, limit: int, max_faces: int | None = None) -> list[tuple[int, Prepared]]:
    """``[(first face, chunk), ...]``: ``p`` in chunks whose buffers stay within ``limit`` bytes."""
    return [(first, chunk_prepared(p, first, end)) for first, end in face_ranges(p, limit, max_faces)]

"""Chunks: a scene too large for one set of buffers, split into runs of faces.

No buffer a pass binds may pass the device's maxStorageBufferRange (128 MiB
on lavapipe): 16 bytes of face indices a triangle alone pass it at 8.4
million triangles. Such a scene is drawn in chunks: consecutive runs of its
faces, each with its own vertices (only those its faces use, renumbered)
and its own per-face and per-vertex buffers, every chunk rasterized into
one shared visibility buffer. Visibility keys hold scene-wide face numbers
(a chunk's first face is added to its own), so depth ties still go to the
lower face and every chunk's shade pass colours exactly its own pixels.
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


def chunk_prepared(p: Prepared, first: int, end: int) -> Prepared:
    """The faces ``first:end`` of ``p`` with only the vertices they use, renumbered in order."""
    if first == 0 and end == len(p.faces):
        return p
    faces = p.faces[first:end]
    used = _used_vertices(faces, len(p.positions))
    renumber = np.cumsum(used) - 1
    return dataclasses.replace(
        p,
        positions=p.positions[used],
        normals=p.normals[used],
        vertex_object=p.vertex_object[used],
        faces=renumber[faces],
        face_ids=p.face_ids[first:end],
        face_object=p.face_object[first:end],
    )


def split(p: Prepared, limit: int, max_faces: int | None = None) -> list[tuple[int, Prepared]]:
    """``[(first face, chunk), ...]``: ``p`` in chunks whose buffers stay within ``limit`` bytes."""
    return [(first, chunk_prepared(p, first, end)) for first, end in face_ranges(p, limit, max_faces)]

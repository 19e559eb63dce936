"""The tile-binned rasterizer (``rasterizer = "tiled"``): visibility written once a pixel.

In place of the atomic rasterizer's per-pixel 64-bit ``atomicMin`` (the
facet pass drawing small triangles, raster_large the large ones), the facet
pass hands every triangle it would draw to a list, and these passes, per
band and per chunk of faces, make the same visibility keys bit for bit:

    tiles/setup       the bin passes' indirect dispatch over the small-triangle list
    tiles/bin_small   count: one entry per 8 x 8 tile a small triangle (box under 16 px) may cover
    tiles/bin_large   count: the same for each (large piece, 8 x 8 block) pair of the piece list
    tiles/scan        prefix sums: each tile's first entry; the raster dispatch (tiles x segments)
    tiles/bin_*       fill: the entries written at each tile's cursor
    tiles/raster      one 8 x 8 workgroup a tile: subgroup lanes load one triangle each, the
                      subgroup walks them with subgroupShuffle, every lane keeps its pixel's
                      nearest key in a register and stores it once

Every loop is bounded far below lavapipe's 65,535 iterations an invocation:
a tile's list is walked in segments of at most ``SEGMENT`` entries, one
workgroup each (only a tile with several segments needs an atomicMin, one a
pixel and segment). The lists grow like the piece list: a frame that runs
out of room sets a flag, the host grows the list and renders again.

docs/rasterization.md ("Tile-binned rasterizer") describes the passes and
their measured speed; ComputeScene (polyshade.render.compute) calls the
functions below where the rasterizer is "tiled".
"""

from __future__ import annotations

import numpy as np

from polyshade.gpu import layouts as L
from polyshade.gpu.memory import INDIRECT, STORAGE
from polyshade.render.chunks import grown

SEGMENT = 32768  # glsl/tiles/tiles.glsl: list entries one raster workgroup walks at most

# pass name: (shader relative to glsl/, the resources it binds)
PASSES = {
    "tiles_setup": ("tiles/setup.comp", ["tile_counters"]),
    "bin_small": ("tiles/bin_small.comp", ["frame", "small_tris", "tiles", "tile_entries", "tile_counters"]),
    "bin_large": ("tiles/bin_large.comp", ["frame", "pieces", "counters", "tiles", "tile_entries", "tile_counters"]),
    "tiles_scan": ("tiles/scan.comp", ["tiles", "tile_counters", "busy_tiles"]),
    "tiles_raster": ("tiles/raster.comp", ["frame", "visibility", "pieces", "small_tris", "tiles", "tile_entries",
                                           "tile_counters", "busy_tiles"]),
}
FACET_BINDS = ["small_tris", "tile_counters"]  # what the facet and clip passes bind besides their own


def tile_grid(width: int, rows: int) -> tuple[int, int]:
    """Tiles per row and tile rows of a band ``width`` x ``rows`` pixels."""
    return -(-width // L.TILE), -(-rows // L.TILE)


def small_capacity(n_faces: int, limit: int) -> int:
    """Small triangles to make room for at first (one per face; clipping can make more: the list grows)."""
    return max(256, min(n_faces + 16, limit // L.SMALL_TRI.itemsize))


def entry_capacity(n_faces: int, tiles: int, limit: int) -> int:
    """(triangle, tile) entries to make room for at first; the list grows on overflow."""
    return max(1024, min(2 * n_faces + 2 * tiles, limit // 4))


def buffer_sizes(n_faces: int, width: int, band_rows: int, limit: int) -> dict:
    """Bytes of the buffers one chunk of ``n_faces`` faces owns for the tiled rasterizer."""
    tx, ty = tile_grid(width, band_rows)
    return {"small_tris": L.SMALL_TRI.itemsize * small_capacity(n_faces, limit), "tiles": 32 * tx * ty, "busy_tiles": 4 * tx * ty,
            "tile_entries": 4 * entry_capacity(n_faces, tx * ty, limit), "tile_counters": L.TILE_COUNTERS.itemsize}


def make_buffers(cs, ch) -> None:
    """A chunk's tile buffers, at their first capacities."""
    limit = cs.ctx.info.max_storage_buffer_range
    tx, ty = tile_grid(cs.prep.width, cs.band_rows)
    ch.small_capacity = small_capacity(ch.n_faces, limit)
    ch.entry_capacity = entry_capacity(ch.n_faces, tx * ty, limit)
    b = ch.buffers
    b["tiles"] = cs._buffer(32 * tx * ty, name=ch.name("tiles"))
    b["busy_tiles"] = cs._buffer(4 * tx * ty, name=ch.name("busy_tiles"))
    b["tile_counters"] = cs._buffer(L.TILE_COUNTERS.itemsize, (STORAGE, INDIRECT), name=ch.name("tile_counters"))
    ch.tile_counters = b["tile_counters"].array(L.TILE_COUNTERS, 1)
    _sized(cs, ch)


def _sized(cs, ch) -> None:
    cs._replace(ch, "small_tris", ch.small_capacity * L.SMALL_TRI.itemsize)
    cs._replace(ch, "tile_entries", ch.entry_capacity * 4)
    # the capacities lie past the words cleared every frame: written once here
    ch.tile_counters["small_capacity"] = ch.small_capacity
    ch.tile_counters["entry_capacity"] = ch.entry_capacity


def grow(cs, ch) -> bool:
    """After a submit: grow the chunk's lists that overflowed; True if any did."""
    c = ch.tile_counters[0]
    overflow = int(c["overflow"])
    if not overflow:
        return False
    limit = cs.ctx.info.max_storage_buffer_range
    if overflow & 1:
        ch.small_capacity = min(max(ch.small_capacity, grown(int(c["small_count"]))),
                                limit // L.SMALL_TRI.itemsize)
    if overflow & 2:
        ch.entry_capacity = min(max(ch.entry_capacity, grown(int(c["entries"]))), limit // 4)
    _sized(cs, ch)
    return True


def push(cs, ch, y0: int, rows: int, fill: int = 0) -> bytes:
    tx, ty = tile_grid(cs.prep.width, rows)
    return np.array([(y0, rows, ch.piece_capacity, tx, ty, fill)], L.TILE_PUSH).tobytes()


def record_clear(cs, rec) -> None:
    """Zero every chunk's tile counts and cursors and its per-frame counters (before the facet pass)."""
    for ch in cs.chunk_list:
        rec.fill(ch.buffers["tiles"], 0)
        rec.fill(ch.buffers["tile_counters"], 0, L.TILE_COUNTERS_CLEARED)


def record(cs, rec, y0: int, rows: int) -> None:
    """The tile passes of one band, after the facet (and clip) passes and their setup."""
    P = cs.passes
    chunks = list(enumerate(cs.chunk_list))
    count = [push(cs, ch, y0, rows, 0) for ch in cs.chunk_list]
    fill = [push(cs, ch, y0, rows, 1) for ch in cs.chunk_list]
    for i, ch in chunks:
        rec.dispatch(P["tiles_setup"], (1, 1, 1), set_index=i)
    rec.barrier()
    for pushes in (count, fill):
        for i, ch in chunks:
            rec.dispatch_indirect(P["bin_small"], ch.buffers["tile_counters"], L.TILE_SMALL_DISPATCH_OFFSET,
                                  pushes[i], set_index=i)
            rec.dispatch_indirect(P["bin_large"], ch.buffers["counters"], L.COUNTERS_DISPATCH_OFFSET, pushes[i],
                                  set_index=i)
        rec.barrier()
        if pushes is count:
            for i, ch in chunks:
                rec.dispatch(P["tiles_scan"], (1, 1, 1), count[i], set_index=i)
            rec.barrier()
    # chunk after chunk: each keeps the nearer of its key and the one already there
    for i, ch in chunks:
        rec.dispatch_indirect(P["tiles_raster"], ch.buffers["tile_counters"], L.TILE_RASTER_DISPATCH_OFFSET,
                              count[i], set_index=i)
        rec.barrier()

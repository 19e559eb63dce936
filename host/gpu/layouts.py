"""Byte layouts of every GPU struct: the numpy mirror of glsl/include/layouts.glsl.

One source of truth per struct: the GLSL include defines it for the shaders,
this module for the host, and tests/test_layouts.py checks that the two
agree offset by offset.
"""

from __future__ import annotations

import numpy as np

# std140 uniform block FrameData (dmat4 is stored column by column)
FRAME = np.dtype(
    {
        "names": ["clip_from_eye_columns", "view_vector", "ambient", "background", "size", "lights"],
        "formats": [("<f8", (4, 4)), ("<f8", 4), ("<f8", 4), ("<f8", 4), ("<i4", 4), ("<i4", 4)],
        "offsets": [0, 128, 160, 192, 224, 240],
        "itemsize": 256,  # std140 rounds a struct with dvec4 members up to 32 bytes
    }
)

# std430 struct Piece: a triangle waiting for the tiled raster pass
PIECE = np.dtype(
    {
        "names": ["z", "a", "b", "info"],
        "formats": [("<f8", 4), ("<i4", 4), ("<i4", 4), ("<u4", 4)],
        "offsets": [0, 32, 48, 64],
        "itemsize": 96,  # array stride: 80 bytes rounded up to the dvec4 alignment
    }
)

# std430 struct Counters
COUNTERS = np.dtype(
    {
        "names": ["pieces_pairs", "fan_count", "overflow", "dispatch", "clip_count", "draw_count", "pad1", "pad2",
                  "clip_dispatch", "draw_dispatch", "count_dispatch", "payload_dispatch"],
        "formats": ["<u8", "<u4", "<u4", ("<u4", 4), "<u4", "<u4", "<u4", "<u4", ("<u4", 4), ("<u4", 4),
                    ("<u4", 4), ("<u4", 4)],
        "offsets": [0, 8, 12, 16, 32, 36, 40, 44, 48, 64, 80, 96],
        "itemsize": 112,
    }
)
COUNTERS_DISPATCH_OFFSET = 16
COUNTERS_CLIP_DISPATCH_OFFSET = 48
COUNTERS_DRAW_DISPATCH_OFFSET = 64
COUNTERS_COUNT_DISPATCH_OFFSET = 80  # the exclusive-blocks count pass (glsl/passes/setup.comp)
COUNTERS_PAYLOAD_DISPATCH_OFFSET = 96

# push constants of facet, raster_large and the shade passes
PUSH = np.dtype([("band_y0", "<i4"), ("band_rows", "<i4"), ("piece_capacity", "<u4"), ("fan_capacity", "<u4"),
                 ("clip_capacity", "<u4")])

PAIR_BITS = 40  # Counters.pieces_pairs = (pieces << 40) | pairs
PIECE_TILE = 8

# --- the tile-binned rasterizer (glsl/tiles/tiles.glsl, polyshade.render.tiles)
# std430 struct SmallTri: a triangle under 16 px a side, waiting to be binned
SMALL_TRI = np.dtype(
    {
        "names": ["ab", "c", "z"],
        "formats": [("<i4", 4), ("<i4", 4), ("<f8", 4)],
        "offsets": [0, 16, 32],
        "itemsize": 64,
    }
)
# std430 struct TileCounters; the first TILE_COUNTERS_CLEARED bytes are zeroed every frame
TILE_COUNTERS = np.dtype(
    {
        "names": ["small_count", "entries", "segments", "overflow", "small_dispatch", "raster_dispatch",
                  "small_capacity", "entry_capacity", "busy_tiles", "pad0"],
        "formats": ["<u4", "<u4", "<u4", "<u4", ("<u4", 4), ("<u4", 4), "<u4", "<u4", "<u4", "<u4"],
        "offsets": [0, 4, 8, 12, 16, 32, 48, 52, 56, 60],
        "itemsize": 64,
    }
)
TILE_COUNTERS_CLEARED = 48
TILE_SMALL_DISPATCH_OFFSET = 16
TILE_RASTER_DISPATCH_OFFSET = 32
# push constants of glsl/tiles/*.comp
TILE_PUSH = np.dtype([("band_y0", "<i4"), ("band_rows", "<i4"), ("piece_capacity", "<u4"), ("tiles_x", "<u4"),
                      ("tiles_y", "<u4"), ("fill", "<u4")])
TILE = 8  # pixels on a tile's side (= PIECE_TILE)

# descriptor bindings, shared by every shader
BINDINGS = {
    "frame": 0,
    "faces": 1,
    "positions": 2,
    "clip": 3,
    "shade_positions": 4,
    "normals": 5,
    "colors": 6,
    "materials": 7,
    "lights": 8,
    "tri_shade": 9,
    "tri_flags": 10,
    "fan_shade": 11,
    "facet_colors": 12,
    "visibility": 13,
    "pieces": 14,
    "counters": 15,
    "color_out": 16,
    "clip_list": 17,
    "quantize": 18,
    # the per-triangle shade payload (glsl/passes/payload.comp)
    "tri_points": 19,
    "tri_normals": 24,
    "tri_colors": 27,
    "draw_list": 28,  # the triangles the facet pass found to draw, for its draw variant
    # the tile-binned rasterizer (20 and 21 are the scanline path's)
    "small_tris": 22,
    "tiles": 23,
    "tile_entries": 25,
    "tile_counters": 26,
    "busy_tiles": 29,
    # interpolants = "planes": the payload's plane equations (glsl/shade/planes.glsl), three rows a
    # triangle in each tri_planes buffer and three a fan-table slot in each fan_planes buffer
    "tri_planes0": 30,
    "tri_planes1": 31,
    "tri_planes2": 32,
    "fan_planes0": 33,
    "fan_planes1": 34,
    # large pieces that may cover each 8x8 block (glsl/passes/raster_large.comp, EXCLUSIVE_BLOCKS)
    "block_counts": 35,
    # the visibility buffer again, as a uniform texel view: raster_large's exclusive blocks read it
    # there (VIS_TEXEL_READ) and write it through "visibility"
    "visibility_texels": 44,
    # each vertex's snapped screen position and outcode, for the facet pass's culling
    # (glsl/include/vertex_codes.glsl)
    "snapped_vertices": 36,
    # the shade pass's tiles that show a triangle and those of background only, with their
    # dispatches (glsl/shade/occupancy.comp, glsl/shade/shade_tiles.glsl)
    "shade_tiles": 45,
}
# its header: two uvec4 dispatches and four uints, before the list
SHADE_TILES_HEADER = 48
SHADE_TILES_BACKGROUND_OFFSET = 16


def material_rows(p, dtype) -> np.ndarray:
    """(max(O, 1), 3, 4) per object: (Cd, ka), (Cs, kd), (ks, shininess, two_sided, 0).

    glsl/shade/lights.glsl reads these rows (binding ``materials``).
    """
    mats = np.zeros((max(p.n_objects, 1), 3, 4), dtype)
    mats[: p.n_objects, 0, :3] = p.color
    mats[: p.n_objects, 0, 3] = p.ka
    mats[: p.n_objects, 1, :3] = p.specular_color
    mats[: p.n_objects, 1, 3] = p.kd
    mats[: p.n_objects, 2, 0] = p.ks
    mats[: p.n_objects, 2, 1] = p.shininess
    mats[: p.n_objects, 2, 2] = p.two_sided
    return mats


def light_rows(p, dtype) -> np.ndarray:
    """(max(Ld + Lp, 1), 3, 4): directional (to_light, 0), (I, 0), unused, then point
    (position - eye, 0), (I, 0), (c, l, q, 0); positions are eye-relative like the vertices'."""
    n_dir, n_point = len(p.dir_to_light), len(p.point_position)
    lights = np.zeros((max(n_dir + n_point, 1), 3, 4), dtype)
    lights[:n_dir, 0, :3] = p.dir_to_light
    lights[:n_dir, 1, :3] = p.dir_intensity
    lights[n_dir : n_dir + n_point, 0, :3] = p.point_position - p.eye
    lights[n_dir : n_dir + n_point, 1, :3] = p.point_intensity
    lights[n_dir : n_dir + n_point, 2, :3] = p.point_attenuation
    return lights


# --- the scanline path (polyshade.render.scanline)
# glsl/scanline/scanline.glsl, std430
SCAN_COUNTERS = np.dtype(
    {
        "names": ["jobs_pairs", "overflow", "dispatch"],
        "formats": ["<u8", "<u4", ("<u4", 4)],
        "offsets": [0, 8, 16],
        "itemsize": 32,
    }
)
SCAN_DISPATCH_OFFSET = 16
JOB_PAIR_BITS = 40
SCAN_PUSH = np.dtype([("band_y0", "<i4"), ("band_rows", "<i4"), ("job_capacity", "<u4"), ("lane_budget", "<u4"),
                 ("pixel_cost", "<u4"), ("small_work", "<u4"), ("group", "<u4"), ("pad", "<u4")])
SPAN_JOB = np.dtype([("key", "<u4"), ("first_pair", "<u4"), ("line0", "<i4"), ("shape", "<u4"),
                     ("x0", "<i4"), ("seg_len", "<u4"), ("segs", "<u4"), ("blocks", "<u4")])

SCAN_BINDINGS = dict(BINDINGS, jobs=20, scan_counters=21)  # glsl/scanline/spans.comp and jobs.comp


# --- the graphics backend (polyshade.render.graphics)
# std430 push block Push of glsl/graphics/interface.glsl
GRAPHICS_PUSH = np.dtype(
    {
        "names": ["clip_from_eye_columns", "view_vector", "ambient", "lights"],
        "formats": [("<f4", (4, 4)), ("<f4", 4), ("<f4", 4), ("<i4", 4)],
        "offsets": [0, 64, 80, 96],
        "itemsize": 112,
    }
)

# descriptor bindings of glsl/graphics/interface.glsl and shade/lights.glsl
GRAPHICS_BINDINGS = {"faces": 1, "positions": 2, "normals": 5, "materials": 7, "lights": 8}

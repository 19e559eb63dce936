"""Exclusive blocks change no bit: colour and visibility as with an atomicMin at every pixel.

raster_large.comp writes an 8x8 block that only one large piece can cover
with a plain store (after a count pass), and skips blocks of a piece's box
that hold none of its pixel centres (glsl/passes/raster_large.comp,
docs/rasterization.md "Exclusive blocks"). Each scene here is rendered by
the session renderer (exclusive blocks on, the default) and by one compiled
with ``POLYSHADE_EXCLUSIVE_BLOCKS=0`` (every covered pixel an atomicMin, the
path before), and the two must agree bit for bit in colour and in every
visibility key; each test also checks from the block counts that the scene
did take the plain-store path (or, for small pieces, did not count). The
scenes: the full-screen pair (its shared diagonal), overlapping large
triangles with exact depth ties (the lower index must win), blocks cut by
the image border at sizes no multiple of 8, bands, chunks of faces, large
and small triangles mixed, triangles through the near plane and past the
guard band, and the teapot and Spot scaled so their triangles are large;
one against the float64 reference key as well.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from polyshade.gpu import layouts as L
from polyshade.gpu.context import DeviceInfo
from polyshade.render.renderer import Renderer
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import reference
from switched import switched
from objfiles import pixel_camera, write_obj

MESHES = Path(__file__).resolve().parent / "meshes"
MAT = Material(color=(0.8, 0.3, 0.2), ka=0.2, kd=0.7, ks=0.4, shininess=16.0)
EMPTY = np.uint64(0xFFFFFFFFFFFFFFFF)
LIGHTS = [Light(type="directional", direction=(-0.3, -0.2, -1.0)), Light(type="point", position=(1.0, 2.0, 3.0))]


atomic = switched("atomic", {"POLYSHADE_EXCLUSIVE_BLOCKS": 0}, "Every covered pixel an atomicMin: the baseline.")
counting = switched("counting", {"COUNT_MIN_BLOCKS": 0},
                    "Counts blocks whatever the pieces' size (by default only where they average 64 blocks or more).")


def render_keys(renderer, scene, **kw):
    """Colour, (H, W) uint64 visibility keys of every band, the block counts of the last band, pieces drawn."""
    f = renderer.render(scene, **kw)  # makes and warms the backend, grows its lists
    upload = {k: v for k, v in kw.items() if k != "mode"}
    backend = renderer.upload(scene, mode=kw.get("mode"), **upload)
    keys = np.concatenate([backend.run_band(b)[2] for b in range(len(backend.bands))])
    counts = backend.shared.get("block_counts")
    counts = counts.array(np.uint32, counts.size // 4).copy() if counts is not None else None
    pieces = sum(int(ch.buffers["counters"].array(L.COUNTERS, 1)[0]["pieces_pairs"]) >> L.PAIR_BITS
                 for ch in backend.chunk_list)
    return f.color, keys, counts, pieces, backend


def assert_same(renderer, atomic, scene, min_covered, exclusive=True, modes=("flat", "gouraud", "phong"), **kw):
    for mode in modes:
        color, keys, counts, pieces, backend = render_keys(renderer, scene, mode=mode, **kw)
        old_color, old_keys, _, _, _ = render_keys(atomic, scene, mode=mode, **kw)
        covered = int((keys != EMPTY).sum())
        assert covered >= min_covered, f"only {covered} pixels covered: the scene tests little"
        assert pieces > 0, "no large piece: raster_large had nothing to do"
        diff = np.argwhere(keys != old_keys)
        assert len(diff) == 0, (f"{mode}: {len(diff)} keys differ; first at (row, col) {tuple(diff[0])}: "
                                f"{int(keys[tuple(diff[0])]):#x} against {int(old_keys[tuple(diff[0])]):#x}")
        assert np.array_equal(color.view(np.uint32), old_color.view(np.uint32)), (
            f"{mode}: {int((color != old_color).any(axis=2).sum())} colours differ")
        if exclusive:  # the plain-store path was taken somewhere
            assert (counts == 1).sum() > 0, "no block had a single large piece"
            assert backend.count_recorded
        else:  # pieces of a few blocks: not counted (all blocks 0), every write an atomicMin; after
            # the first frame the count pass is no longer recorded
            assert counts.max() == 0
            assert not backend.count_recorded
    return keys


def mesh_scene(tmp_path, vertices, faces, width, height, camera=None, name="m.obj", cull="none"):
    return Scene(image=Image(width=width, height=height), camera=camera or pixel_camera(width, height),
                 lights=LIGHTS, objects=[Object(mesh=write_obj(tmp_path / name, vertices, faces), cull=cull,
                                                material=MAT)])


def fullscreen(width, height):
    return Scene(image=Image(width=width, height=height),
                 camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0), lights=LIGHTS,
                 objects=[Object(primitive="plane", params={"size": 4.0}, material=MAT)])


@pytest.mark.parametrize("size", [(256, 256), (203, 157)])
def test_fullscreen_pair(renderer, atomic, size):
    """Two triangles over every pixel: exclusive blocks but along the shared diagonal; 203 x 157 cuts blocks."""
    w, h = size
    keys = assert_same(renderer, atomic, fullscreen(w, h), min_covered=w * h)
    assert (keys != EMPTY).all()


@pytest.mark.parametrize("rows", [13, 61])
def test_fullscreen_pair_in_bands_of_odd_height(counting, atomic, rows):
    """Bands of 13 and 61 rows: every band's blocks counted again, the last ones cut by the band."""
    assert_same(counting, atomic, fullscreen(150, 101), min_covered=150 * 101, modes=("phong",),
                max_band_rows=rows)


def ties_scene(tmp_path):
    """Big triangles stacked at equal depth, some exact copies, and one alone in its corner of the image."""
    rng = np.random.default_rng(7)
    W, H = 181, 133
    tris = []
    for _ in range(10):
        c = rng.uniform([20, 20], [W - 20, H - 20])
        pts = c + rng.normal(0.0, 60.0, (3, 2))
        z = rng.choice([0.0, 1.0])  # two depth levels: exact ties in the overlaps
        tris.append(np.column_stack([pts, np.full(3, z)]))
    tris += [tris[3].copy(), tris[0][::-1].copy()]  # exact copies (one reversed): equal depth everywhere
    # and one that fills its own corner of the image alone, with slopes in depth
    tris.append(np.array([[0.0, H, 2.0], [70.0, H, 3.0], [0.0, H - 70.0, 1.0]]))
    v = np.concatenate(tris)
    return mesh_scene(tmp_path, v, np.arange(len(v)).reshape(-1, 3), W, H), W * H // 3


def mixed_scene(tmp_path):
    """Small triangles in front of, tied with and behind a large one that covers the image."""
    rng = np.random.default_rng(3)
    W, H = 160, 120
    big = np.array([[-10.0, -10.0, 0.0], [400.0, -10.0, 0.0], [-10.0, 400.0, 0.0]])
    c = rng.uniform([5, 5], [W - 5, H - 5], (400, 2))
    small = (c[:, None, :] + rng.uniform(-5, 5, (400, 3, 2)))
    z = rng.choice([-1.0, 0.0, 1.0], (400, 1, 1)) * np.ones((400, 3, 1))  # behind, tied with, in front of
    v = np.concatenate([np.concatenate([small, z], axis=2).reshape(-1, 3), big])
    return mesh_scene(tmp_path, v, np.arange(len(v)).reshape(-1, 3), W, H), W * H


def near_guard_scene(tmp_path):
    """A plane through the near plane (the clip pass's pieces) and a triangle far past the guard band."""
    W, H = 96, 80
    v = np.array([[-3.0, -1.0, 2.9], [3.0, -1.0, 2.9], [0.0, 1.5, -20.0],
                  [-1e7, -1e7, -1.0], [1e7, -1e7, -1.0], [0.0, 1e7, -1.0]])
    cam = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), fov_y=60.0, near=0.1, far=100.0)
    return mesh_scene(tmp_path, v, np.arange(6).reshape(2, 3), W, H, camera=cam), W * H


def close_mesh_scene(mesh, width, height):
    """A real mesh close up: triangles of hundreds of pixels, overlapping where the surface folds."""
    return Scene(image=Image(width=width, height=height), camera=Camera(eye=(0.0, 0.4, 1.3), fov_y=45.0),
                 lights=LIGHTS, objects=[Object(mesh=str(MESHES / mesh), material=MAT, cull="none")])


def test_overlapping_large_triangles_with_depth_ties(renderer, atomic, tmp_path):
    """Big triangles stacked at equal depth, some exact copies: the lower index must win in every shared block."""
    scene, least = ties_scene(tmp_path)
    assert_same(renderer, atomic, scene, min_covered=least)


def test_large_and_small_triangles_mixed(renderer, atomic, tmp_path):
    """Small triangles (drawn by the facet pass before raster_large) in front of and behind a large one."""
    scene, least = mixed_scene(tmp_path)
    assert_same(renderer, atomic, scene, min_covered=least)


def test_chunks_of_faces_count_into_one_array(renderer, atomic, tmp_path):
    """Chunks of 2 faces: every chunk counts (small or large pieces), so no chunk writes a block another shares."""
    W, H = 120, 96
    rng = np.random.default_rng(11)
    tris = [np.array([[-5.0, -5.0, 0.0], [200.0, -5.0, 0.0], [-5.0, 200.0, 0.0]])]  # large, chunk 0
    for _ in range(9):  # small and middling ones in later chunks, at the large one's depth or nearer
        c = rng.uniform([10, 10], [W - 10, H - 10])
        tris.append(np.column_stack([c + rng.normal(0.0, rng.choice([3.0, 12.0]), (3, 2)),
                                     np.full(3, rng.choice([0.0, 1.0]))]))
    v = np.concatenate(tris)
    f = np.arange(len(v)).reshape(-1, 3)
    assert_same(renderer, atomic, mesh_scene(tmp_path, v, f, W, H), min_covered=W * H // 2, modes=("gouraud",),
                max_chunk_faces=2)


def test_near_plane_and_guard_band(renderer, atomic, tmp_path):
    """A plane through the near plane (the clip pass's pieces) and a triangle far past the guard band."""
    scene, least = near_guard_scene(tmp_path)
    assert_same(renderer, atomic, scene, min_covered=least)


@pytest.mark.parametrize("mesh", ["teapot.obj", "spot.obj"])
def test_real_mesh_with_large_triangles(counting, atomic, mesh):
    """A real mesh close up at 640 x 480: triangles of hundreds of pixels, overlapping where the surface folds
    (every block counted: these pieces average under 64 blocks)."""
    assert_same(counting, atomic, close_mesh_scene(mesh, 640, 480), min_covered=50_000, modes=("phong",))


def test_small_pieces_are_not_counted(renderer, atomic, tmp_path):
    """Pieces of a few blocks each (boxes of ~20 px) average under 64 blocks: no count pass, same bits."""
    rng = np.random.default_rng(5)
    W, H = 128, 128
    c = rng.uniform([10, 10], [W - 10, H - 10], (60, 1, 2))
    pts = c + rng.uniform(-12, 12, (60, 3, 2))
    v = np.concatenate([pts, rng.choice([0.0, 1.0], (60, 1, 1)) * np.ones((60, 3, 1))], axis=2).reshape(-1, 3)
    assert_same(renderer, atomic, mesh_scene(tmp_path, v, np.arange(len(v)).reshape(-1, 3), W, H),
                min_covered=1500, exclusive=False, modes=("flat",))


def test_exclusive_blocks_match_the_float64_reference(renderer, tmp_path):
    """Every key of large overlapping triangles with ties held to the float64 reference (face, depth bits, fan)."""
    W, H = 117, 91
    v = np.array([[-4.0, -4.0, 0.0], [300.0, -4.0, 0.5], [-4.0, 300.0, 1.0],   # covers all, sloped depth
                  [10.0, 10.0, 0.5], [110.0, 20.0, 0.5], [40.0, 85.0, 0.5],    # ties the first in places
                  [10.0, 10.0, 0.5], [110.0, 20.0, 0.5], [40.0, 85.0, 0.5]])   # an exact copy: lower index wins
    scene = mesh_scene(tmp_path, v, np.arange(9).reshape(3, 3), W, H)
    prep = prepare(scene)
    _, keys, counts, _, _ = render_keys(renderer, prep)
    assert (counts == 1).sum() > 0
    ref = reference.render(prep)
    assert (keys != EMPTY).all() and (ref.triangle >= 0).all()
    low = (keys & np.uint64(0xFFFFFFFF)).astype(np.int64)
    face = np.asarray(prep.face_ids, np.int64)[low >> 2]
    depth_bits = (keys >> np.uint64(32)).astype(np.uint32)
    assert np.array_equal(face, ref.triangle)
    assert np.array_equal(depth_bits, ref.depth.view(np.uint32))
    assert np.array_equal(low & 3, ref.fan)
    assert (face == 2).sum() == 0  # the copy never wins a tie against its original (face 1)
    assert (face == 1).sum() > 1000


def test_edges_through_the_last_centres_of_a_block(renderer, counting, atomic, tmp_path):
    """A top edge along the centres of row 7 and a left edge along column 7 (both drawn, top-left rule):
    block (0, 0) holds one covered centre, at its far corner, where both edge functions are 0; a block
    skipped as holding none would lose it. A right edge along column 40's centres (not drawn) beside it."""
    W, H = 64, 48
    screen = [(7.5, 7.5), (60.0, 7.5), (7.5, 47.9),      # top and left edges through pixel centres
              (40.5, 20.5), (40.5, 47.5), (20.0, 47.5)]  # right edge x = 40.5 (centres of column 40)
    v = np.array([[x, H - y, 0.5 if k < 3 else 0.0] for k, (x, y) in enumerate(screen)])
    scene = mesh_scene(tmp_path, v, np.arange(6).reshape(2, 3), W, H)
    for r in (renderer, counting):
        keys = assert_same(r, atomic, scene, min_covered=900, modes=("flat",), exclusive=r is counting)
        assert keys[7, 7] != EMPTY and keys[6, 7] == EMPTY and keys[7, 6] == EMPTY


def test_image_of_fewer_blocks_than_counted_records_no_count_pass(renderer, counting, atomic):
    """At 56 x 64 (7 x 8 = 56 blocks of 8 x 8) no piece can average COUNT_MIN_BLOCKS (64) blocks: the scene is
    recorded without the count pass from the start (neither count_large nor the exclusive raster_large made),
    with the same bits; at 64 x 64 (64 blocks) the two full-screen pieces are counted, and with
    COUNT_MIN_BLOCKS=0 the 56 x 64 ones too."""
    small = fullscreen(56, 64)
    keys = assert_same(renderer, atomic, small, min_covered=56 * 64, exclusive=False, modes=("flat",))
    backend = renderer.upload(small, mode="flat")
    assert "count_large" not in backend.passes and "raster_large" not in backend.passes
    assert "raster_atomic" in backend.passes and (keys != EMPTY).all()
    assert_same(renderer, atomic, fullscreen(64, 64), min_covered=64 * 64, modes=("flat",))
    assert "raster_atomic" not in renderer.upload(fullscreen(64, 64), mode="flat").passes
    assert_same(counting, atomic, small, min_covered=56 * 64, modes=("flat",))


def test_no_large_piece_no_count_pass(renderer, atomic):
    """Only small triangles (an icosphere at 96 x 96): no piece, so after the first frame no count pass."""
    scene = Scene(image=Image(width=96, height=96), camera=Camera(eye=(0.0, 0.0, 2.6), fov_y=45.0), lights=LIGHTS,
                  objects=[Object(primitive="icosphere", params={"subdivisions": 3}, material=MAT)])
    color, keys, counts, pieces, backend = render_keys(renderer, scene, mode="flat")
    old_color, old_keys, _, _, _ = render_keys(atomic, scene, mode="flat")
    assert pieces == 0 and (keys != EMPTY).sum() > 2000
    assert not backend.count_recorded and counts.max() == 0
    assert np.array_equal(keys, old_keys) and np.array_equal(color.view(np.uint32), old_color.view(np.uint32))


@pytest.fixture(scope="module")
def storage_reads():
    """raster_large reading the keys, the pieces and the block counts from storage buffers (the path before
    the texel views): POLYSHADE_VIS_TEXEL_READ=0 and POLYSHADE_PIECE_TEXEL_READS=0, and without the row reads
    before the atomics, which go through the keys' texel view (POLYSHADE_ROW_READS=0)."""
    r = Renderer(validation=True, shader_defines={"POLYSHADE_VIS_TEXEL_READ": 0, "POLYSHADE_PIECE_TEXEL_READS": 0,
                                                  "POLYSHADE_ROW_READS": 0})
    yield r
    r.close()


def test_texel_views_are_bound_where_raster_large_reads(renderer, storage_reads):
    """By default raster_large reads the keys (binding 44), the pieces (14) and the block counts (35) as
    uniform texel buffers and writes the keys through the storage buffer (13); the count pass reads the
    pieces as texels and counts into the storage buffer; the switches put every read back on storage."""
    scene = fullscreen(128, 128)
    on = renderer.upload(scene, mode="flat")
    kinds = on.passes["raster_large"].bindings
    assert kinds[44] == "sampled" and kinds[14] == "sampled" and kinds[35] == "sampled"
    assert kinds[13] == "storage"
    count = on.passes["count_large"].bindings
    assert count[14] == "sampled" and count[35] == "storage"
    off = storage_reads.upload(scene, mode="flat")
    kinds = off.passes["raster_large"].bindings
    assert 44 not in kinds and kinds[14] == "storage" and kinds[35] == "storage"


@pytest.mark.parametrize("case", ["fullscreen", "ties", "mixed", "near_guard", "teapot"])
def test_texel_reads_match_storage_reads(renderer, storage_reads, tmp_path, case):
    """The texel views give the bits the storage-buffer reads give, in colour and in every key, on the scenes
    above: the full-screen pair (203 x 157), stacked large triangles with exact depth ties, large and small
    triangles mixed (the small ones' keys read back by the exclusive blocks), clipped pieces, and the teapot
    close up."""
    if case == "fullscreen":
        scene, least = fullscreen(203, 157), 203 * 157
    elif case == "teapot":
        scene, least = close_mesh_scene("teapot.obj", 320, 240), 12_000
    else:
        scene, least = {"ties": ties_scene, "mixed": mixed_scene, "near_guard": near_guard_scene}[case](tmp_path)
    for mode in ("flat", "gouraud", "phong"):
        color, keys, _, pieces, _ = render_keys(renderer, scene, mode=mode)
        old_color, old_keys, _, _, _ = render_keys(storage_reads, scene, mode=mode)
        assert pieces > 0 and int((keys != EMPTY).sum()) >= least
        assert np.array_equal(keys, old_keys), f"{mode}: {int((keys != old_keys).sum())} keys differ"
        assert np.array_equal(color.view(np.uint32), old_color.view(np.uint32)), f"{mode}: colours differ"


@pytest.fixture(scope="module")
def masked():
    """Every covered pixel an atomicMin, walked over the set bits of each block's coverage mask (the host's
    choice on Mesa 22's lavapipe, forced here on every Mesa): POLYSHADE_EXCLUSIVE_BLOCKS=0 and
    POLYSHADE_BLOCK_MASKS=1."""
    r = Renderer(validation=True, shader_defines={"POLYSHADE_EXCLUSIVE_BLOCKS": 0, "POLYSHADE_BLOCK_MASKS": 1})
    yield r
    r.close()


@pytest.fixture(scope="module")
def per_pixel():
    """Every covered pixel an atomicMin, walked pixel by pixel over the block (the loop before the coverage
    masks): POLYSHADE_EXCLUSIVE_BLOCKS=0 and POLYSHADE_BLOCK_MASKS=0."""
    r = Renderer(validation=True, shader_defines={"POLYSHADE_EXCLUSIVE_BLOCKS": 0, "POLYSHADE_BLOCK_MASKS": 0})
    yield r
    r.close()


@pytest.mark.parametrize("case", ["fullscreen", "ties", "mixed", "near_guard", "edges", "teapot"])
def test_block_masks_match_the_per_pixel_loop(masked, per_pixel, tmp_path, case):
    """raster_large's atomic writes walked over the set bits of each block's coverage mask give the bits the
    loop over all 64 pixels gives, in colour and in every key: blocks cut by the image border (203 x 157),
    stacked triangles with exact depth ties and copies, small triangles in front of and behind a large one,
    clipped pieces, edges through the last pixel centres of a block, and the teapot close up (overlapping
    pieces of a few blocks)."""
    if case == "fullscreen":
        scene, least = fullscreen(203, 157), 203 * 157
    elif case == "teapot":
        scene, least = close_mesh_scene("teapot.obj", 320, 240), 12_000
    elif case == "edges":
        W, H = 64, 48
        screen = [(7.5, 7.5), (60.0, 7.5), (7.5, 47.9), (40.5, 20.5), (40.5, 47.5), (20.0, 47.5)]
        v = np.array([[x, H - y, 0.5 if k < 3 else 0.0] for k, (x, y) in enumerate(screen)])
        scene, least = mesh_scene(tmp_path, v, np.arange(6).reshape(2, 3), W, H), 900
    else:
        scene, least = {"ties": ties_scene, "mixed": mixed_scene, "near_guard": near_guard_scene}[case](tmp_path)
    for mode in ("flat", "phong"):
        color, keys, _, pieces, backend = render_keys(masked, scene, mode=mode)
        old_color, old_keys, _, _, old_backend = render_keys(per_pixel, scene, mode=mode)
        assert backend.block_masks and not old_backend.block_masks
        assert pieces > 0 and int((keys != EMPTY).sum()) >= least
        assert np.array_equal(keys, old_keys), f"{mode}: {int((keys != old_keys).sum())} keys differ"
        assert np.array_equal(color.view(np.uint32), old_color.view(np.uint32)), f"{mode}: colours differ"


def test_block_masks_match_the_float64_reference(masked, tmp_path):
    """Every key of large overlapping triangles, all written by raster_large's masked atomic loop, held to
    the float64 reference (face, depth bits, fan): a sloped triangle over the image, one tied with it in
    places, and an exact copy of that one (the lower index wins), at a size that cuts the last blocks."""
    W, H = 117, 91
    v = np.array([[-4.0, -4.0, 0.0], [300.0, -4.0, 0.5], [-4.0, 300.0, 1.0],
                  [10.0, 10.0, 0.5], [110.0, 20.0, 0.5], [40.0, 85.0, 0.5],
                  [10.0, 10.0, 0.5], [110.0, 20.0, 0.5], [40.0, 85.0, 0.5]])
    prep = prepare(mesh_scene(tmp_path, v, np.arange(9).reshape(3, 3), W, H))
    _, keys, _, pieces, backend = render_keys(masked, prep)
    assert pieces == 3 and not backend.exclusive and backend.block_masks
    ref = reference.render(prep)
    assert (keys != EMPTY).all() and (ref.triangle >= 0).all()
    low = (keys & np.uint64(0xFFFFFFFF)).astype(np.int64)
    assert np.array_equal(np.asarray(prep.face_ids, np.int64)[low >> 2], ref.triangle)
    assert np.array_equal((keys >> np.uint64(32)).astype(np.uint32), ref.depth.view(np.uint32))
    assert np.array_equal(low & 3, ref.fan)


@pytest.mark.parametrize("driver, major", [("llvmpipe: Mesa 22.3.6 (LLVM 15.0.6)", 22),
                                           ("llvmpipe: Mesa 25.0.7-2+deb13u1 (LLVM 19.1.7)", 25),
                                           ("NVIDIA: 550.54.14", 0), ("", 0)])
def test_mesa_major_from_the_driver_string(driver, major):
    """The host picks the coverage masks by the Mesa release (on Mesa 22's lavapipe only): the major number
    read from the driver's name and info, 0 for a driver that is not Mesa's."""
    info = DeviceInfo(0, "llvmpipe", "cpu", "1.3.0", 0, True, True, True, 1 << 27, (65535, 65535, 65535), 1.0,
                      driver=driver)
    assert info.mesa_major == major

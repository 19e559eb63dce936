"""The rasterizers' row reads change no bit.

With ``ROW_READS`` (the host's choice on Mesa 22's lavapipe), raster_large
reads the first key of each row of an 8x8 block, and the facet pass's draw
and clip variants the first key of each row of a small triangle's box,
through the visibility buffer's texel view before their atomics
(glsl/passes/raster_large.comp): a read that only brings the rows' cache
lines in. Every scene here is rendered with the reads forced on and forced
off, with raster_large's coverage masks forced on (its masked loop) and
forced off (its loop over every pixel of a block), and the two must
agree bit for bit in colour and in every visibility key: overlapping large
triangles of a seeded soup with depth ties, the public meshes (small
triangles and large ones together), a sphere of small triangles, bands of
an odd height, and a size that cuts the last blocks and boxes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from polyshade.gpu import layouts as L
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.scene.prepare import prepare
from objfiles import pixel_camera, write_obj
from switched import switched

MESHES = Path(__file__).resolve().parent / "meshes"
MAT = Material(color=(0.7, 0.5, 0.3), ka=0.2, kd=0.7, ks=0.4, shininess=16.0)
LIGHTS = [Light(type="directional", direction=(-0.3, -0.2, -1.0)), Light(type="point", position=(1.0, 2.0, 3.0))]
EMPTY = np.uint64(0xFFFFFFFFFFFFFFFF)

reads = switched("reads", {"POLYSHADE_ROW_READS": 1, "POLYSHADE_BLOCK_MASKS": 1}, "The row reads forced on.")
no_reads = switched("no_reads", {"POLYSHADE_ROW_READS": 0, "POLYSHADE_BLOCK_MASKS": 1}, "The row reads forced off.")
# raster_large's loop over all 64 pixels of a block (Mesa 25's default), which reads the rows too
reads_loop = switched("reads_loop", {"POLYSHADE_ROW_READS": 1, "POLYSHADE_BLOCK_MASKS": 0},
                      "The row reads forced on, the coverage masks off.")
no_reads_loop = switched("no_reads_loop", {"POLYSHADE_ROW_READS": 0, "POLYSHADE_BLOCK_MASKS": 0},
                         "The row reads and the coverage masks forced off.")


def soup(tmp_path, width, height, n=300, seed=7):
    """n triangles of 20-120 px on a side over the image, at depths that tie (a few copies at the same
    depth), orthographic so that world x, y are pixels."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform([0, 0], [width, height], (n, 2))
    corners = centres[:, None, :] + rng.uniform(-60, 60, (n, 3, 2))
    depth = rng.choice([-0.5, 0.0, 0.5], n)[:, None].repeat(3, axis=1)
    v = np.concatenate([corners, depth[:, :, None]], axis=2).reshape(-1, 3)
    path = write_obj(tmp_path / "soup.obj", v, np.arange(3 * n).reshape(n, 3))
    return Scene(image=Image(width=width, height=height), camera=pixel_camera(width, height), lights=LIGHTS,
                 objects=[Object(mesh=path, cull="none", material=MAT)])


def mesh(name, width, height, eye):
    cull = "back" if name == "spot" else "none"
    return Scene(image=Image(width=width, height=height), camera=Camera(eye=(0.0, 0.3, eye), fov_y=45.0),
                 lights=LIGHTS, objects=[Object(mesh=str(MESHES / f"{name}.obj"), cull=cull, rotate=(10.0, 210.0, 0.0),
                                                material=MAT)])


def sphere(width, height):
    return Scene(image=Image(width=width, height=height), camera=Camera(eye=(0.0, 0.0, 3.0), fov_y=45.0),
                 lights=LIGHTS, objects=[Object(primitive="icosphere", params={"subdivisions": 5}, material=MAT)])


def frame_and_pieces(renderer, scene, **kw):
    """The frame, its 64-bit visibility keys (every band's, drawn again), the backend, its pieces."""
    f = renderer.render(scene, **kw)
    gs = renderer.upload(scene, **{k: v for k, v in kw.items() if k != "mode"}, mode=kw.get("mode"))
    keys = np.concatenate([gs.run_band(b)[2] for b in range(len(gs.bands))])
    pieces = sum(int(ch.pieces_pairs[0]) >> L.PAIR_BITS for ch in gs.chunk_list)
    return f, keys, gs, pieces


@pytest.mark.parametrize("case", ["soup", "spot", "teapot", "sphere", "bands"])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("masks", [True, False])
def test_row_reads_give_the_same_bits(request, tmp_path, case, mode, masks):
    reads = request.getfixturevalue("reads" if masks else "reads_loop")
    no_reads = request.getfixturevalue("no_reads" if masks else "no_reads_loop")
    kw = {"mode": mode}
    if case == "soup":
        scene = soup(tmp_path, 203, 157)
    elif case == "sphere":
        scene = sphere(160, 120)  # 20,480 triangles of a few pixels: the small triangles' reads
    elif case == "bands":
        scene, kw["max_band_rows"] = soup(tmp_path, 160, 150), 37
    else:
        scene = mesh(case, 317, 241, 1.5)
    prep = prepare(scene)
    a, keys, gs, pieces = frame_and_pieces(reads, prep, **kw)
    b, old, gs_off, _ = frame_and_pieces(no_reads, prep, **kw)
    assert gs.row_reads and not gs_off.row_reads
    assert np.array_equal(keys, old), f"{int((keys != old).sum())} keys differ"
    assert np.array_equal(a.color.view(np.uint32), b.color.view(np.uint32))
    assert (keys != EMPTY).sum() > prep.width * prep.height // 10  # the scene draws something
    if case != "sphere":
        assert pieces > 0  # raster_large drew: its blocks' reads ran


def test_by_default_on_mesa_22s_lavapipe(renderer):
    # measured on Mesa 22.3's lavapipe (docs/benchmarks.md "Row reads before the atomics"); on Mesa 25.0's
    # the small triangles' reads moved nothing, and raster_large's masks are not used there
    info = renderer.ctx.info
    gs = renderer.upload(prepare(sphere(64, 64)))
    assert gs.row_reads == (info.type == "cpu" and info.mesa_major == 22)

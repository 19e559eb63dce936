"""The shade pass over the tiles that show a triangle (glsl/shade/occupancy.comp) changes no bit.

Where the list pays (lit Phong and Gouraud; flat and unlit Phong from
1024 x 1024 pixels: polyshade.render.plan.shade_tiles_pay), a frame of one
chunk lists the shade workgroups' tiles where the rasterizers drew: the
facet pass flags the tiles that each small triangle's box meets where it
covers a pixel centre, raster_large the tile of each block a large piece
may cover. The shade pass runs over those and a plain pass stores the
background of the others. Every pixel must get the bits it gets when the
shade pass runs over every tile (``POLYSHADE_SHADE_TILES=0``), and the
frame must match the float64 reference. The list itself is checked against
the tiles found here with numpy from the frame's visibility: a tile is 8
lanes x the run length wide and 8 rows high, and shows a triangle where one
of its pixels does; every such tile must be listed (a flag more only costs
the shading of a tile of background).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from imagecheck import compare
from switched import switched
from polyshade.gpu import layouts as L
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import reference

MESHES = Path(__file__).resolve().parent / "meshes"
LIGHTS = [Light(type="directional", direction=(-1.0, -1.0, -1.0), intensity=(0.8, 0.8, 0.8)),
          Light(type="point", position=(2.0, 2.0, 2.0), intensity=(0.7, 0.6, 0.5))]
MATERIAL = Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=32.0)


every_tile = switched("every_tile", {"POLYSHADE_SHADE_TILES": 0}, "The shade pass over every tile: the baseline.")
listed = switched("listed", {"POLYSHADE_SHADE_TILES": 1},
                  "The shade tiles' list on whatever the device (by default only on Mesa 22's lavapipe).")


def mesh_scene(name, width=200, height=150, eye=6.0, translate=(0.0, 0.0, 0.0)):
    """A public mesh small in the image (mostly background), seen from the front, lit by two lights."""
    cull = "back" if name == "spot" else "none"  # the teapot is open where its lid meets its body
    return Scene(image=Image(width=width, height=height), camera=Camera(eye=(0.0, 1.0, eye), fov_y=45.0),
                 lights=LIGHTS, objects=[Object(mesh=str(MESHES / f"{name}.obj"), cull=cull, scale=0.4,
                                                rotate=(10.0, 210.0, 0.0), translate=translate, material=MATERIAL)])


def shown_tiles(visibility: np.ndarray, run: int) -> set:
    """The tiles of (8 run) x 8 pixels (the last ones cut by the image's edge) where a pixel shows a
    triangle, as indices row by row."""
    h, w = visibility.shape
    tw, th = 8 * run, 8
    ys, xs = np.nonzero(visibility >= 0)
    return set(((ys // th) * -(-w // tw) + xs // tw).tolist())


def check_list(gs, tiles, prep, frame):
    """The list's counts and dispatches, and every tile that shows a triangle at its front."""
    header = tiles.array(np.uint32, 12)
    run = gs.plan.shade_run
    total = -(-prep.height // 8) * -(-prep.width // (8 * run))
    listed = tiles.array(np.uint32, 12 + total)[12:]
    n = int(header[8])
    shown = shown_tiles(np.asarray(frame.visibility), run)
    assert shown <= set(listed[:n].tolist()) and len(set(listed.tolist())) == total
    assert n + int(header[9]) == total and 0 < n < total
    # the dispatches made from them: one workgroup a listed tile
    assert tuple(header[0:3]) == (n, 1, 1) and tuple(header[4:7]) == (header[9], 1, 1)
    return n, len(shown)


def tiles_of(renderer, prep):
    gs = renderer.upload(prep)
    return gs, gs.shared.get("shade_tiles")


def same_bits(a, b):
    assert np.array_equal(a.color, b.color)
    assert np.array_equal(a.visibility, b.visibility)


@pytest.mark.parametrize("name", ["spot", "teapot"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
@pytest.mark.parametrize("precision", ["fp16", "fp32", "fp64"])
def test_listed_tiles_give_the_same_bits(listed, every_tile, name, mode, precision):
    scene = mesh_scene(name).replace(mode=mode, precision=precision)
    prep = prepare(scene)
    frame = listed.render(prep)
    gs, tiles = tiles_of(listed, prep)
    assert tiles is not None and gs.shade_tiles_recorded  # sparse: the list pays, and is kept
    same_bits(frame, every_tile.render(prep))
    same_bits(listed.render(prep), frame)  # a frame again from the same recording
    check_list(gs, tiles, prep, frame)
    if precision == "fp32":
        compare(frame, reference.render(prep), color_tol=1e-4, max_coverage_mismatch=0,
                name=f"shade_tiles_{name}_{mode}")


@pytest.mark.parametrize("mode", ["flat", "phong"])
def test_flat_and_unlit_phong_list_from_a_million_pixels(listed, every_tile, mode):
    # 1024 x 1024, Spot over a quarter of it: its small triangles flag the tiles their boxes meet, the
    # cow's large ones (near the eye) the tiles of their blocks
    lights = [] if mode == "phong" else LIGHTS
    prep = prepare(mesh_scene("spot", 1024, 1024, eye=2.5).replace(mode=mode, lights=lights))
    frame = listed.render(prep)
    gs, tiles = tiles_of(listed, prep)
    assert gs.shade_tiles_recorded
    same_bits(frame, every_tile.render(prep))
    n, shown = check_list(gs, tiles, prep, frame)
    assert n < 2 * shown  # flags beyond the tiles that show: those the boxes meet at the cow's outline
    assert int(gs.chunk_list[0].pieces_pairs[0]) >> L.PAIR_BITS > 0  # raster_large drew pieces too


@pytest.mark.parametrize("run", [1, 2, 4, 8, 16])
def test_every_run_and_a_ragged_edge_give_the_same_bits(listed, every_tile, run):
    # 157 x 77: the last tile of each row and the last row of tiles are cut by the image's edge
    prep = prepare(mesh_scene("teapot", 157, 77).replace(mode="phong"))
    same_bits(listed.render(prep, shade_run=run), every_tile.render(prep, shade_run=run))
    assert listed.upload(prep, shade_run=run).shade_tiles_recorded


@pytest.mark.parametrize("srgb", [False, True])
def test_eight_bit_output_gives_the_same_bits(listed, every_tile, srgb):
    prep = prepare(mesh_scene("spot").replace(mode="phong", srgb=srgb, background=(0.2, 0.4, 0.6)))
    a = listed.render(prep, output="rgba8")
    b = every_tile.render(prep, output="rgba8")
    assert np.array_equal(a.image, b.image)
    assert listed.upload(prep, output="rgba8").shade_tiles_recorded
    assert (a.image[0, 0] == b.image[0, 0]).all() and a.image[0, 0].tolist() != [0, 0, 0]  # the background


def test_nothing_in_view_is_all_background(listed, every_tile):
    # the mesh far to the side of the view: no tile shows a triangle, the shade pass gets no workgroup
    scene = mesh_scene("spot", translate=(40.0, 0.0, 0.0)).replace(mode="phong", background=(0.1, 0.2, 0.3))
    prep = prepare(scene)
    a = listed.render(prep)
    assert (np.asarray(a.visibility) < 0).all()
    assert np.allclose(a.color, np.float32([0.1, 0.2, 0.3]))
    same_bits(a, every_tile.render(prep))
    header = tiles_of(listed, prep)[1].array(np.uint32, 12)
    assert header[8] == 0 and header[0] == 0


def test_a_full_image_is_shaded_over_every_tile_after_its_first_frame(listed, every_tile):
    # a plane over every pixel: every tile shows it, above SHADE_TILES_MAX_SHOWN, so after the first
    # frame the scene is recorded without the list; every frame the same bits
    scene = Scene(image=Image(width=96, height=64), camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0),
                  lights=LIGHTS, objects=[Object(primitive="plane", params={"size": 4.0}, material=MATERIAL)],
                  ).replace(mode="phong")
    prep = prepare(scene)
    first = listed.render(prep)
    assert not listed.upload(prep).shade_tiles_recorded
    same_bits(listed.render(prep), first)
    same_bits(first, every_tile.render(prep))


@pytest.mark.parametrize("mode,lights", [("flat", LIGHTS), ("phong", [])])
def test_not_where_a_pixel_costs_what_its_background_does(listed, mode, lights):
    # below 1024 x 1024, flat and unlit Phong shade a background pixel for about what storing the
    # background costs: no list (measured, docs/benchmarks.md "Shade tiles")
    gs = listed.upload(prepare(mesh_scene("spot").replace(mode=mode, lights=lights)))
    assert "shade_tiles" not in gs.shared and not gs.shade_tiles_recorded


def test_bands_list_their_own_tiles(listed, every_tile):
    # 150 rows in bands of 40: each band's recording lists the tiles of its rows (the last band's 30
    # rows end inside a row of tiles), and the image is the one drawn in one band
    prep = prepare(mesh_scene("teapot").replace(mode="phong"))
    gs = listed.upload(prep, max_band_rows=40)
    assert len(gs.bands) == 4 and "shade_tiles" in gs.shared
    banded = listed.render(prep, max_band_rows=40)
    assert gs.shade_tiles_recorded
    same_bits(banded, every_tile.render(prep, max_band_rows=40))
    same_bits(banded, every_tile.render(prep))


def test_not_for_several_chunks(listed, every_tile):
    # another chunk's triangles may show in a tile this chunk's keys leave empty: no list
    prep = prepare(mesh_scene("spot").replace(mode="phong"))
    gs = listed.upload(prep, max_chunk_faces=2000)
    assert len(gs.chunk_list) > 1 and "shade_tiles" not in gs.shared
    same_bits(listed.render(prep, max_chunk_faces=2000), every_tile.render(prep))


def test_by_default_only_on_mesa_22s_lavapipe(renderer):
    # measured: the list pays on Mesa 22.3's lavapipe, whose Phong pass shaded every background pixel
    # at full cost, and not on Mesa 25.0's (docs/benchmarks.md "Shade tiles")
    info = renderer.ctx.info
    gs = renderer.upload(prepare(mesh_scene("spot").replace(mode="phong")))
    assert gs.shade_tiles == (info.type == "cpu" and info.mesa_major == 22)
    assert ("shade_tiles" in gs.plan.buffers) == gs.shade_tiles

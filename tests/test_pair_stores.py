"""The shade passes' stores of two pixels at once change no byte.

With ``PAIR_STORES`` (the host's choice on Mesa 22's lavapipe, for one chunk
of faces, an even width and an even run), a shade lane holds the value of
each even pixel of its run and stores it with the odd pixel after it in one
store, through a view of the colour buffer in pairs (glsl/shade/common.glsl),
and the background pass of the shade tiles stores its background two pixels
at a time. Every scene here is rendered with the pairs forced on and forced
off, and the two must agree byte for byte in colour (float and 8-bit) and in
visibility: public meshes in every mode and precision, every even run, the
shade tiles' background pass, an image that one plane covers, bands of an
odd height. The frames are also held against the float64 reference, and the
background's 8-bit bytes against values worked out by hand.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from imagecheck import compare
from switched import switched
from polyshade.render.plan import describe, make_plan
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import reference

MESHES = Path(__file__).resolve().parent / "meshes"
LIGHTS = [Light(type="directional", direction=(-1.0, -1.0, -1.0), intensity=(0.8, 0.8, 0.8)),
          Light(type="point", position=(2.0, 2.0, 2.0), intensity=(0.7, 0.6, 0.5))]
MATERIAL = Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=32.0)

pairs = switched("pairs", {"POLYSHADE_PAIR_STORES": 1}, "Two pixels a store, on whatever the device.")
singles = switched("singles", {"POLYSHADE_PAIR_STORES": 0}, "One pixel a store: the baseline.")
pairs_listed = switched("pairs_listed", {"POLYSHADE_PAIR_STORES": 1, "POLYSHADE_SHADE_TILES": 1},
                        "Two pixels a store and the shade tiles' list, on whatever the device.")
singles_listed = switched("singles_listed", {"POLYSHADE_PAIR_STORES": 0, "POLYSHADE_SHADE_TILES": 1},
                          "One pixel a store with the shade tiles' list: the baseline.")


def mesh_scene(name, width=318, height=241, eye=2.2, background=(0.0, 0.0, 0.0)):
    """A public mesh over part of the image (its outline crosses many pairs), two lights."""
    cull = "back" if name == "spot" else "none"  # the teapot is open where its lid meets its body
    return Scene(image=Image(width=width, height=height, background=background),
                 camera=Camera(eye=(0.0, 0.4, eye), fov_y=45.0), lights=LIGHTS,
                 objects=[Object(mesh=str(MESHES / f"{name}.obj"), cull=cull, rotate=(10.0, 210.0, 0.0),
                                 material=MATERIAL)])


def plane_scene(width=256, height=64):
    """A plane over every pixel: two triangles, 8192 px each, for which the plan gives runs of 8."""
    return Scene(image=Image(width=width, height=height),
                 camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0),
                 lights=LIGHTS, objects=[Object(primitive="plane", params={"size": 40.0}, material=MATERIAL)])


def same_bytes(a, b):
    assert np.array_equal(a.color.view(np.uint32), b.color.view(np.uint32)), \
        f"{int((a.color != b.color).any(axis=-1).sum())} pixels differ"
    assert np.array_equal(a.visibility, b.visibility)


@pytest.mark.parametrize("name", ["spot", "teapot"])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("run", [2, 4, 8, 16])
def test_pairs_give_the_same_bytes(pairs, singles, name, mode, run):
    prep = prepare(mesh_scene(name).replace(mode=mode))
    a = pairs.render(prep, shade_run=run)
    assert pairs.upload(prep, shade_run=run).pair_stores
    b = singles.render(prep, shade_run=run)
    assert not singles.upload(prep, shade_run=run).pair_stores
    same_bytes(a, b)
    shown = (np.asarray(a.visibility) >= 0).mean()
    assert 0.05 < shown < 0.95  # the mesh and the background both, their outline through the pairs
    if run == 4:
        compare(a, reference.render(prep), color_tol=1e-4, max_coverage_mismatch=0, name=f"pairs_{name}_{mode}")


@pytest.mark.parametrize("precision", ["fp16", "fp64"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_every_precision(pairs, singles, precision, mode):
    prep = prepare(mesh_scene("teapot").replace(mode=mode, precision=precision))
    same_bytes(pairs.render(prep), singles.render(prep))
    assert pairs.upload(prep).pair_stores


@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_the_background_pass_stores_pairs(pairs_listed, singles_listed, mode):
    # Spot small in a 1024 x 512 image: the shade tiles' list pays (Gouraud and lit Phong on Mesa 22's
    # lavapipe; forced here on any device), and most tiles are the background pass's
    scene = mesh_scene("spot", 1024, 512, eye=5.0, background=(0.25, 0.5, 0.75)).replace(mode=mode)
    prep = prepare(scene)
    a = pairs_listed.render(prep)
    gs = pairs_listed.upload(prep)
    assert gs.pair_stores and gs.shade_tiles_recorded
    same_bytes(a, singles_listed.render(prep))
    empty = np.asarray(a.visibility) < 0
    assert empty.mean() > 0.6
    # the background as given, float32, at every empty pixel
    assert (a.color[empty] == np.float32([0.25, 0.5, 0.75])).all()


@pytest.mark.parametrize("srgb", [False, True])
@pytest.mark.parametrize("run", [2, 8])
def test_eight_bit_output(pairs, singles, srgb, run):
    prep = prepare(mesh_scene("spot", background=(0.2, 0.4, 0.6)).replace(mode="phong", srgb=srgb))
    a = pairs.render(prep, output="rgba8", shade_run=run)
    assert pairs.upload(prep, output="rgba8", shade_run=run).pair_stores
    b = singles.render(prep, output="rgba8", shade_run=run)
    assert np.array_equal(a.image, b.image)
    # the background's bytes by hand: linear, floor(255 c + 0.5): 51.5, 102.5, 153.5 -> 51, 102, 153;
    # sRGB, 1.055 c^(1/2.4) - 0.055 then the same: 0.4845, 0.6651, 0.7977 -> 124, 170, 203
    expect = [124, 170, 203] if srgb else [51, 102, 153]
    assert a.image[0, 0].tolist()[:3] == expect and a.image[-1, -1].tolist()[:3] == expect


def test_an_image_one_plane_covers(pairs, singles):
    # every pixel shows the plane (no background pixel, no shade tiles' list after the first frame)
    scene = plane_scene(250, 64)
    for mode in ("flat", "gouraud", "phong"):
        prep = prepare(scene.replace(mode=mode))
        a = pairs.render(prep)
        assert (np.asarray(a.visibility) >= 0).all()
        same_bytes(a, singles.render(prep))
        same_bytes(pairs.render(prep), a)  # a frame again from the same recording


def test_bands_of_an_odd_height(pairs, singles):
    prep = prepare(mesh_scene("teapot").replace(mode="phong"))
    gs = pairs.upload(prep, max_band_rows=37)
    assert len(gs.bands) == 7 and gs.pair_stores
    banded = pairs.render(prep, max_band_rows=37)
    same_bytes(banded, singles.render(prep, max_band_rows=37))
    same_bytes(banded, singles.render(prep))


@pytest.mark.parametrize("why", ["odd width", "run of one", "several chunks", "storage image"])
def test_not_where_a_pair_could_cross_what_is_not_its_own(pairs, singles, why):
    # an odd width (a pair would straddle two rows, its index odd), runs of one pixel, several chunks
    # of faces (a pixel may be another chunk's), the colours in a storage image (no buffer to view in
    # pairs): one pixel a store there, and the same bytes
    width = 317 if why == "odd width" else 318
    kw = {"run of one": {"shade_run": 1}, "several chunks": {"max_chunk_faces": 2000},
          "storage image": {"color_target": "image"}}.get(why, {})
    prep = prepare(mesh_scene("spot", width=width).replace(mode="phong"))
    gs = pairs.upload(prep, **kw)
    assert not gs.pair_stores
    same_bytes(pairs.render(prep, **kw), singles.render(prep, **kw))


@pytest.mark.parametrize("mode,run", [("flat", 4), ("gouraud", 4), ("phong", 8)])
def test_flat_and_gouraud_shade_runs_of_four_with_the_pairs(pairs, singles, mode, run):
    # the plan's runs of 8 (8192 px a triangle): with the pairs, flat and Gouraud shade runs of 4,
    # where the pairs are made (and on Mesa 25's lavapipe without them); Phong keeps its 8
    # (docs/benchmarks.md "Two pixels a store")
    prep = prepare(plane_scene().replace(mode=mode))
    assert make_plan(prep).shade_run == 8
    gs = pairs.upload(prep)
    assert gs.plan.shade_run == run and gs.pair_stores
    info = singles.ctx.info
    # without the pairs, runs of 4 on Mesa 25's lavapipe only (measured there without them)
    assert singles.upload(prep).plan.shade_run == (4 if run == 4 and info.type == "cpu" and info.mesa_major >= 25
                                                   else 8)
    assert pairs.upload(prep, shade_run=8).plan.shade_run == 8  # a run given stands
    same_bytes(pairs.render(prep), singles.render(prep))
    # `polyshade plan` (no device) says so where it applies
    note = "8 pixel(s) a lane (4 on lavapipe: Mesa 25's, and Mesa 22's where it stores two pixels at once"
    assert (note in describe(make_plan(prep))) == (run == 4)


def test_by_default_on_mesa_22s_lavapipe(renderer):
    # measured on Mesa 22.3's lavapipe (docs/benchmarks.md "Two pixels a store"); on Mesa 25.0's two
    # colours a store were slower than one
    info = renderer.ctx.info
    mesa22 = info.type == "cpu" and info.mesa_major == 22
    gs = renderer.upload(prepare(mesh_scene("spot").replace(mode="phong")))
    assert gs.pair_stores == mesa22
    lavapipe = info.type == "cpu" and (info.mesa_major == 22 or info.mesa_major >= 25)
    assert renderer.upload(prepare(plane_scene().replace(mode="flat"))).plan.shade_run == (4 if lavapipe else 8)

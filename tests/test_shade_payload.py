"""The per-triangle shade payload (glsl/passes/payload.comp) changes no bit.

With the payload, the shade pass reads each triangle's colours (Gouraud) or
positions, normals and face normal (Phong) from rows the payload pass wrote
once a frame, instead of gathering them from the triangle's corners. Every
image here is rendered with the payload forced on and forced off and must be
the same bytes: colours and visibility, in every precision, both
interpolations (fan pieces of near-clipped triangles included), in chunks
and bands, with both rasterizers, on primitives and the real meshes of
tests/meshes. The images are also held to the float64 reference, so that
two equally wrong images cannot pass.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from palette import LAMP, SUN
from polyshade import Renderer
from polyshade.render.plan import make_plan
from polyshade.scene.format import Image, Material, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import extremes as X
from polyshade.science import reference
from test_render_vs_reference import ground_through_near_plane, overlapping_objects, plane_from_behind

MESHES = Path(__file__).resolve().parent / "meshes"


@pytest.fixture(scope="module")
def on_off():
    on = Renderer(validation=True, shader_defines={"POLYSHADE_PAYLOAD": 1})
    off = Renderer(validation=True, shader_defines={"POLYSHADE_PAYLOAD": 0})
    yield on, off
    on.close()
    off.close()


def mesh_scene(name: str, **obj) -> Scene:
    return Scene(image=Image(width=96, height=80), lights=[SUN, LAMP],
                 objects=[Object(mesh=str(MESHES / name), material=Material(ks=0.6, shininess=40.0), **obj)])


def sphere():
    # a point light beside the sphere and a directional light from behind: both sides of the terminator
    return X.sphere_scene(40, points=(((2.5, 0.2, -0.5), (0.9, 0.8, 0.7), (1.0, 0.1, 0.05)),),
                          directional=(((0.3, -0.2, 1.0), (0.6, 0.6, 0.6)),))


def short_normals():
    # vertex normals a, -a and 0: the interpolated normal is zero along x = 0, the centre
    # column of pixels of an odd-sized image, where the shade pass falls back to the face normal
    v = [(-1, -1, 0), (1, -1, 0), (0, 1, 0)]
    nrm = [(0.6, 0, 0.8), (-0.6, 0, -0.8), (0, 0, 0)]
    return X.build(v, [(0, 1, 2)], size=(33, 33), normals=nrm, ortho_height=2.4,
                   directional=(((0.3, -0.2, -1.0), (1, 1, 1)),))


def same_bits(on_off, scene, mode, min_drawn=200, **kw):
    """Render with the payload on and off; assert equal bytes and that the payload really ran."""
    on, off = on_off
    a = on.render(scene, mode=mode, **kw)
    b = off.render(scene, mode=mode, **kw)
    assert "payload" in a.timings and "payload" not in b.timings
    assert np.array_equal(a.visibility, b.visibility)
    assert a.color.tobytes() == b.color.tobytes()
    assert (a.visibility >= 0).sum() >= min_drawn
    return a


@pytest.mark.parametrize("precision", ["fp16", "fp32", "fp64"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_same_bits_every_precision(on_off, mode, precision):
    for scene in (sphere(), short_normals()):
        prep = dataclasses.replace(scene, mode=mode)
        frame = same_bits(on_off, prep, mode, min_drawn=100, precision=precision)
        ref = reference.render(dataclasses.replace(prep, precision=precision))
        mx, _, nonfinite, mismatches = X.compare(frame.color, frame.visibility, ref)
        assert nonfinite == 0 and mismatches == 0 and mx <= X.BOUNDS[precision], mx


@pytest.mark.parametrize("rasterizer", ["atomic", "tiled"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_same_bits_on_real_meshes(on_off, tmp_path, mode, rasterizer):
    # plane_from_behind: a two-sided square seen from its back (the payload's back flag)
    for scene in (mesh_scene("spot.obj"), mesh_scene("teapot.obj", cull="none", rotate=(20.0, 30.0, 0.0)),
                  plane_from_behind(tmp_path)):
        same_bits(on_off, scene, mode, rasterizer=rasterizer)


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_same_bits_near_clipped_fans(on_off, tmp_path, mode, interpolation):
    # a floor through the near plane: clipped triangles become fans, whose pieces'
    # weights (screen interpolation) come from the fan table while the payload serves the triangle
    scene = ground_through_near_plane(tmp_path).replace(mode=mode, interpolation=interpolation)
    same_bits(on_off, scene, mode)
    # the clip pass really made fan pieces (a fan-table entry for each beyond the first in screen
    # interpolation; in perspective interpolation the weights are the whole triangle's)
    counters = on_off[0].upload(scene, mode=mode).chunk_list[0].buffers["counters"]
    clipped = int(counters.array(np.uint32, 1, 32)[0])  # Counters.clip_count (polyshade.gpu.layouts)
    assert clipped >= 1
    if interpolation == "screen":
        assert int(counters.array(np.uint32, 1, 8)[0]) >= 1  # Counters.fan_count


@pytest.mark.parametrize("rasterizer", ["atomic", "tiled"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_same_bits_in_chunks_and_bands(on_off, tmp_path, mode, rasterizer):
    scene = overlapping_objects(tmp_path).replace(mode=mode)
    nf = len(prepare(scene).faces)
    frame = same_bits(on_off, scene, mode, rasterizer=rasterizer, max_chunk_faces=-(-nf // 4), max_band_rows=37)
    assert frame.chunks == 4 and frame.bands == 4
    ref = reference.render(prepare(scene))
    mx, _, nonfinite, mismatches = X.compare(frame.color, frame.visibility, ref)
    assert nonfinite == 0 and mismatches == 0 and mx <= X.BOUNDS["fp32"], mx


def test_payload_buffers_only_where_read(on_off):
    on, _ = on_off
    prep = sphere()
    nf = len(prep.faces)
    for mode, rows in (("phong", {"tri_points", "tri_normals"}), ("gouraud", {"tri_colors"}), ("flat", set())):
        backend = on.upload(dataclasses.replace(prep, mode=mode))
        made = {k for k in backend.buffer_sizes if k.startswith("tri_") and k not in ("tri_shade", "tri_flags")}
        assert made == rows, mode
        for k in rows:  # three rows of four 32-bit floats a triangle (fp32)
            assert backend.buffer_sizes[k] == 3 * 16 * nf
    # unlit Phong interpolates nothing: no payload even when asked for
    dark = dataclasses.replace(prep, mode="phong", dir_intensity=prep.dir_intensity * 0, point_intensity=prep.point_intensity * 0)
    assert not make_plan(dark, payload=True).payload
    # the scanline path shades in its own pass
    assert not make_plan(dataclasses.replace(prep, mode="phong", raster="scanline"), payload=True).payload
    # fp64 rows are doubles
    assert make_plan(dataclasses.replace(prep, mode="gouraud", precision="fp64"), payload=True).buffers["tri_colors"] \
        == 3 * 32 * nf


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_payload_rows_written_for_exactly_the_drawn_triangles(on_off, tmp_path, mode, interpolation):
    # The payload pass runs over the draw list and then the clip list, not over every face.
    # It must write the rows of exactly the triangles a pixel can name (tri_flags bit 0: the
    # draw list and the clip-list entries the clip pass kept) and nothing else. The scene has
    # back faces (culled), triangles between pixel centres (a fine sphere far away) and
    # near-clipped ones; the rows are filled with a NaN pattern no stored value has, then one
    # frame is rendered in one band.
    on, _ = on_off
    scene = ground_through_near_plane(tmp_path).replace(mode=mode, interpolation=interpolation)
    scene = dataclasses.replace(scene, objects=[*scene.objects, Object(
        primitive="icosphere", params={"subdivisions": 5, "radius": 0.05}, translate=(-0.4, 0.5, -3.0))])
    backend = on.upload(scene, mode=mode)
    assert backend.payload and len(backend.bands) == 1 and len(backend.chunk_list) == 1
    rows = ("tri_colors",) if mode == "gouraud" else ("tri_points", "tri_normals")
    pattern = np.uint32(0x7FC0DEAD)
    for name in rows:
        backend.buffers[name].array(np.uint32)[:] = pattern
    backend.run_band(0)
    nf = len(backend.face_ids)
    flags = backend.buffers["tri_flags"].array(np.uint32, nf)
    drawn = (flags & 1) != 0
    counters = backend.buffers["counters"].array(np.uint32, 24)
    clipped, listed = int(counters[8]), int(counters[9])  # Counters.clip_count, draw_count (polyshade.gpu.layouts)
    assert clipped >= 1 and 0 < listed < nf and drawn.sum() < nf // 2  # culled faces outnumber drawn ones
    for name in rows:
        words = backend.buffers[name].array(np.uint32, 12 * nf).reshape(nf, 12)
        untouched = (words == pattern).all(axis=1)
        # the w of some rows is a constant 0; the xyz words of every row of a drawn triangle are written
        written = (words.reshape(nf, 3, 4)[:, :, :3] != pattern).all(axis=(1, 2))
        assert np.array_equal(written, drawn), name
        assert np.array_equal(untouched, ~drawn), name

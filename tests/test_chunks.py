"""Scenes drawn in chunks of faces (polyshade.render.chunks) against the float64 reference.

A scene whose buffers would pass maxStorageBufferRange (128 MiB on
lavapipe; 8.4 million triangles of face indices alone) is drawn in chunks.
Rendering millions of triangles here would take minutes, so these tests
force small chunks with ``max_chunk_faces``: the code path is the same one a
10-million-triangle mesh takes. The reference renders the whole scene at
once, so it knows nothing of chunks.
"""

from __future__ import annotations

import numpy as np
import pytest

from imagecheck import compare
from palette import BLUE, INTERPOLATIONS, MODES, RED, SUN
from polyshade.science import reference
from polyshade.render.chunks import chunk_prepared, face_ranges, first_use_order
from polyshade.errors import InputError
from polyshade.render.plan import make_plan
from polyshade.scene.prepare import prepare
from polyshade.scene.format import Camera, Image, Object, Scene
from test_render_vs_reference import (
    ground_through_near_plane,
    mirrored_torus,
    overlapping_objects,
    plane_from_behind,
    torus_two_lights,
)
from rasterizers import renderer  # noqa: F401  (every test over both rasterizers)

CHUNKED = [overlapping_objects, ground_through_near_plane, plane_from_behind, mirrored_torus, torus_two_lights]


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("build", CHUNKED, ids=lambda f: f.__name__)
def test_chunked_matches_reference(renderer, tmp_path, build, mode, interpolation):
    scene = build(tmp_path).replace(mode=mode, interpolation=interpolation)
    prep = prepare(scene)
    nf = len(prep.faces)
    # three or more chunks (one a face for the two-face plane), none a multiple of an object's face count
    per_chunk = max(1, nf // 3 - 7)
    frame = renderer.render(scene, max_chunk_faces=per_chunk)
    assert frame.chunks == -(-nf // per_chunk) >= min(3, nf)
    ref = reference.render(prep)
    stats = compare(frame, ref, max_coverage_mismatch=0, name=f"chunked_{build.__name__}_{mode}_{interpolation}")
    assert stats["covered"] > 0.05 * frame.width * frame.height
    bg = frame.visibility < 0
    assert bg.any()
    assert np.array_equal(frame.color[bg], np.broadcast_to(np.float32(scene.image.background), frame.color[bg].shape))


@pytest.mark.parametrize("mode", MODES)
def test_chunks_and_bands_together(renderer, tmp_path, mode):
    """Five chunks in four bands: each band rasterizes every chunk again."""
    scene = overlapping_objects(tmp_path).replace(mode=mode)
    prep = prepare(scene)
    per_chunk = -(-len(prep.faces) // 5)
    frame = renderer.render(scene, max_chunk_faces=per_chunk, max_band_rows=31)
    assert frame.chunks == 5
    assert frame.bands == 4  # 120 rows in bands of 31
    compare(frame, reference.render(prep), max_coverage_mismatch=0, name=f"chunked_banded_{mode}")


def test_coincident_faces_in_different_chunks_show_the_lower_face(renderer):
    """Two copies of one square at the same place, the copy in the next chunk:
    every depth ties, and docs/scene-format.md gives the pixel to the lower global index,
    so the first object's two faces (global 0 and 1) cover the whole square."""
    square = Object(primitive="plane", params={"size": 1.6}, material=RED)
    scene = Scene(image=Image(width=40, height=40), camera=Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0)),
                  lights=[SUN], objects=[square, Object(primitive="plane", params={"size": 1.6}, material=BLUE)])
    prep = prepare(scene)
    assert len(prep.faces) == 4
    for mode in MODES:
        frame = renderer.render(scene, mode=mode, max_chunk_faces=2)
        assert frame.chunks == 2
        ids = frame.visibility
        drawn = ids >= 0
        assert drawn.sum() > 0.3 * ids.size
        assert set(np.unique(ids[drawn])) <= {0, 1}
        # the red material (0.8, 0.3, 0.2) shows, not the blue (0.25, 0.35, 0.9): red exceeds blue everywhere
        c = frame.color[drawn]
        assert np.all(c[:, 0] > c[:, 2])


def test_face_ranges_keep_every_buffer_within_the_limit():
    """Hand-sized limits: an icosphere of subdivision 3 has 1280 faces and 642
    vertices; fp32 Phong needs 48 bytes a face (tri_shade: 3 rows of 4 floats)
    and 32 a vertex (float64 positions)."""
    scene = Scene(image=Image(width=32, height=32), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 3}, material=RED)])
    prep = prepare(scene.replace(mode="phong"))
    assert (len(prep.faces), len(prep.positions)) == (1280, 642)
    limit = 48 * 300  # at most 300 faces a chunk
    ranges = face_ranges(prep, limit)
    assert ranges[0] == (0, 300) or ranges[0][1] < 300
    assert ranges[0][0] == 0 and ranges[-1][1] == 1280
    assert all(a[1] == b[0] for a, b in zip(ranges, ranges[1:]))  # contiguous, in order
    plan = make_plan(prep, limit=limit)
    assert len(plan.chunks) == len(ranges) >= 5
    for ch in plan.chunks:
        per_face = {k: v for k, v in ch["buffers"].items() if k in ("faces", "tri_shade", "tri_flags", "positions",
                                                                       "clip", "normals", "shade_positions")}
        assert max(per_face.values()) <= limit, ch
    assert sum(ch["faces"] for ch in plan.chunks) == 1280
    # vertex-bound: 32 bytes a vertex and a limit of 100 vertices forces smaller runs
    ranges = face_ranges(prep, 32 * 100)
    for a, b in ranges:
        assert len(np.unique(prep.faces[a:b])) <= 100


def test_chunk_keeps_its_vertices_and_renumbers_them():
    scene = Scene(image=Image(width=32, height=32), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 1}, material=RED),
                           Object(primitive="box", material=BLUE)])
    prep = prepare(scene)
    sub = chunk_prepared(prep, 70, 86)  # the icosphere's last 10 faces, the box's first 6
    assert len(sub.faces) == 16
    assert np.array_equal(sub.positions[sub.faces], prep.positions[prep.faces[70:86]])
    assert np.array_equal(sub.normals[sub.faces], prep.normals[prep.faces[70:86]])
    assert np.array_equal(sub.face_object, prep.face_object[70:86])
    assert np.array_equal(sub.vertex_object[sub.faces], prep.vertex_object[prep.faces[70:86]])
    assert len(sub.positions) == len(np.unique(prep.faces[70:86]))
    # numbered in the order the faces first use them: vertex k first appears before vertex k + 1
    _, first_seen = np.unique(sub.faces.ravel(), return_index=True)
    assert np.all(np.diff(first_seen) > 0)
    # the whole scene too, with every value where it was; a scene already in that order is itself
    whole = chunk_prepared(prep, 0, len(prep.faces))
    assert np.array_equal(whole.positions[whole.faces], prep.positions[prep.faces])
    assert np.array_equal(whole.normals[whole.faces], prep.normals[prep.faces])
    _, first_seen = np.unique(whole.faces.ravel(), return_index=True)
    assert np.all(np.diff(first_seen) > 0)
    assert chunk_prepared(whole, 0, len(whole.faces)) is whole


def test_first_use_order_by_hand():
    # faces (2 0 1) (1 3 0), vertex 4 unused: first named 2, 0, 1, then 3; 4 is left out
    faces = np.array([[2, 0, 1], [1, 3, 0]])
    assert first_use_order(faces, 5).tolist() == [2, 0, 1, 3]


def test_scanline_path_refuses_chunks(renderer):
    scene = Scene(image=Image(width=32, height=32), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 1}, material=RED)])
    with pytest.raises(InputError, match="raster scanline: 80 triangles need 4 chunks"):
        renderer.render(scene.replace(raster="scanline"), max_chunk_faces=20)


def test_plan_describes_its_chunks():
    from polyshade.render.plan import describe

    scene = Scene(image=Image(width=32, height=32), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2}, material=RED)])
    prep = prepare(scene.replace(mode="gouraud"))  # 320 faces
    plan = make_plan(prep, max_chunk_faces=100)
    text = describe(plan)
    assert "4 chunks of faces" in text
    assert "faces 0..99:" in text and "faces 300..319:" in text
    assert plan.counts["chunks"] == 4
    # the totals are the sums of the chunks' buffers
    for name in ("faces", "tri_shade", "colors"):
        assert plan.buffers[name] == sum(ch["buffers"][name] for ch in plan.chunks)
    assert plan.buffers["faces"] == 16 * 320


def _drop_scenes(renderer):
    renderer.forget()


def _with_limit(renderer, monkeypatch, limit):
    """The renderer as if its device's maxStorageBufferRange were ``limit`` bytes (scenes made after)."""
    import dataclasses

    _drop_scenes(renderer)
    monkeypatch.setattr(renderer.ctx, "info", dataclasses.replace(renderer.ctx.info, max_storage_buffer_range=limit))


@pytest.mark.parametrize("mode", MODES)
def test_a_scene_past_the_limit_is_split_without_being_asked(renderer, tmp_path, monkeypatch, mode):
    """A device limit of 4 KiB: the 320-face icosphere's 5,120 bytes of faces
    cannot be one buffer, so it is drawn in chunks of at most 4096 / 48 = 85
    faces (fp32 Gouraud and Phong weights: 48 bytes a face) or 256 (flat:
    16 bytes of face indices), and the 48-pixel-wide image in bands of
    4096 / (16 * 48) = 5 rows; the image still matches the reference."""
    scene = Scene(image=Image(width=48, height=40), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2}, material=RED)])
    scene = scene.replace(mode=mode)
    prep = prepare(scene)
    assert len(prep.faces) == 320
    _with_limit(renderer, monkeypatch, 4096)
    try:
        frame = renderer.render(scene)
        per_chunk = 256 if mode == "flat" else 85
        assert frame.chunks >= -(-320 // per_chunk)
        assert frame.bands == 8
        compare(frame, reference.render(prep), max_coverage_mismatch=0, name=f"auto_chunks_{mode}")
    finally:
        _drop_scenes(renderer)


def test_graphics_backend_refuses_what_one_buffer_cannot_hold(renderer, monkeypatch):
    scene = Scene(image=Image(width=16, height=16), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2}, material=RED)])
    _with_limit(renderer, monkeypatch, 4096)
    try:
        with pytest.raises(InputError, match=r"backend graphics: 320 faces need 5,120 bytes in one storage buffer, "
                                             r"more than the device's 4,096 \(backend compute draws such a scene "
                                             r"in chunks\)"):
            renderer.render(scene, backend="graphics")
    finally:
        _drop_scenes(renderer)


def test_bytes_uploaded_counts_every_chunk(renderer):
    """Faces are 16 bytes each however they are split, and each chunk uploads
    its own vertices: 32 bytes of float64 positions and 16 of normals each
    (fp32 Gouraud, whose vertex pass rounds the float64 positions to shade at:
    no float32 copy of them), counted here from the faces of each run of 80
    with numpy, plus a 256-byte frame per chunk."""
    from polyshade.science.metrics import bytes_uploaded

    scene = Scene(image=Image(width=24, height=24), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2}, material=RED)])
    prep = prepare(scene.replace(mode="gouraud"))
    whole = bytes_uploaded(renderer.upload(scene, mode="gouraud"))["uploaded"]
    split = bytes_uploaded(renderer.upload(scene, mode="gouraud", max_chunk_faces=80))["uploaded"]
    vertices = sum(len(np.unique(prep.faces[a : a + 80])) for a in range(0, 320, 80))
    assert vertices > len(prep.positions) == 162  # shared vertices are uploaded by each chunk using them
    assert split - whole == (48 * vertices + 4 * 256) - (48 * 162 + 256)

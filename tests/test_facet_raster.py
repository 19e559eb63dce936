"""The facet pass's small-triangle rasterizer, key for key against the float64 reference.

The facet pass rasterizes every triangle whose box of pixel centres is under
SMALL_BOX on a side: a coverage bitmask per chunk of rows, then the depth
and the atomicMin once per covered pixel (glsl/passes/facet.comp). Here every
pixel's whole visibility key, not only its triangle, is held to
``polyshade.science.reference`` (numpy, float64, its own exact int64 edge
tests and float32 depth): the visible face, the float32 depth bit for bit
and the fan piece. The scenes stress what the bitmask walk must get right:
boxes of every width 1..16 (every mask stride) and heights past one chunk,
boxes of exactly 15 and 16 pixels (the small/large boundary), edges through
pixel centres (top-left rule), needles and slivers, sub-pixel triangles with
depth ties (lower index wins), small boxes of triangles whose own extent
needs int64 edge functions (mostly off the image), huge triangles (guard
band) and real meshes; each over both rasterizers, whose facet passes share
the gathers and the culling.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from imagecheck import compare
from polyshade.scene.format import Scene
from polyshade.scene.prepare import prepare
from polyshade.science import extremes as X
from polyshade.science import reference
from rasterizers import renderer  # noqa: F401  (every test over both rasterizers)

MESHES = Path(__file__).resolve().parent / "meshes"
EMPTY = np.uint64(0xFFFFFFFFFFFFFFFF)


def gpu_keys(renderer, prep):
    """(H, W) uint64 visibility keys of every band, as the backend left them."""
    renderer.render(prep)  # makes and warms the backend, grows its lists
    backend = renderer.upload(prep)
    return np.concatenate([backend.run_band(b)[2] for b in range(len(backend.bands))])


def assert_keys_match_reference(renderer, prep, min_covered):
    keys = gpu_keys(renderer, prep)
    ref = reference.render(prep)
    covered = keys != EMPTY
    assert covered.sum() >= min_covered, f"only {int(covered.sum())} pixels covered: the scene tests little"
    assert np.array_equal(covered, ref.triangle >= 0), (
        f"{int((covered != (ref.triangle >= 0)).sum())} pixels covered in one image only")
    low = (keys[covered] & np.uint64(0xFFFFFFFF)).astype(np.int64)
    face = np.asarray(prep.face_ids, np.int64)[low >> 2]
    depth_bits = (keys[covered] >> np.uint64(32)).astype(np.uint32)
    bad = np.nonzero((face != ref.triangle[covered]) | (depth_bits != ref.depth[covered].view(np.uint32))
                     | ((low & 3) != ref.fan[covered]))[0]
    if len(bad):
        i = bad[0]
        ref_bits = ref.depth[covered][i].view(np.uint32)
        raise AssertionError(f"{len(bad)} of {int(covered.sum())} keys differ; first at (row, col) "
                             f"{tuple(np.argwhere(covered)[i])}: face {face[i]} depth bits {depth_bits[i]:#x} "
                             f"fan {low[i] & 3}, reference face {ref.triangle[covered][i]} depth bits "
                             f"{ref_bits:#x} fan {ref.fan[covered][i]}")
    return ref


def pixel_prep(tris_xy, n, z=None, size=None, two_sided=True):
    """Triangles given in screen pixels (x right, y down) over an n x n pixel camera."""
    tri = np.asarray(tris_xy, np.float64).reshape(-1, 3, 2)
    v = np.stack([tri[..., 0], n - tri[..., 1], np.zeros(tri.shape[:2]) if z is None else z], -1).reshape(-1, 3)
    f = np.arange(len(v)).reshape(-1, 3)
    return X.build(v, f, normals=np.tile([0.0, 0.0, 1.0], (len(v), 1)), two_sided=two_sided, **X.pixel_camera(n))


def test_every_box_width_and_chunk(renderer):
    """Triangles whose boxes are 1..16 pixels wide and 1..16 tall: every mask stride, one to eight chunks."""
    n = 160
    rng = np.random.default_rng(21)
    tris = []
    for w in range(1, 17):
        for h in (1, 3, 5, 9, 15, 16):
            x0, y0 = 10.0 * (w - 1) + 0.3, 26.0 * (h // 4) + 0.2
            # a right triangle filling about half of its w x h box, and its mirror in the other half
            tris.append([(x0, y0), (x0 + w - 0.05, y0), (x0, y0 + h - 0.05)])
            tris.append([(x0 + w - 0.05, y0), (x0 + w - 0.05, y0 + h - 0.05), (x0, y0 + h - 0.05)])
    tri = np.asarray(tris) + rng.uniform(0, 0.01, (len(tris), 3, 2))
    z = rng.uniform(-5, 5, tri.shape[:2])
    assert_keys_match_reference(renderer, pixel_prep(tri, n, z), min_covered=4000)


def test_edges_through_pixel_centres_and_the_small_limit(renderer):
    """Vertices on pixel centres (ties on every edge), boxes of 15 and 16 pixels either side of SMALL_BOX."""
    n = 96
    tris = []
    for k, s in enumerate((1, 2, 4, 7, 8, 14, 15, 16)):
        x0, y0 = 0.5 + 12 * (k % 4), 0.5 + 40 * (k // 4)
        tris += [[(x0, y0), (x0 + s, y0), (x0 + s, y0 + s)], [(x0, y0), (x0 + s, y0 + s), (x0, y0 + s)]]
    tris += [[(60.5, 2.5), (75.5, 2.5), (60.5, 17.5)], [(75.5, 2.5), (75.5, 17.5), (60.5, 17.5)],
             [(60.5, 40.5), (76.5, 40.5), (60.5, 56.5)], [(76.5, 40.5), (76.5, 56.5), (60.5, 56.5)]]
    assert_keys_match_reference(renderer, pixel_prep(tris, n), min_covered=700)


def test_tiny_triangles_with_depth_ties(renderer):
    """20,000 triangles of under 3 px over a 64 x 64 image, few depths: many ties, lower index wins."""
    n = 64
    rng = np.random.default_rng(8)
    c = rng.uniform(0, n, (20000, 1, 2))
    tri = c + rng.uniform(-1.4, 1.4, (20000, 3, 2))
    z = np.repeat(rng.integers(-3, 3, (20000, 1)).astype(np.float64) / 2, 3, axis=1)
    assert_keys_match_reference(renderer, pixel_prep(tri, n, z), min_covered=3500)


def test_needles_slivers_and_long_triangles_off_the_image(renderer):
    """Needles 1/1000 px wide, fans of slivers, and triangles hundreds of pixels long crossing a corner."""
    n = 80
    rng = np.random.default_rng(13)
    tris = []
    for k in range(16):
        y = 1.3 + 4.9 * k
        tris.append([(0.5, y), (n - 0.7, y + 0.37), (0.5, y + 10.0 ** -(3 - k / 5))])
    centre = np.array([40.25, 40.125])
    ang = np.linspace(0, 2 * np.pi, 121)
    for k in range(120):
        tris.append([centre, centre + 9 * np.array([np.cos(ang[k]), np.sin(ang[k])]),
                     centre + 9 * np.array([np.cos(ang[k + 1]), np.sin(ang[k + 1])])])
    # long thin triangles from far outside whose visible part is a box of a few pixels: their own
    # extent needs int64 edge functions, their box is small
    for k in range(40):
        tip = rng.uniform([0.2, 0.2], [6.0, 6.0])
        far = tip - rng.uniform(300, 3000, 2)
        tris.append([tuple(far), tuple(tip), tuple(far + rng.uniform(5, 60, 2))])
        tip2 = np.array([n, n]) - rng.uniform([0.2, 0.2], [6.0, 6.0])
        far2 = tip2 + rng.uniform(300, 3000, 2)
        tris.append([tuple(tip2), tuple(far2), tuple(far2 + rng.uniform(5, 60, 2))])
    tri = np.asarray(tris)
    z = rng.uniform(-5, 5, tri.shape[:2])
    assert_keys_match_reference(renderer, pixel_prep(tri, n, z), min_covered=300)


@pytest.mark.parametrize("name", ["subpixel", "needles_slivers", "huge_1e5", "huge_1e7", "huge_3e38",
                                  "near_plane_crossing", "depth_ratio_1e6", "coincident"])
def test_extreme_cases(renderer, name):
    """The extreme catalogue's coverage and magnitude cases (guard band, near plane, huge offset).

    Not offset_1e7: there the reference's clip positions (world positions
    times one matrix) and the GPU's (eye-relative positions) round apart,
    which moves a depth by an ulp before any rasterizing.
    """
    prep = X.case(name).make(48)
    assert_keys_match_reference(renderer, prep, min_covered=20)


@pytest.mark.parametrize("name", ["spot.obj", "teapot.obj"])
def test_real_meshes_keys_and_colours(renderer, name):
    """Real meshes, Phong: every key as the reference's, and the colours within an 8-bit step of it."""
    scene = Scene.from_dict({"image": {"width": 200, "height": 150}, "object": [{"mesh": str(MESHES / name)}]},
                            source=name).replace(mode="phong")
    prep = prepare(scene)
    ref = assert_keys_match_reference(renderer, prep, min_covered=4000)
    compare(renderer.render(prep), ref, max_coverage_mismatch=0, name=f"facet_{name}")


def test_100k_triangle_mesh(renderer):
    """A 100,000-triangle sphere of triangles about a pixel across: most cover no pixel centre or one."""
    scene = Scene.from_dict({"image": {"width": 180, "height": 160},
                             "camera": {"eye": [0.0, 0.3, 2.7]},
                             "object": [{"primitive": "uv_sphere", "rings": 158, "segments": 320}]},
                            source="sphere")
    prep = prepare(scene.replace(mode="gouraud"))
    assert len(prep.faces) >= 100000
    ref = assert_keys_match_reference(renderer, prep, min_covered=8000)
    compare(renderer.render(prep), ref, max_coverage_mismatch=0, name="facet_100k")


@pytest.fixture(scope="module")
def int64_only():
    """Every small triangle rasterized in int64 (raster_small without its NARROW form)."""
    from polyshade.render.renderer import Renderer

    r = Renderer(validation=True, shader_defines={"NARROW_RASTER": 0})
    yield r
    r.close()


def test_narrow_form_gives_the_int64_keys(renderer, int64_only):
    """raster_small's int32 form (triangles under 64 px: facet.comp NARROW_EXTENT) gives every key the int64
    form gives, and the reference's: small triangles of every box width, and, at the image's corner, triangles
    whose extent is just under and just over 64 px (52 px off the image) cut to boxes of 12 px, whose edge
    functions reach 2^28 in 1/256 px, next to long ones from 3000 px away (int64 only)."""
    n = 64
    rng = np.random.default_rng(29)
    tris = []
    for w in range(1, 17):
        x0, y0 = 3.0 * w + 0.3, 20.0 + (w % 3) * 12.0 + 0.2
        tris.append([(x0, y0), (x0 + w - 0.05, y0), (x0, y0 + 9.95)])
    for ext in (63.9, 64.1):  # either side of NARROW_EXTENT; 12 px of each lie on the image
        tris.append([(12.0 - ext, 11.7), (11.9, 11.5), (11.6, 12.0 - ext)])
        tris.append([(n - 12.0 + ext, n - 11.7), (n - 11.9, n - 11.5), (n - 11.6, n - 12.0 + ext)])
    for k in range(4):  # wedges whose apex lies in the top-right corner and whose far side is 3000 px off
        tip = np.array([n - 7.0, 7.0]) + rng.uniform(-1.5, 1.5, 2)
        tris.append([tuple(tip), (n + 3000.0, -2500.0 + 100 * k), (n + 2500.0 + 100 * k, -3000.0)])
    tri = np.asarray(tris)
    z = rng.uniform(-5, 5, tri.shape[:2])
    prep = pixel_prep(tri, n, z)
    ref = assert_keys_match_reference(renderer, prep, min_covered=400)
    assert (ref.triangle >= len(tri) - 4).sum() >= 10, "the far wedges cover too little of the corner"
    assert ((ref.triangle >= 16) & (ref.triangle < 20)).sum() >= 100, "the 64 px triangles cover too little"
    if renderer.rasterizer == "atomic":  # the tiled rasterizer has no raster_small
        assert np.array_equal(gpu_keys(renderer, prep), gpu_keys(int64_only, prep))

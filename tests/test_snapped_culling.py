"""The facet pass's culling from snapped vertex records.

The vertex pass records each vertex's screen position snapped to 1/256 px,
or its outcode where it has none inside the near and far planes and the
guard band (glsl/include/vertex_codes.glsl), and the facet pass culls from
those records, leaving to the float64 determinant only the triangles whose
facing a bound does not settle (glsl/passes/facet.comp cull_snapped,
docs/rasterization.md "Culling from snapped vertices"). It may not change
a bit. Here:

- the records as read back from the GPU, against the definition computed
  in numpy from the GPU's own clip positions;
- the bound itself, in exact rational arithmetic: wherever it settles a
  triangle, the float64 determinant (evaluated in three orders) is not zero
  and has the sign opposite to the snapped area;
- scenes built to sit on the bound (slivers whose snapping flips their
  orientation, needles from the guard band's edge, sub-snap slivers), every
  clipping category (beyond one plane, beyond the guard band, across near
  and far, behind the eye) and real meshes: every visibility key against
  the float64 reference and every colour byte against the float64-only
  culling (POLYSHADE_SNAPPED_VERTICES=0), in chunks and bands, with both
  rasterizers.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from polyshade import Renderer
from polyshade.gpu import layouts as L
from polyshade.scene.format import Scene
from polyshade.scene.prepare import prepare
from polyshade.science import extremes as X
from rasterizers import Rasterizing, renderer  # noqa: F401  (the image tests over both rasterizers)
from switched import switched
from test_facet_raster import assert_keys_match_reference, pixel_prep

MESHES = Path(__file__).resolve().parent / "meshes"
GUARD_PX = 2097152.0  # the guard band's half-width (docs/rasterization.md)
UNIT = 256  # snapped units a pixel


exact_renderer = switched("exact_renderer", {"POLYSHADE_SNAPPED_VERTICES": 0},
                          "Culling from the float64 clip positions only, the baseline the snapped culling must equal.")


@pytest.fixture
def exact(exact_renderer, renderer):
    """The baseline, drawing with the rasterizer of this test's ``renderer``."""
    return Rasterizing(exact_renderer, renderer.rasterizer)


def draw_count(renderer, prep, **kw) -> int:
    """The draw list's length after a frame (one chunk, one band)."""
    backend = renderer.upload(prep, **kw)
    backend.run_band(0)
    return int(backend.chunk_list[0].buffers["counters"].array(L.COUNTERS, 1)[0]["draw_count"])


def same_as_exact(renderer, exact, prep, min_covered):
    """Keys against the reference, then colours and visibility byte for byte against the float64 culling."""
    assert_keys_match_reference(renderer, prep, min_covered)
    a, b = renderer.render(prep), exact.render(prep)
    assert np.array_equal(a.visibility, b.visibility)
    assert a.color.tobytes() == b.color.tobytes()
    return a


# --- the scenes ----------------------------------------------------------------------------------

def flipping_slivers(n=96):
    """Slivers a pixel row long whose snapping flips their orientation, in both windings.

    a on a pixel centre, b = a + (L, 0.45 unit), c = a + (2L, 0.55 unit): the
    exact doubled area is L (0.55 - 0.9) unit px < 0, but b snaps onto a's
    row and c one unit below it, so the snapped area is +256 L units^2. The
    pixel centres on the edge ab are covered where it is a top edge: so the
    facing the cull must use (that of the unsnapped corners, as the
    reference's) and the snapped area's disagree on triangles that draw.
    Mirrored copies (offsets negated) and the opposite winding of each.
    """
    u = 1.0 / UNIT
    tris = []
    for k in range(40):
        x0, y0 = 2.5 + (k % 4) * 23.0, 2.5 + (k // 4) * 9.0
        length = 5.0 + (k % 7)
        for sy in (1.0, -1.0):
            a, b, c = (x0, y0 + (4.0 if sy < 0 else 0.0)), None, None
            b = (a[0] + length, a[1] + sy * 0.45 * u)
            c = (a[0] + 2 * length, a[1] + sy * 0.55 * u)
            tris += [[a, b, c], [a, c, b]]
    return np.asarray(tris)


def bound_slivers(n=96, seed=5):
    """Thin triangles whose snapped area lies within a factor 4 of the bound, and sub-snap ones."""
    rng = np.random.default_rng(seed)
    tris = []
    for k in range(400):
        x0 = rng.uniform(1, n - 30)
        y0 = np.floor(rng.uniform(1, n - 2)) + 0.5  # the base on a row of pixel centres
        length = rng.uniform(2, 25)
        # the bound is about 2 (3 L) + 64 units^2 for the apex above the base's middle: h = 6 L / (256 L) px
        h = rng.uniform(0.1, 4.0) * (6.0 * length * UNIT + 64.0) / (UNIT * UNIT * length)
        if k % 5 == 0:
            h = rng.uniform(0.05, 0.45) / UNIT  # snaps onto the base: zero snapped area
        apex = (x0 + length * rng.uniform(0.2, 0.8), y0 + h * rng.choice([-1.0, 1.0]))
        tri = [(x0, y0), (x0 + length, y0 + rng.uniform(-1, 1) / UNIT), apex]
        tris.append(tri if k % 2 else tri[::-1])
    return np.asarray(tris)


def guard_needles(n=64, seed=11):
    """Needles from near the guard band's edge (2^21 px) to the image: the bound's M^2 / 2^40 term.

    Each runs along a row or column of pixel centres from a tip on one, so
    that the centres on its long edge are covered where that edge is a top or
    left one; the far end is 1/1000 to 3 px wide, a million pixels away.
    """
    rng = np.random.default_rng(seed)
    tris = []
    for k in range(64):
        tip = np.floor(rng.uniform(2, n - 2, 2)) + 0.5
        axis = np.array([[1.0, 0.0], [0.0, 1.0]][k % 2]) * (1.0 if (k // 2) % 2 else -1.0)
        reach = rng.uniform(0.3, 0.99) * GUARD_PX  # within the guard band: a plain vertex
        far = tip + reach * axis
        side = axis[::-1] * 10.0 ** rng.uniform(-3, 0.5) * (1.0 if (k // 4) % 2 else -1.0)
        t = [tuple(tip), tuple(far), tuple(far + side)]
        tris.append(t if (k // 8) % 2 else t[::-1])
    return np.asarray(tris)


def clip_categories(n=64):
    """Every way a vertex is not plain, and the triangles made of them (pixel camera: z in (-10, 9) visible)."""
    g = 1.5 * GUARD_PX
    tris, z = [], []
    def add(t, depth):  # in both windings: faces 2 k and 2 k + 1 of the k-th
        tris.extend([t, t[::-1]])
        z.extend([depth, depth[::-1]])
    # all three beyond one guard side, or beyond the same image side within the guard band, or mixed
    add([(-g, 10.0), (-g, 50.0), (-g - 5.0, 30.0)], [0, 0, 0])
    add([(-g, 10.0), (-g, 50.0), (-100.0, 30.0)], [0, 0, 0])      # two beyond the guard, one plain: left of all
    add([(n + 200.0, 10.0), (n + 300.0, 50.0), (n + g, 30.0)], [0, 0, 0])
    add([(10.0, -g), (50.0, -g), (30.0, -200.0)], [0, 0, 0])
    # spanning the image from beyond the guard band on several sides: the clip pass draws them
    add([(-g, -g), (g, 20.5), (20.5, g)], [1.0, 1.0, 1.0])
    add([(n + g, n + g), (-g, 40.3 + g), (40.7 + g, -g)], [1.5, 1.5, 1.5])  # x + y > 40.5 or so
    # across the far plane (z = -10), and wholly beyond it; across the near plane (z = 9)
    add([(5.0, 5.0), (60.0, 8.0), (30.0, 60.0)], [2.0, -30.0, 2.0])
    add([(5.0, 5.0), (60.0, 8.0), (30.0, 60.0)], [-11.0, -30.0, -12.0])
    add([(3.0, 40.0), (50.0, 44.0), (20.0, 62.0)], [1.5, 20.0, 1.5])
    add([(3.0, 40.0), (50.0, 44.0), (20.0, 62.0)], [9.5, 20.0, 12.0])
    return np.asarray(tris), np.asarray(z, np.float64)


def sphere_100k():
    scene = Scene.from_dict({"image": {"width": 120, "height": 100}, "camera": {"eye": [0.0, 0.3, 2.7]},
                             "object": [{"primitive": "uv_sphere", "rings": 158, "segments": 320}]},
                            source="sphere")
    return prepare(scene.replace(mode="gouraud"))


def mesh(name, **obj):
    scene = Scene.from_dict({"image": {"width": 160, "height": 120},
                             "object": [{"mesh": str(MESHES / name), **obj}]}, source=name)
    return prepare(scene.replace(mode="phong"))


# --- the records ---------------------------------------------------------------------------------

def expected_records(clip: np.ndarray, size) -> np.ndarray:
    """(V, 2) uint32 records of docs/rasterization.md from (V, 4) float64 clip positions, in numpy."""
    x, y, zc, w = clip.T
    with np.errstate(all="ignore"):
        code = ((x < -w) * 1 | (x > w) * 2 | (y < -w) * 4 | (y > w) * 8 | (zc < -w) * 16 | (zc > w) * 32)
        plain = np.isfinite(clip).all(axis=1) & (w > 0) & (zc + w >= 0) & (w - zc >= 0)
        sx = (x / w * 0.5 + 0.5) * size[0]
        sy = (0.5 - y / w * 0.5) * size[1]
        plain &= (np.abs(sx - 0.5 * size[0]) <= GUARD_PX) & (np.abs(sy - 0.5 * size[1]) <= GUARD_PX)
        snapped = np.stack([np.floor(sx * UNIT + 0.5), np.floor(sy * UNIT + 0.5)], 1)
    out = np.empty((len(clip), 2), np.uint32)
    out[:, 0], out[:, 1] = 0x80000000, code.astype(np.uint32)
    out[plain] = snapped[plain].astype(np.int64).astype(np.uint32)  # two's complement, as ivec2 -> uvec2
    return out


def test_vertex_records_read_back():
    """Every vertex's record as the definition gives it: plain, beyond the guard, near, far, behind the eye."""
    rng = np.random.default_rng(3)
    v = np.concatenate([rng.uniform(-1.5, 1.5, (300, 3)),            # mostly on the image, some off it
                        rng.uniform(-4e6, 4e6, (60, 3)) * [1, 1, 0] + [0, 0, -1],  # past the guard band
                        rng.uniform(-1, 1, (60, 3)) * [1, 1, 0] + [0, 0, 2.95],    # nearer than near
                        rng.uniform(-1, 1, (60, 3)) * [1, 1, 0] + [0, 0, -120.0],  # beyond far
                        rng.uniform(-1, 1, (60, 3)) * [1, 1, 0] + [0, 0, 5.0]])    # behind the eye
    f = np.arange(len(v)).reshape(-1, 3)
    prep = X.build(v, f, size=(70, 50), eye=(0.0, 0.0, 3.0), near=0.1, far=100.0, two_sided=True)
    r = Renderer(validation=True)
    try:
        backend = r.upload(prep)
        backend.run_band(0)
        bufs = backend.chunk_list[0].buffers
        nv = len(v)
        clip = bufs["clip"].array(np.float64, 4 * nv).reshape(nv, 4).copy()
        got = bufs["snapped_vertices"].array(np.uint32, 2 * nv).reshape(nv, 2).copy()
    finally:
        r.close()
    want = expected_records(clip, (70, 50))
    plain = want[:, 0] != 0x80000000
    # every kind of vertex is there, and on the image too
    assert plain.sum() >= 250 and (~plain).sum() >= 200
    assert (want[~plain, 1] & 48).any() and (want[~plain, 1] & 15).any()
    bad = np.nonzero((got != want).any(axis=1))[0]
    assert len(bad) == 0, f"{len(bad)} records differ; first vertex {bad[0]}: {got[bad[0]]} != {want[bad[0]]}"


# --- the bound -----------------------------------------------------------------------------------

def det3(c0, c1, c2, order):
    """det(c0.xyw, c1.xyw, c2.xyw) (the vectors as columns) in float64, expanded in one of three orders."""
    a = np.stack([c0, c1, c2], -1)  # a[..., row, column]; rows x, y, w
    if order == 0:   # along the first row
        return (a[:, 0, 0] * (a[:, 1, 1] * a[:, 2, 2] - a[:, 2, 1] * a[:, 1, 2])
                - a[:, 0, 1] * (a[:, 1, 0] * a[:, 2, 2] - a[:, 2, 0] * a[:, 1, 2])
                + a[:, 0, 2] * (a[:, 1, 0] * a[:, 2, 1] - a[:, 2, 0] * a[:, 1, 1]))
    if order == 1:   # along the first column
        return (a[:, 0, 0] * (a[:, 1, 1] * a[:, 2, 2] - a[:, 1, 2] * a[:, 2, 1])
                - a[:, 1, 0] * (a[:, 0, 1] * a[:, 2, 2] - a[:, 0, 2] * a[:, 2, 1])
                + a[:, 2, 0] * (a[:, 0, 1] * a[:, 1, 2] - a[:, 0, 2] * a[:, 1, 1]))
    # the cross product of two columns dotted with the third
    cr = np.cross(a[:, :, 0], a[:, :, 1])
    return (cr * a[:, :, 2]).sum(-1)


def exact_det(c0, c1, c2) -> int:
    m = [[Fraction(float(c[i])) for c in (c0, c1, c2)] for i in range(3)]
    d = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
         + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    return (d > 0) - (d < 0)


def test_bound_settles_only_the_true_facing():
    """Near-collinear triangles in perspective, corners up to the guard band's edge: wherever the bound
    |E| > 2 (|e1|_1 + |e2|_1) + 64 + M^2 / 2^40 holds (E the snapped doubled area in units^2, e1, e2 its
    edges, M the largest corner offset from the image centre), the exact determinant of the float64 clip
    positions has the sign of -E, and so does every float64 evaluation of it."""
    rng = np.random.default_rng(17)
    n, size = 40000, np.array([1024.0, 768.0])
    w = rng.uniform(0.2, 50.0, (n, 3))
    # screen corners: two random ones (some far out), the third near their line (slivers of every size)
    s0 = rng.uniform(-1, 1, (n, 2)) * np.where(rng.random((n, 1)) < 0.3, 0.9 * GUARD_PX, 600.0) + size / 2
    s1 = s0 + rng.uniform(-1, 1, (n, 2)) * 10.0 ** rng.uniform(-2, 6, (n, 1))
    t = rng.uniform(-0.5, 1.5, (n, 1))
    normal = np.stack([s0[:, 1] - s1[:, 1], s1[:, 0] - s0[:, 0]], 1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-300
    s2 = s0 + t * (s1 - s0) + normal * (10.0 ** rng.uniform(-5, 1, (n, 1)))
    scr = np.stack([s0, s1, s2], 1)
    ndc = np.stack([scr[..., 0] / size[0] * 2 - 1, 1 - scr[..., 1] / size[1] * 2], -1)
    clip = np.concatenate([ndc * w[..., None], rng.uniform(-0.9, 0.9, (n, 3, 1)) * w[..., None], w[..., None]], -1)
    # the GPU's screen positions and snapping (glsl/include/geometry.glsl to_screen, raster.glsl snap)
    sx = (clip[..., 0] / clip[..., 3] * 0.5 + 0.5) * size[0]
    sy = (0.5 - clip[..., 1] / clip[..., 3] * 0.5) * size[1]
    keep = (np.abs(sx - size[0] / 2) <= GUARD_PX).all(1) & (np.abs(sy - size[1] / 2) <= GUARD_PX).all(1)
    a = np.stack([np.floor(sx * UNIT + 0.5), np.floor(sy * UNIT + 0.5)], -1).astype(np.int64)
    e1, e2 = a[:, 1] - a[:, 0], a[:, 2] - a[:, 0]
    area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    spread = np.abs(e1).sum(1) + np.abs(e2).sum(1)
    centre = (size * 128).astype(np.int64)
    m = np.abs(a - centre).max(axis=(1, 2))
    settled = keep & (np.abs(area) > 2 * spread + 64 + ((m * m) >> 40))
    assert settled.sum() > 0.3 * n and (keep & ~settled).sum() > 0.1 * n  # both sides of the bound are tried
    xyw = clip[..., [0, 1, 3]]
    c0, c1, c2 = xyw[:, 0], xyw[:, 1], xyw[:, 2]
    for order in range(3):
        d = det3(c0, c1, c2, order)
        wrong = settled & ~(np.sign(d) == -np.sign(area))
        assert not wrong.any(), f"order {order}: {int(wrong.sum())} settled triangles with the wrong facing"
    # in exact arithmetic, the settled triangles nearest the bound, and the far-out ones
    ratio = np.abs(area) / (2 * spread + 64 + ((m * m) >> 40)).astype(np.float64)
    near = np.nonzero(settled)[0][np.argsort(ratio[settled])[:300]]
    far_out = np.nonzero(settled & (m > 0.5 * GUARD_PX * UNIT))[0][:200]
    assert len(far_out) >= 50 and ratio[near].max() < 1.5
    for i in np.concatenate([near, far_out]):
        assert exact_det(c0[i], c1[i], c2[i]) == -np.sign(area[i]), i


# --- the images ----------------------------------------------------------------------------------

@pytest.mark.parametrize("two_sided", [False, True])
def test_flipping_slivers(renderer, exact, two_sided):
    n = 96
    tri = flipping_slivers(n)
    # the scene does what it says: the snapped and exact orientations disagree on triangles that draw
    s = tri * UNIT
    exact_area = ((s[:, 1, 0] - s[:, 0, 0]) * (s[:, 2, 1] - s[:, 0, 1])
                  - (s[:, 1, 1] - s[:, 0, 1]) * (s[:, 2, 0] - s[:, 0, 0]))
    a = np.floor(s + 0.5)
    snapped_area = ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1])
                    - (a[:, 1, 1] - a[:, 0, 1]) * (a[:, 2, 0] - a[:, 0, 0]))
    assert (np.sign(exact_area) == -np.sign(snapped_area)).all()
    prep = pixel_prep(tri, n, z=np.random.default_rng(1).uniform(-5, 5, tri.shape[:2]), two_sided=two_sided)
    frame = same_as_exact(renderer, exact, prep, min_covered=150)
    drawn = np.unique(frame.visibility[frame.visibility >= 0])
    assert len(drawn) >= 30  # slivers of both mirror images and windings draw
    if not two_sided:
        # the facing of these is the determinant's to decide: the draw list holds triangles the
        # float64 culling dropped, and the draw variant drops them
        assert draw_count(renderer, prep) > draw_count(exact, prep)


@pytest.mark.parametrize("two_sided", [False, True])
def test_slivers_near_the_bound(renderer, exact, two_sided):
    n = 96
    tri = bound_slivers(n)
    prep = pixel_prep(tri, n, z=np.random.default_rng(2).uniform(-5, 5, tri.shape[:2]), two_sided=two_sided)
    same_as_exact(renderer, exact, prep, min_covered=400)


def test_needles_from_the_guard_band(renderer, exact):
    n = 64
    tri = guard_needles(n)
    for two_sided in (False, True):
        prep = pixel_prep(tri, n, z=np.random.default_rng(4).uniform(-5, 5, tri.shape[:2]), two_sided=two_sided)
        same_as_exact(renderer, exact, prep, min_covered=100)


def test_every_clipping_category(renderer, exact):
    n = 64
    tri, z = clip_categories(n)
    for two_sided in (False, True):
        prep = pixel_prep(tri, n, z=z, two_sided=two_sided)
        frame = same_as_exact(renderer, exact, prep, min_covered=1000)
        # the triangles beyond one plane draw nothing; the spanning ones draw
        ids = set(np.unique(frame.visibility[frame.visibility >= 0]).tolist())
        assert not ids & {0, 1, 2, 3, 4, 5, 6, 7, 14, 15}, ids
        assert {8, 9} & ids and {10, 11} & ids and {12, 13} & ids


@pytest.mark.parametrize("name", ["near_plane_crossing", "behind_eye", "w_near_zero", "huge_1e7", "huge_3e38",
                                  "inside_mesh_two_sided", "inside_mesh_culled", "subpixel", "needles_slivers",
                                  "zero_area"])
def test_extreme_catalogue(renderer, exact, name):
    prep = X.case(name).make(40)
    a, b = renderer.render(prep), exact.render(prep)
    assert np.array_equal(a.visibility, b.visibility) and a.color.tobytes() == b.color.tobytes()
    # the cases that draw nothing (w_near_zero: a sliver of nothing at this size) as much as the others
    assert_keys_match_reference(renderer, prep, min_covered=0 if name in ("w_near_zero", "inside_mesh_culled")
                                else 10)


def test_real_meshes_in_chunks_and_bands(renderer, exact):
    for prep in (mesh("spot.obj"), mesh("teapot.obj", cull="none", rotate=[20.0, 30.0, 0.0]), sphere_100k()):
        same_as_exact(renderer, exact, prep, min_covered=2000)
        kw = dict(max_chunk_faces=len(prep.faces) // 3 + 5, max_band_rows=37)
        a, b = renderer.render(prep, **kw), exact.render(prep, **kw)
        assert a.chunks >= 3 and a.bands >= 3
        assert np.array_equal(a.visibility, b.visibility) and a.color.tobytes() == b.color.tobytes()


def test_orthographic_and_perspective_spheres(renderer, exact):
    for prep in (X.sphere_scene(64), X.build(*X.icosphere(5), size=(64, 48), ortho_height=2.5, two_sided=False)):
        same_as_exact(renderer, exact, prep, min_covered=800)


def test_no_records_without_the_switch(renderer, exact):
    """POLYSHADE_SNAPPED_VERTICES=0 makes no record buffer and binds none; the default makes one of 8 bytes a
    vertex, bound to the vertex and facet passes only."""
    prep = mesh("spot.obj")
    off = exact.upload(prep)
    assert "snapped_vertices" not in off.chunk_list[0].buffers
    assert not any("snapped_vertices" in binds for binds in off._pass_binds.values())
    on = renderer.upload(prep)
    assert on.chunk_list[0].buffers["snapped_vertices"].size == max(16, 8 * len(prep.positions))
    assert sorted(k for k, binds in on._pass_binds.items() if "snapped_vertices" in binds) == ["facet", "vertex"]


def test_records_from_storage_buffers(exact_renderer):
    """The facet pass's storage-buffer reads of the records (no texel buffers), the same bits."""
    r = Renderer(validation=True, shader_defines={"POLYSHADE_NO_TEXEL_READS": 1})
    try:
        for prep in (pixel_prep(flipping_slivers(96), 96, two_sided=False), mesh("spot.obj")):
            backend = r.upload(prep)
            assert not backend.facet_texel_reads and "snapped_vertices" in backend.chunk_list[0].buffers
            assert_keys_match_reference(r, prep, min_covered=100)
            a, b = r.render(prep), exact_renderer.render(prep)
            assert np.array_equal(a.visibility, b.visibility) and a.color.tobytes() == b.color.tobytes()
    finally:
        r.close()

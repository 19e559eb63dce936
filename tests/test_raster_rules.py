"""The rasterization rules of docs/scene-format.md / docs/rasterization.md on the GPU.

Most scenes here use a "pixel camera": an orthographic camera over a W x H
image with vertical extent H, centred on (W/2, H/2), so that world x is the
screen x in pixels and world y = H - screen y (row 0 at the top). Triangles
are given in screen coordinates; dyadic coordinates such as 2.5 are exact
through the whole pipeline, so edges can be placed exactly through pixel
centres (i + 0.5, j + 0.5).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from imagecheck import compare, interior_mask
from polyshade.science import reference
from polyshade.scene.prepare import prepare
from polyshade.render.renderer import Renderer
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from rasterizers import renderer  # noqa: F401  (every test over both rasterizers)
from objfiles import write_obj

MAT = Material(color=(0.8, 0.3, 0.2), ka=0.2, kd=0.7, ks=0.3, shininess=16.0)


def pixel_scene(tmp_path, triangles_xy, width, height, name="tris.obj", cull="none", z=None):
    """A scene of triangles given in screen pixels (x right, y down) at world z (default 0)."""
    tri = np.asarray(triangles_xy, np.float64).reshape(-1, 3, 2)
    zz = np.zeros(tri.shape[:2]) if z is None else np.broadcast_to(np.asarray(z, np.float64), tri.shape[:2])
    verts = np.stack([tri[..., 0], height - tri[..., 1], zz], axis=-1).reshape(-1, 3)
    faces = np.arange(len(verts)).reshape(-1, 3)
    path = write_obj(tmp_path / name, verts, faces)
    return Scene(
        image=Image(width=width, height=height),
        camera=Camera(type="orthographic", eye=(width / 2, height / 2, 10.0), target=(width / 2, height / 2, 0.0),
                      height=float(height), near=1.0, far=20.0),
        lights=[Light(type="directional", direction=(-0.3, -0.2, -1.0))],
        objects=[Object(mesh=path, cull=cull, material=MAT)],
    )


def parse_map(text):
    """ASCII map -> (H, W) int64: digits are triangle ids, '.' is background (-1)."""
    rows = [r.strip() for r in text.strip().splitlines()]
    return np.array([[-1 if ch == "." else int(ch) for ch in r] for r in rows], np.int64)


# ---------------------------------------------------------------------------
# the top-left rule, hand-computed
# ---------------------------------------------------------------------------


def test_top_left_rule_square_with_diagonal(renderer, tmp_path):
    # Square x in [2.5, 6.5], y in [3.5, 7.5] (screen), split by the diagonal
    # (2.5, 3.5) -> (6.5, 7.5), which runs through the centres of (col 2,row 3),
    # (3,4), (4,5), (5,6). Face 0 (upper right): top edge y = 3.5 is a top edge
    # (included: row 3), x = 6.5 its right edge (excluded: col 6), the diagonal
    # its left edge (included). Face 1 (lower left): x = 2.5 a left edge
    # (included: col 2), y = 7.5 its bottom edge (excluded: row 7), the
    # diagonal its right edge (excluded).
    tris = [[(2.5, 3.5), (6.5, 3.5), (6.5, 7.5)], [(2.5, 3.5), (6.5, 7.5), (2.5, 7.5)]]
    expected = parse_map("""
        ..........
        ..........
        ..........
        ..0000....
        ..1000....
        ..1100....
        ..1110....
        ..........
        ..........
        ..........
    """)
    scene = pixel_scene(tmp_path, tris, 10, 10)
    f = renderer.render(scene, mode="flat")
    np.testing.assert_array_equal(f.visibility, expected)
    np.testing.assert_array_equal(reference.render(prepare(scene.replace(mode="flat"))).triangle, expected)


def test_top_left_rule_diamond(renderer, tmp_path):
    # Four triangles around C = (5.5, 5.5) with N = (5.5, 1.5), E = (9.5, 5.5),
    # S = (5.5, 9.5), W = (1.5, 5.5): 0 = (C, N, E), 1 = (C, E, S),
    # 2 = (C, S, W), 3 = (C, W, N). All eight edges run through pixel centres.
    # Shared edges: C-N (vertical) is the left edge of 0 -> 0; C-S the left
    # edge of 1 -> 1; C-W (horizontal) the top edge of 2 -> 2; C-E the top
    # edge of 1 -> 1; C itself is on a top and a left edge of 1 only -> 1.
    # Outer edges: N-E and E-S are right edges (excluded), S-W and W-N are
    # left edges (included); of the corners only W (top edge C-W and left
    # edge S-W of triangle 2) is covered. 32 pixels = the diamond's area.
    C, N, E, S, W = (5.5, 5.5), (5.5, 1.5), (9.5, 5.5), (5.5, 9.5), (1.5, 5.5)
    tris = [[C, N, E], [C, E, S], [C, S, W], [C, W, N]]
    expected = parse_map("""
        ...........
        ...........
        ....30.....
        ...3300....
        ..333000...
        .22221111..
        ..222111...
        ...2211....
        ....21.....
        ...........
        ...........
    """)
    assert (expected >= 0).sum() == 32
    scene = pixel_scene(tmp_path, tris, 11, 11)
    for mode in ("flat", "phong"):
        f = renderer.render(scene, mode=mode)
        np.testing.assert_array_equal(f.visibility, expected)
    np.testing.assert_array_equal(reference.render(prepare(scene.replace(mode="flat"))).triangle, expected)


# ---------------------------------------------------------------------------
# the top-left rule on triangles past the small-triangle limit (16 px boxes:
# drawn by passes/raster_large.comp, not the facet pass)
# ---------------------------------------------------------------------------


def test_top_left_rule_large_square_with_diagonal(renderer, tmp_path):
    # The 4 x 4 square of test_top_left_rule_square_with_diagonal at 18 x 18:
    # x in [2.5, 20.5], y in [2.5, 20.5], diagonal (2.5, 2.5) -> (20.5, 20.5)
    # through the centres of (k, k), k = 2..19. Face 0 (upper right) keeps its
    # top edge (row 2) and the diagonal (its left edge), loses x = 20.5 (right
    # edge: col 20); face 1 keeps x = 2.5 (left edge: col 2), loses y = 20.5
    # (bottom: row 20) and the diagonal (its right edge). 18 x 18 = 324 pixels:
    # 171 = 18 * 19 / 2 for face 0, 153 = 17 * 18 / 2 for face 1.
    tris = [[(2.5, 2.5), (20.5, 2.5), (20.5, 20.5)], [(2.5, 2.5), (20.5, 20.5), (2.5, 20.5)]]
    expected = parse_map("""
        .......................
        .......................
        ..000000000000000000...
        ..100000000000000000...
        ..110000000000000000...
        ..111000000000000000...
        ..111100000000000000...
        ..111110000000000000...
        ..111111000000000000...
        ..111111100000000000...
        ..111111110000000000...
        ..111111111000000000...
        ..111111111100000000...
        ..111111111110000000...
        ..111111111111000000...
        ..111111111111100000...
        ..111111111111110000...
        ..111111111111111000...
        ..111111111111111100...
        ..111111111111111110...
        .......................
        .......................
        .......................
    """)
    assert (expected == 0).sum() == 171 and (expected == 1).sum() == 153
    scene = pixel_scene(tmp_path, tris, 23, 23)
    for mode in ("flat", "phong"):
        np.testing.assert_array_equal(renderer.render(scene, mode=mode).visibility, expected)


def test_top_left_rule_large_diamond(renderer, tmp_path):
    # test_top_left_rule_diamond with radius 17 instead of 4: C = (17.5, 17.5),
    # N = (17.5, 0.5), E = (34.5, 17.5), S = (17.5, 34.5), W = (0.5, 17.5);
    # 0 = (C, N, E), 1 = (C, E, S), 2 = (C, S, W), 3 = (C, W, N), each box 17 px.
    # The same rules settle the same edges: C-N to 0, C-S and C-E to 1, C-W to
    # 2, C to 1, of the outer corners only W (to 2). 2 * 17^2 = 578 pixels,
    # the diamond's area.
    C, N, E, S, W = (17.5, 17.5), (17.5, 0.5), (34.5, 17.5), (17.5, 34.5), (0.5, 17.5)
    tris = [[C, N, E], [C, E, S], [C, S, W], [C, W, N]]
    expected = parse_map("""
        ....................................
        ................30..................
        ...............3300.................
        ..............333000................
        .............33330000...............
        ............3333300000..............
        ...........333333000000.............
        ..........33333330000000............
        .........3333333300000000...........
        ........333333333000000000..........
        .......33333333330000000000.........
        ......3333333333300000000000........
        .....333333333333000000000000.......
        ....33333333333330000000000000......
        ...3333333333333300000000000000.....
        ..333333333333333000000000000000....
        .33333333333333330000000000000000...
        2222222222222222211111111111111111..
        .22222222222222221111111111111111...
        ..222222222222222111111111111111....
        ...2222222222222211111111111111.....
        ....22222222222221111111111111......
        .....222222222222111111111111.......
        ......2222222222211111111111........
        .......22222222221111111111.........
        ........222222222111111111..........
        .........2222222211111111...........
        ..........22222221111111............
        ...........222222111111.............
        ............2222211111..............
        .............22221111...............
        ..............222111................
        ...............2211.................
        ................21..................
        ....................................
        ....................................
    """)
    assert (expected >= 0).sum() == 578
    assert expected[17, 17] == 1 and expected[17, 0] == 2 and expected[0, 17] == -1 and expected[17, 34] == -1
    scene = pixel_scene(tmp_path, tris, 36, 36)
    for mode in ("flat", "phong"):
        np.testing.assert_array_equal(renderer.render(scene, mode=mode).visibility, expected)


# ---------------------------------------------------------------------------
# watertightness
# ---------------------------------------------------------------------------


def jittered_grid(n, lo, hi, rng, rotate_deg=0.0, centre=(64.0, 64.0)):
    """(n+1)^2 grid over [lo, hi]^2 with jittered interior vertices, random diagonals; triangles (T, 3, 2)."""
    t = np.linspace(lo, hi, n + 1)
    X, Y = np.meshgrid(t, t)
    step = (hi - lo) / n
    jit = rng.uniform(-0.35, 0.35, (2, n + 1, n + 1)) * step
    jit[:, [0, -1], :] = 0.0
    jit[:, :, [0, -1]] = 0.0
    P = np.stack([X + jit[0], Y + jit[1]], axis=-1)
    a = math.radians(rotate_deg)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    P = (P - centre) @ rot.T + centre
    tris = []
    for j in range(n):
        for i in range(n):
            p00, p10, p01, p11 = P[j, i], P[j, i + 1], P[j + 1, i], P[j + 1, i + 1]
            if rng.random() < 0.5:
                tris += [[p00, p10, p11], [p00, p11, p01]]
            else:
                tris += [[p00, p10, p01], [p10, p11, p01]]
    return np.array(tris), rot


def test_watertight_jittered_grid(renderer, tmp_path):
    # 71 x 71 quads = 10,082 triangles (most smaller than a pixel) over the
    # square [4.3, 123.7]^2 of a 128 x 128 image: every pixel centre inside
    # the square must be covered (no cracks), none outside it.
    rng = np.random.default_rng(1)
    tris, _ = jittered_grid(71, 4.3, 123.7, rng)
    assert len(tris) >= 10_000
    scene = pixel_scene(tmp_path, tris, 128, 128).replace(mode="flat")
    f = renderer.render(scene)
    c = np.arange(128) + 0.5
    inside = ((c > 4.3) & (c < 123.7))[:, None] & ((c > 4.3) & (c < 123.7))[None, :]
    assert inside.sum() == 120 * 120
    np.testing.assert_array_equal(f.visibility >= 0, inside)
    compare(f, reference.render(prepare(scene)), max_coverage_mismatch=0, name="watertight_grid")


def test_watertight_rotated_grid(renderer, tmp_path):
    # the same, rotated by 17 degrees about the image centre: the edges run at
    # all angles; pixel centres more than 1e-3 px inside the square must be
    # covered, those more than 1e-3 px outside must not
    rng = np.random.default_rng(2)
    lo, hi = 24.0, 104.0
    tris, rot = jittered_grid(71, lo, hi, rng, rotate_deg=17.0)
    scene = pixel_scene(tmp_path, tris, 128, 128).replace(mode="flat")
    f = renderer.render(scene)
    jj, ii = np.mgrid[0:128, 0:128]
    p = np.stack([ii + 0.5, jj + 0.5], axis=-1) - 64.0
    q = p @ rot + 64.0  # back into the unrotated grid frame (rot is orthonormal)
    margin = np.minimum(np.minimum(q[..., 0] - lo, hi - q[..., 0]), np.minimum(q[..., 1] - lo, hi - q[..., 1]))
    covered = f.visibility >= 0
    assert covered[margin > 1e-3].all(), "a pixel inside the grid is not covered (crack)"
    assert not covered[margin < -1e-3].any(), "a pixel outside the grid is covered"
    compare(f, reference.render(prepare(scene)), max_coverage_mismatch=0, name="watertight_rotated_grid")


def test_watertight_dense_icosphere(renderer):
    # icosphere subdivisions 5 (20,480 faces), radius 1, orthographic: the
    # silhouette lies between radius cos(edge angle) > 0.995 and 1, so every
    # pixel centre within 0.99 of the centre is covered and none beyond 1.
    scene = Scene(
        image=Image(width=128, height=128),
        camera=Camera(type="orthographic", eye=(0.0, 0.0, 4.0), height=2.2),
        lights=[Light(type="directional")],
        objects=[Object(primitive="icosphere", params={"subdivisions": 5}, rotate=(13, 29, 7), material=MAT)],
    ).replace(mode="flat")
    f = renderer.render(scene)
    jj, ii = np.mgrid[0:128, 0:128]
    x = ((ii + 0.5) / 128 * 2 - 1) * 1.1
    y = (1 - (jj + 0.5) / 128 * 2) * 1.1
    r = np.hypot(x, y)
    assert (f.visibility[r < 0.99] >= 0).all()
    assert (f.visibility[r > 1.0] == -1).all()
    compare(f, reference.render(prepare(scene)), max_coverage_mismatch=0, name="watertight_icosphere")


def shared_edge_pairs():
    """Quads (A, B, C, D) split along A-C: triangles (A, B, C) and (A, C, D), screen pixels in a 24 x 24 image."""
    pairs = [
        # shared edges through pixel centres: vertical, horizontal, diagonal slopes 1, 1/2, 3
        [(6.5, 2.5), (14.25, 9.1), (6.5, 20.5), (1.3, 11.7)],
        [(2.5, 10.5), (11.7, 2.2), (21.5, 10.5), (12.2, 19.8)],
        [(2.5, 3.5), (17.9, 4.1), (18.5, 19.5), (3.3, 20.2)],
        [(1.5, 4.5), (18.2, 2.1), (21.5, 14.5), (5.1, 21.3)],
        [(8.5, 1.5), (20.3, 6.6), (13.5, 16.5), (2.2, 12.9)],
    ]
    def separates(A, B, C, D):
        # the shared edge A-C must separate B and D, or the two triangles overlap
        def side(P):
            return (C[0] - A[0]) * (P[1] - A[1]) - (C[1] - A[1]) * (P[0] - A[0])

        return side(B) * side(D) < 0

    assert all(separates(*q) for q in pairs)
    rng = np.random.default_rng(3)
    while len(pairs) < 12:
        # random quads: four points on a jittered circle, in angular order
        ang = np.sort(rng.uniform(0, 2 * np.pi, 4))
        rad = rng.uniform(5.0, 11.0, 4)
        centre = rng.uniform(10.0, 14.0, 2)
        pts = centre + np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
        quad = [tuple(float(c) for c in p) for p in pts]
        if separates(*quad):
            pairs.append(quad)
    return pairs


def exact_coverage(triangles_xy, width, height):
    """(H, W) int64 triangle id per pixel by exact integer edge functions (-1: none), written from the contract.

    Each vertex snaps to 1/256 px: X = floor(256 x + 0.5). Pixel (i, j) has its
    centre at (256 i + 128, 256 j + 128). Corners are put in the order that
    gives a positive E = (X1 - X0)(Y2 - Y0) - (Y1 - Y0)(X2 - X0): with y down
    that is clockwise as seen on the screen, and a centre P is strictly inside
    where every edge a -> b has e = (bx - ax)(Py - ay) - (by - ay)(Px - ax) > 0.
    A centre on an edge (e = 0) belongs to the triangle only if that edge is a
    top edge (horizontal, the triangle below it: running right, dx > 0) or a
    left edge (the triangle to its right: running up the screen, dy < 0).
    Every pixel is tested, so no bounding box or tile logic is involved; where
    two triangles cover a centre the lower id wins (none of the scenes here
    overlap).
    """
    out = np.full((height, width), -1, np.int64)
    jj, ii = np.mgrid[0:height, 0:width]
    px, py = 256 * ii + 128, 256 * jj + 128
    for t in range(len(triangles_xy) - 1, -1, -1):
        P = [(math.floor(256 * x + 0.5), math.floor(256 * y + 0.5)) for x, y in triangles_xy[t]]
        E = (P[1][0] - P[0][0]) * (P[2][1] - P[0][1]) - (P[1][1] - P[0][1]) * (P[2][0] - P[0][0])
        if E == 0:
            continue
        if E < 0:
            P = [P[0], P[2], P[1]]
        inside = np.ones((height, width), bool)
        for (ax, ay), (bx, by) in zip(P, P[1:] + P[:1]):
            e = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
            top_or_left = (by == ay and bx > ax) or by < ay
            inside &= (e > 0) | ((e == 0) & top_or_left)
        out[inside] = t
    return out


def on_edge_centres(A, C, width, height):
    """Number of pixel centres exactly on the segment A-C (snapped), the ties the rule must settle."""
    (ax, ay), (cx, cy) = [(math.floor(256 * x + 0.5), math.floor(256 * y + 0.5)) for x, y in (A, C)]
    n = 0
    for j in range(height):
        for i in range(width):
            px, py = 256 * i + 128, 256 * j + 128
            if (cx - ax) * (py - ay) - (cy - ay) * (px - ax) == 0 and min(ax, cx) <= px <= max(ax, cx) \
                    and min(ay, cy) <= py <= max(ay, cy):
                n += 1
    return n


def large_pairs():
    """The first five quads of shared_edge_pairs scaled 2x about (0.5, 0.5) into a 48 x 48 image: the
    half-pixel vertices stay on pixel centres (2 (k + 0.5) - 0.5 = 2k + 0.5), so the shared edges still run
    through centres, and every triangle's box is past the small-triangle limit."""
    return [[(2 * x - 0.5, 2 * y - 0.5) for x, y in q] for q in shared_edge_pairs()[:5]]


SHARED = [(q, 24) for q in shared_edge_pairs()] + [(q, 48) for q in large_pairs()]


@pytest.mark.parametrize("quad,size", SHARED, ids=[f"{s}px-{q[0][0]:.2f},{q[0][1]:.2f}" for q, s in SHARED])
def test_shared_edge_exact_pixel_sets(renderer, tmp_path, quad, size):
    # The pair (A, B, C), (A, C, D) against the pixel sets the exact integer
    # evaluation above gives each triangle: no crack, no double hit, and every
    # centre on the shared edge A-C settled by the top-left rule as written.
    A, B, C, D = quad
    tris = [[A, B, C], [A, C, D]]
    expected = exact_coverage(tris, size, size)
    alone = [exact_coverage([t], size, size) >= 0 for t in tris]
    assert alone[0].sum() > 0 and alone[1].sum() > 0
    assert not (alone[0] & alone[1]).any()  # the rule, as evaluated here, gives no double hit
    f = renderer.render(pixel_scene(tmp_path, tris, size, size, name="pair.obj"), mode="flat")
    np.testing.assert_array_equal(f.visibility, expected)
    if quad in shared_edge_pairs()[:5] or size == 48:
        assert on_edge_centres(A, C, size, size) >= 5  # the shared edge really has ties to settle


def test_large_triangles_in_the_shared_edge_set_are_past_the_small_limit():
    # SMALL_BOX of glsl/passes/facet.comp: a triangle whose box of pixel centres
    # spans SMALL or more columns or rows goes to passes/raster_large.comp
    text = (Path(__file__).resolve().parent.parent / "glsl" / "passes" / "facet.comp").read_text()
    small = int(re.search(r"#define SMALL_BOX (\d+)", text).group(1))
    for q in large_pairs():
        for t in ([q[0], q[1], q[2]], [q[0], q[2], q[3]]):
            xs, ys = [p[0] for p in t], [p[1] for p in t]
            assert max(xs) - min(xs) >= small + 2 or max(ys) - min(ys) >= small + 2


# ---------------------------------------------------------------------------
# near-plane clipping
# ---------------------------------------------------------------------------


def near_clip_scene(tmp_path, name, vertices, faces):
    path = write_obj(tmp_path / name, vertices, faces)
    return Scene(
        image=Image(width=80, height=60, background=(0.1, 0.2, 0.3)),
        camera=Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), fov_y=60.0, near=0.1, far=50.0),
        lights=[Light(type="point", position=(0.3, 1.0, -1.0), intensity=(1.5, 1.5, 1.5), attenuation=(1.0, 0.2, 0.2))],
        objects=[Object(mesh=path, cull="none", material=MAT)],
    )


NEAR_CASES = {
    # a floor triangle at y = -0.5 with one vertex behind the eye (z = +3)
    "one_behind": ([(-1.0, -0.5, -2.0), (1.0, -0.5, -2.0), (0.0, -0.5, 3.0)], [(0, 1, 2)]),
    # two vertices behind the eye, one far in front
    "two_behind": ([(0.0, -0.5, -6.0), (2.0, -0.5, 2.0), (-2.0, -0.5, 2.5)], [(0, 1, 2)]),
    # a floor quad far larger than the image, passing under the eye
    "big_floor": ([(-30.0, -0.5, -30.0), (30.0, -0.5, -30.0), (30.0, -0.5, 30.0), (-30.0, -0.5, 30.0)],
                  [(0, 1, 2), (0, 2, 3)]),
}


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("case", sorted(NEAR_CASES))
def test_near_plane_clipping(renderer, tmp_path, case, mode, interpolation):
    scene = near_clip_scene(tmp_path, f"{case}.obj", *NEAR_CASES[case]).replace(mode=mode, interpolation=interpolation)
    f = renderer.render(scene)
    assert np.isfinite(f.color).all()
    covered = f.visibility >= 0
    assert covered.sum() > 200
    # a floor below the eye projects below the horizon (row 30): a vertex
    # behind the eye divided by its negative w would land above it
    assert not covered[:30].any()
    compare(f, reference.render(prepare(scene)), max_coverage_mismatch=0, name=f"near_{case}_{mode}_{interpolation}")


# ---------------------------------------------------------------------------
# culling and two-sided lighting
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_culling_both_ways(renderer, mode):
    # plane facing +z (size 4, fills the 8 x 8 image), orthographic cameras at
    # z = +3 (front) and z = -3 (behind). Cd = (0.5, 0.25, 1), ka = 0.2,
    # kd = 0.4, ks = 0.3, shininess 8, ambient 1.
    mat = Material(color=(0.5, 0.25, 1.0), specular_color=(1.0, 1.0, 1.0), ka=0.2, kd=0.4, ks=0.3, shininess=8.0)

    def scene(eye_z, cull, light_dir):
        return Scene(
            image=Image(width=8, height=8, background=(0.0, 1.0, 0.0)),
            camera=Camera(type="orthographic", eye=(0.0, 0.0, eye_z), height=2.0),
            lights=[Light(type="directional", direction=light_dir)],
            objects=[Object(primitive="plane", params={"size": 4.0}, cull=cull, material=mat)],
        )

    # front view, light travelling along -z: N.L = 1, R = N, R.V = 1:
    # C = 0.2 Cd + 0.4 Cd + 0.3 = 0.6 Cd + 0.3 = (0.6, 0.45, 0.9)
    lit = np.array([0.6, 0.45, 0.9])
    f = renderer.render(scene(3.0, "back", (0.0, 0.0, -1.0)), mode=mode)
    assert (f.visibility >= 0).all()
    np.testing.assert_allclose(f.color.reshape(-1, 3), np.broadcast_to(lit, (64, 3)), atol=1e-5)
    # from behind, cull = "back": the back face disappears, background everywhere
    f = renderer.render(scene(-3.0, "back", (0.0, 0.0, 1.0)), mode=mode)
    assert (f.visibility == -1).all()
    np.testing.assert_array_equal(f.color.reshape(-1, 3), np.broadcast_to(np.float32([0, 1, 0]), (64, 3)))
    # from behind, cull = "none", light travelling along +z (from the camera's
    # side): the negated normal (0, 0, -1) gives N.L = 1, R = (0, 0, -1),
    # V = (0, 0, -1), R.V = 1: the same (0.6, 0.45, 0.9)
    # (with the normal not negated it would be ambient only: 0.2 Cd = (0.1, 0.05, 0.2))
    f = renderer.render(scene(-3.0, "none", (0.0, 0.0, 1.0)), mode=mode)
    assert (f.visibility >= 0).all()
    np.testing.assert_allclose(f.color.reshape(-1, 3), np.broadcast_to(lit, (64, 3)), atol=1e-5)
    # from behind, cull = "none", light on the far (front) side: the visible
    # back side is unlit: ambient only, 0.2 Cd = (0.1, 0.05, 0.2)
    f = renderer.render(scene(-3.0, "none", (0.0, 0.0, -1.0)), mode=mode)
    np.testing.assert_allclose(f.color.reshape(-1, 3), np.broadcast_to([0.1, 0.05, 0.2], (64, 3)), atol=1e-5)


# ---------------------------------------------------------------------------
# mirrored objects
# ---------------------------------------------------------------------------

# Mirroring a scene in the plane x = 0 (S = diag(-1, 1, 1)): an object with
# rotate (a, b, c), scale s, translate (tx, ty, tz) becomes S R(a, b, c) diag(s)
# p + S t = R(a, -b, -c) diag(-sx, sy, sz) p + (-tx, ty, tz), since
# S Rx(a) S = Rx(a), S Ry(b) S = Ry(-b), S Rz(c) S = Rz(-c). With the camera on
# the plane x = 0 looking along it, the mirrored scene's image is the
# unmirrored one flipped left to right (even width: column i <-> W - 1 - i).
MIRROR_MAX_MISMATCH = 0  # measured: 0 on this scene (see the comment in the test)


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_mirrored_object_is_mirror_image(renderer, mode):
    def scene(mirror):
        sx = -1.0 if mirror else 1.0
        return Scene(
            image=Image(width=96, height=72),
            camera=Camera(eye=(0.0, 1.0, 3.5), target=(0.0, 0.0, 0.0)),
            lights=[Light(type="directional", direction=(-1.0 * sx, -0.5, -1.0), intensity=(0.9, 0.9, 0.9)),
                    Light(type="point", position=(2.0 * sx, 1.0, 2.0), intensity=(0.8, 0.7, 0.6), attenuation=(1.0, 0.1, 0.1))],
            objects=[
                Object(primitive="torus", params={"major_sections": 20, "minor_sections": 10},
                       rotate=(50.0, 20.0 * sx, 30.0 * sx), translate=(-0.4 * sx, 0.1, 0.0), material=MAT),
                Object(primitive="box", params={"extents": (0.8, 0.5, 0.6)}, rotate=(15.0, 35.0 * sx, 10.0 * sx),
                       translate=(0.9 * sx, -0.3, 0.3), scale=(sx, 1.0, 1.0),
                       material=Material(color=(0.2, 0.6, 0.9), ks=0.6, shininess=20.0)),
            ],
        )

    plain = scene(False)
    mirrored = scene(True)
    # the torus of the "mirrored" scene carries no mirror itself: give it one
    t = mirrored.objects[0]
    mirrored.objects[0] = Object(primitive=t.primitive, params=t.params, rotate=t.rotate, translate=t.translate,
                                 scale=(-1.0, 1.0, 1.0), material=t.material)
    # and the box of the plain scene must not carry one either (scale (1, 1, 1))
    assert plain.objects[1].scale == (1.0, 1.0, 1.0) and mirrored.objects[1].scale == (-1.0, 1.0, 1.0)

    a = renderer.render(plain, mode=mode)
    b = renderer.render(mirrored, mode=mode)
    assert (b.visibility >= 0).sum() > 1000
    flipped = type("Flipped", (), {})()
    flipped.color = a.color[:, ::-1]
    flipped.visibility = a.visibility[:, ::-1]
    flipped.image = a.image[:, ::-1]
    # Coverage may differ on a few pixels: a pixel centre exactly on an edge
    # (edge function 0 in 1/256 px fixed point) follows the top-left rule,
    # and a left edge becomes a right edge in the mirror; and a vertex whose
    # 256 x xs lies within float rounding of a half-integer can snap to the
    # other side. Both renderers must then agree on those pixels (checked
    # against the reference below).
    stats = compare(b, flipped, max_coverage_mismatch=MIRROR_MAX_MISMATCH, name=f"mirror_{mode}")
    mism = a.visibility[:, ::-1] != b.visibility
    if mism.any():
        assert not (interior_mask(b.visibility) & mism).any()
    compare(b, reference.render(prepare(mirrored.replace(mode=mode))), name=f"mirror_ref_{mode}")
    assert stats["interior"] > 1000


# ---------------------------------------------------------------------------
# ties: coincident triangles, the lower index wins
# ---------------------------------------------------------------------------


def tie_scene(tmp_path, first_color, second_color):
    # a big tilted triangle (depth varies across it) and an icosphere, each twice, identically
    tri = [(-0.9, -0.8, 0.3), (0.95, -0.6, -0.4), (-0.2, 0.9, 0.1)]
    path = write_obj(tmp_path / "tri.obj", tri, [(0, 1, 2)])
    objs = []
    for color in (first_color, second_color):
        mat = Material(color=color, ka=0.3, kd=0.6, ks=0.2, shininess=10.0)
        objs.append(Object(mesh=path, cull="none", material=mat))
        objs.append(Object(primitive="icosphere", params={"subdivisions": 2, "radius": 0.45},
                           translate=(0.3, -0.1, 0.5), material=mat))
    return Scene(
        image=Image(width=96, height=96),
        camera=Camera(eye=(0.3, 0.4, 3.0)),
        lights=[Light(type="directional", direction=(-0.5, -0.7, -1.0))],
        objects=objs,
    )


@pytest.mark.parametrize("mode", ["flat", "phong"])
def test_coincident_triangles_lower_index_wins(renderer, tmp_path, mode):
    red, green = (0.9, 0.1, 0.1), (0.1, 0.9, 0.1)
    scene = tie_scene(tmp_path, red, green).replace(mode=mode)
    # face ids: object 0 (triangle) 0; object 1 (icosphere, 320 faces) 1..320;
    # object 2 (the same triangle) 321; object 3 (the same icosphere) 322..641
    f = renderer.render(scene)
    vis = f.visibility
    assert (vis >= 0).sum() > 1000
    assert vis.max() <= 320, "a pixel shows a copy from the later objects"
    assert (vis == 0).sum() > 500 and (vis >= 1).sum() > 500
    # the visible colours are all of the first (red) objects: red dominates green
    drawn = f.color[vis >= 0]
    assert (drawn[:, 0] > drawn[:, 1]).all()
    compare(f, reference.render(prepare(scene)), name=f"tie_{mode}")
    # with the colours swapped, object 0 is green and still wins
    f2 = renderer.render(tie_scene(tmp_path, green, red).replace(mode=mode))
    np.testing.assert_array_equal(f2.visibility, vis)
    assert (f2.color[vis >= 0][:, 1] > f2.color[vis >= 0][:, 0]).all()
    # identical across runs: again on this renderer, and on a fresh one
    again = renderer.render(scene)
    np.testing.assert_array_equal(again.visibility, vis)
    np.testing.assert_array_equal(again.color, f.color)
    with Renderer(validation=True) as fresh:
        cold = fresh.render(scene)
    np.testing.assert_array_equal(cold.visibility, vis)
    np.testing.assert_array_equal(cold.color, f.color)


def test_duplicate_face_in_one_mesh(renderer, tmp_path):
    # the same face listed twice in one OBJ: face 0 wins on every pixel
    path = write_obj(tmp_path / "dup.obj", [(-0.8, -0.7, 0.2), (0.9, -0.5, -0.3), (0.0, 0.8, 0.0)], [(0, 1, 2), (0, 1, 2)])
    scene = Scene(image=Image(width=64, height=64), lights=[Light(type="directional")],
                  objects=[Object(mesh=path, material=MAT)])
    f = renderer.render(scene, mode="flat")
    assert (f.visibility == 0).sum() > 500
    assert set(np.unique(f.visibility)) == {-1, 0}

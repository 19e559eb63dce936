"""Checks of the float64 reference against hand computation and analytic results.

Nothing here compares the reference with values taken from its own output:
each expected number is worked out in a comment or from a closed form
(ray casting, areas, the Phong formula), so that the reference can then
serve as the yardstick for the GPU renderer.
"""

from __future__ import annotations

import math

import numpy as np

from polyshade.science import reference
from polyshade.scene.prepared import Prepared
from polyshade.science.reference import lighting, render, srgb_encode


# ---------------------------------------------------------------------------
# scene building, with the camera matrices written out by hand
# ---------------------------------------------------------------------------


def look_at(eye, target, up):
    """(4, 4) world -> eye: camera at eye looking along -z_eye, up along +y_eye."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    return np.array(
        [
            [*s, -s @ eye],
            [*u, -u @ eye],
            [*-f, f @ eye],
            [0, 0, 0, 1],
        ]
    )


def perspective(fov_y_deg, aspect, near, far):
    """(4, 4) OpenGL gluPerspective: eye -> clip, z_ndc in [-1, 1]."""
    t = 1 / math.tan(math.radians(fov_y_deg) / 2)
    return np.array(
        [
            [t / aspect, 0, 0, 0],
            [0, t, 0, 0],
            [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
            [0, 0, -1, 0],
        ]
    )


def orthographic(height, aspect, near, far):
    """(4, 4) OpenGL glOrtho with a vertical extent ``height`` centred on the axis."""
    t = height / 2
    r = t * aspect
    return np.array(
        [
            [1 / r, 0, 0, 0],
            [0, 1 / t, 0, 0],
            [0, 0, -2 / (far - near), -(far + near) / (far - near)],
            [0, 0, 0, 1],
        ]
    )


def _prep(
    positions,
    faces,
    *,
    normals=None,
    width=8,
    height=8,
    ortho_height=None,
    fov_y=90.0,
    eye=(0, 0, 3),
    target=(0, 0, 0),
    up=(0, 1, 0),
    near=0.1,
    far=100.0,
    objects=None,
    face_object=None,
    vertex_object=None,
    dir_lights=(),
    point_lights=(),
    ambient=(1, 1, 1),
    mode="flat",
    interpolation="perspective",
    background=(0, 0, 0),
    srgb=False,
):
    """A Prepared filled field by field. objects: list of material dicts (default one grey).

    ortho_height set -> orthographic camera of that vertical extent; else perspective fov_y.
    dir_lights: [(dir_to_light, intensity)]; point_lights: [(position, intensity, attenuation)].
    """
    positions = np.asarray(positions, float).reshape(-1, 3)
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    if normals is None:
        normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    objects = objects or [{}]
    mats = [
        dict(color=(0.8, 0.8, 0.8), specular_color=(1, 1, 1), ka=0.1, kd=0.7, ks=0.0, shininess=32.0, two_sided=False)
        | o
        for o in objects
    ]
    eye = np.asarray(eye, float)
    aspect = width / height
    ortho = ortho_height is not None
    proj = orthographic(ortho_height, aspect, near, far) if ortho else perspective(fov_y, aspect, near, far)
    view_dir = np.asarray(target, float) - eye
    return Prepared(
        width=width,
        height=height,
        background=np.asarray(background, float),
        srgb=srgb,
        mode=mode,
        interpolation=interpolation,
        precision="fp64",
        orthographic=ortho,
        eye=eye,
        view=look_at(eye, target, up),
        projection=proj,
        view_vector=-view_dir / np.linalg.norm(view_dir),
        positions=positions,
        normals=np.asarray(normals, float).reshape(-1, 3),
        faces=faces,
        face_ids=np.arange(len(faces), dtype=np.int64),
        face_object=np.zeros(len(faces), np.int32) if face_object is None else np.asarray(face_object, np.int32),
        vertex_object=(
            np.zeros(len(positions), np.int32) if vertex_object is None else np.asarray(vertex_object, np.int32)
        ),
        total_faces=len(faces),
        color=np.array([m["color"] for m in mats], float),
        specular_color=np.array([m["specular_color"] for m in mats], float),
        ka=np.array([m["ka"] for m in mats], float),
        kd=np.array([m["kd"] for m in mats], float),
        ks=np.array([m["ks"] for m in mats], float),
        shininess=np.array([m["shininess"] for m in mats], float),
        two_sided=np.array([m["two_sided"] for m in mats], bool),
        ambient=np.asarray(ambient, float),
        dir_to_light=np.array([d for d, _ in dir_lights], float).reshape(-1, 3),
        dir_intensity=np.array([i for _, i in dir_lights], float).reshape(-1, 3),
        point_position=np.array([p for p, _, _ in point_lights], float).reshape(-1, 3),
        point_intensity=np.array([i for _, i, _ in point_lights], float).reshape(-1, 3),
        point_attenuation=np.array([a for _, _, a in point_lights], float).reshape(-1, 3),
        object_names=[f"object{k}" for k in range(len(mats))],
    )


def quad(x0, y0, x1, y1, z=0.0):
    """Axis-aligned rectangle facing +z: 4 positions, faces (0,1,2), (0,2,3) counter-clockwise."""
    pos = [(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)]
    return pos, [(0, 1, 2), (0, 2, 3)]


# An orthographic camera on +z looking down -z with extent h = H and W = H
# pixels maps world (x, y) to screen (x + W/2, H/2 - y): one world unit per pixel.
def screen_ortho(**kw):
    kw.setdefault("ortho_height", kw.get("height", 8))
    return kw


# ---------------------------------------------------------------------------
# lighting and output encoding
# ---------------------------------------------------------------------------


def test_single_pixel_directional_light_by_hand():
    # One pixel, a plane facing the camera (N = V = +z, orthographic).
    # L = (0, 0.6, 0.8): N.L = 0.8; R = 2 (0.8) N - L = (0, -0.6, 0.8); R.V = 0.8.
    # Cd = (0.5, 0.25, 1), Cs = 1, ka = 0.1, kd = 0.5, ks = 0.25, n = 2, I = Ia = 1:
    # C = 0.1 Cd + 0.5 * 0.8 Cd + 0.25 * 0.8^2 = 0.5 Cd + 0.16 = (0.41, 0.285, 0.66).
    pos, faces = quad(-5, -5, 5, 5)
    mat = dict(color=(0.5, 0.25, 1.0), ka=0.1, kd=0.5, ks=0.25, shininess=2.0)
    for mode in ("flat", "gouraud", "phong"):
        prep = _prep(pos, faces, width=1, height=1, ortho_height=1.0, objects=[mat],
                     dir_lights=[((0, 0.6, 0.8), (1, 1, 1))], mode=mode)
        img = render(prep)
        np.testing.assert_allclose(img.color[0, 0], [0.41, 0.285, 0.66], rtol=0, atol=1e-12)


def test_point_light_attenuation_by_hand():
    # Perspective, 1 pixel; the centre ray hits the plane z = 0 at the origin, N = +z.
    # Light at (0, 0, 2): L = +z, d = 2, attenuation 1 + 0.5*2 + 0.25*4 = 3, I = 0.9 -> 0.3.
    # Eye at (0, 0, 3): V = +z; R = N; R.V = 1. kd = 0.5, ks = 0.4, ka = 0, Cd = (1, 0.5, 0):
    # C = 0.3 * (0.5 Cd + 0.4) = (0.27, 0.195, 0.12).
    pos, faces = quad(-5, -5, 5, 5)
    mat = dict(color=(1.0, 0.5, 0.0), ka=0.0, kd=0.5, ks=0.4, shininess=7.0)
    prep = _prep(pos, faces, width=1, height=1, objects=[mat], mode="phong",
                 point_lights=[((0, 0, 2), (0.9, 0.9, 0.9), (1, 0.5, 0.25))])
    np.testing.assert_allclose(render(prep).color[0, 0], [0.27, 0.195, 0.12], atol=1e-12)


def _mat(k, **kw):
    base = dict(color=np.full((k, 3), 0.5), specular_color=np.ones((k, 3)), ka=np.full(k, 0.2),
                kd=np.full(k, 0.6), ks=np.full(k, 0.5), shininess=np.zeros(k), ambient=np.ones(3),
                dir_to_light=np.zeros((0, 3)), dir_intensity=np.zeros((0, 3)),
                point_position=np.zeros((0, 3)), point_intensity=np.zeros((0, 3)),
                point_attenuation=np.zeros((0, 3)))
    return base | kw


def test_lighting_shininess_zero_and_back_light():
    # n = 0: max(0, R.V)^0 = 1 even where R.V <= 0, but only when N.L > 0.
    N = np.array([[0.0, 0, 1], [0.0, 0, 1]])
    V = np.array([[1.0, 0, 0], [0.0, 0, 1]])  # R.V = 0 for the first point
    P = np.zeros((2, 3))
    kw = _mat(2, dir_to_light=np.array([[0.0, 0, 1]]), dir_intensity=np.ones((1, 3)))
    # C = 0.2*0.5 + 0.6*1*0.5 + 0.5*1*1 = 0.9 for both points
    np.testing.assert_allclose(lighting(P, N, V, **kw), 0.9, atol=1e-15)
    # light from behind: N.L = -1 -> no diffuse, no specular: 0.1
    kw = _mat(2, dir_to_light=np.array([[0.0, 0, -1]]), dir_intensity=np.ones((1, 3)))
    np.testing.assert_allclose(lighting(P, N, V, **kw), 0.1, atol=1e-15)


def test_lighting_never_nan_or_inf():
    # A point light exactly at P (d = 0, so L := N) with c = 0 (attenuation 0),
    # a light farther than float64 squares reach, huge coefficients, zero normals.
    P = np.array([[1.0, 2, 3], [0, 0, 0], [0, 0, 0], [1e300, -1e300, 0]])
    N = np.array([[0.0, 0, 1], [0, 0, 0], [0, 1, 0], [1, 0, 0]])
    V = np.array([[0.0, 0, 1], [0, 0, 1], [0, 0, 1], [1, 0, 0]])
    kw = _mat(4, kd=np.array([1e300, 0.6, 0.0, 0.6]), shininess=np.array([0.0, 1e300, 5.0, 0.0]),
              point_position=np.array([[1.0, 2, 3], [-1e308, 1e308, 1e308]]),
              point_intensity=np.array([[1e300, 0, 1], [1e300, 1e300, 1e300]]),
              point_attenuation=np.array([[0.0, 0, 1], [0, 1e300, 1e300]]))
    C = lighting(P, N, V, **kw)
    assert np.isfinite(C).all() and (C >= 0).all() and (C <= 1).all()
    # zero normal: ambient only, ka * Cd = 0.1
    np.testing.assert_allclose(C[1], 0.1)


def test_srgb_known_values():
    # 12.92 * 0.001 = 0.01292; 0.0031308 is the linear-segment end: 12.92 * 0.0031308 = 0.040449936
    # 0.5 -> 1.055 * 0.5^(1/2.4) - 0.055 = 1.055 * 0.7491535... - 0.055 = 0.735356983...
    c = np.array([0.0, 0.001, 0.0031308, 0.5, 1.0])
    np.testing.assert_allclose(srgb_encode(c), [0.0, 0.01292, 0.040449936, 0.7353569830524495, 1.0],
                               atol=1e-12)
    # 8-bit: 0.5 linear -> floor(255 * 0.73536 + 0.5) = floor(188.02) = 188; without sRGB,
    # floor(127.5 + 0.5) = 128; 1 -> 255; 0.0031308 -> floor(10.31 + 0.5) = 10.
    color = np.array([[[0.5, 1.0, 0.0031308]]])
    img = reference.ReferenceImage(color, np.zeros((1, 1), np.int64), np.zeros((1, 1), np.float32),
                                   np.zeros((1, 1), np.int8), np.zeros((1, 1, 3)), srgb=True)
    assert img.to_uint8().tolist() == [[[188, 255, 10]]]
    img.srgb = False
    assert img.to_uint8().tolist() == [[[128, 255, 1]]]


# ---------------------------------------------------------------------------
# coverage
# ---------------------------------------------------------------------------


def test_orthographic_large_plane_covers_every_pixel():
    W, H = 37, 23
    pos, faces = quad(-10, -10, 10, 10)
    img = render(_prep(pos, faces, width=W, height=H, ortho_height=2.0))
    assert (img.triangle >= 0).sum() == W * H
    assert set(np.unique(img.triangle)) == {0, 1}
    assert not np.isnan(img.weights).any()


def test_shared_diagonal_through_pixel_centres_covered_once():
    # 8x8 pixels, one world unit per pixel; the square's corners sit on the image
    # corners: v0 = (-4,-4) -> screen (0, 8), v1 -> (8, 8), v2 -> (8, 0), v3 -> (0, 0).
    # The diagonal v0-v2 is x + y = 8 on screen: centres (i+.5, j+.5) with i + j = 7 lie on it
    # (8 of them). Face 0 (v0 v1 v2) is the lower-right half: i + j > 7 -> 28 pixels;
    # face 1 the upper-left, i + j < 7 -> 28. For face 0 the diagonal is its upper-left
    # edge, which runs up on screen: a left edge, so face 0 also takes the 8 diagonal
    # pixels: 36 + 28 = 64, each pixel exactly once.
    pos, faces = quad(-4, -4, 4, 4)
    img = render(_prep(pos, faces, width=8, height=8, ortho_height=8.0))
    i, j = np.meshgrid(np.arange(8), np.arange(8))
    expect = np.where(i + j >= 7, 0, 1)
    np.testing.assert_array_equal(img.triangle, expect)
    assert (img.triangle == 0).sum() == 36 and (img.triangle == 1).sum() == 28


def test_top_left_rule_on_horizontal_and_vertical_edges():
    # 4x4 pixels, world (x, y) -> screen (x + 2, 2 - y). Four quads meet at world (0.5, 0.5),
    # screen (2.5, 1.5): the vertical edge x_s = 2.5 runs through the centres of column 2, the
    # horizontal y_s = 1.5 through those of row 1. Column 2 belongs to the right quads (the
    # edge is their left edge), row 1 to the lower quads (their top edge).
    # Quads: 0 upper-left, 1 upper-right, 2 lower-left, 3 lower-right.
    pos, faces = [], []
    for k, (x0, y0, x1, y1) in enumerate([(-5, 0.5, 0.5, 5), (0.5, 0.5, 5, 5), (-5, -5, 0.5, 0.5), (0.5, -5, 5, 0.5)]):
        p, f = quad(x0, y0, x1, y1)
        pos += p
        faces += [tuple(4 * k + v for v in t) for t in f]
    img = render(_prep(pos, faces, width=4, height=4, ortho_height=4.0))
    quadrant = img.triangle // 2
    expect = np.array([[0, 0, 1, 1], [2, 2, 3, 3], [2, 2, 3, 3], [2, 2, 3, 3]])
    np.testing.assert_array_equal(quadrant, expect)

    # A single square whose four edges all pass through centres, screen [0.5, 2.5]^2:
    # left and top edges keep columns/rows 0, right and bottom drop columns/rows 2 -> 2x2 pixels.
    pos, faces = quad(-1.5, -0.5, 0.5, 1.5)
    img = render(_prep(pos, faces, width=4, height=4, ortho_height=4.0))
    covered = img.triangle >= 0
    expect = np.zeros((4, 4), bool)
    expect[0:2, 0:2] = True
    np.testing.assert_array_equal(covered, expect)


def cross2(a, b):
    """z of the cross product of 2D vectors (..., 2)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _inside_distance(px, py, tri):
    """Signed distance (> 0 inside) of points to a counter-clockwise-or-not 2D triangle."""
    d = []
    area = cross2(tri[1] - tri[0], tri[2] - tri[0])
    for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
        e = b - a
        d.append(np.sign(area) * (e[0] * (py - a[1]) - e[1] * (px - a[0])) / np.hypot(*e))
    return np.minimum.reduce(d)


def test_big_triangle_coverage_matches_area_within_perimeter():
    W = H = 200
    # screen vertices, converted to world with (x, y) = (xs - 100, 100 - ys)
    # listed clockwise on screen (y down), i.e. counter-clockwise in the world: a front face
    tri_s = np.array([[3.3, 7.9], [60.1, 197.4], [191.7, 40.2]])
    pos = [(x - 100, 100 - y, 0) for x, y in tri_s]
    img = render(_prep(pos, [(0, 1, 2)], width=W, height=H, ortho_height=float(H)))
    count = int((img.triangle == 0).sum())
    area = abs(cross2(tri_s[1] - tri_s[0], tri_s[2] - tri_s[0])) / 2
    perim = sum(np.hypot(*(tri_s[k] - tri_s[k - 1])) for k in range(3))
    # The pixel squares with centres inside differ from the triangle only within
    # sqrt(2)/2 of its boundary: a band of area <= sqrt(2) * perimeter + pi / 2.
    assert abs(count - area) <= math.sqrt(2) * perim + math.pi / 2
    # every pixel whose centre is clearly inside (or outside) is classified so
    i, j = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    dist = _inside_distance(i, j, tri_s)
    assert (img.triangle[dist > 0.01] == 0).all()
    assert (img.triangle[dist < -0.01] == -1).all()


def test_chunking_does_not_change_the_image(monkeypatch):
    pos, faces = quad(-3.7, -2.2, 3.1, 3.9)
    prep = _prep(pos, faces, width=64, height=48, fov_y=60.0, eye=(1, 2, 4),
                 dir_lights=[((0, 0, 1), (1, 1, 1))], mode="phong")
    full = render(prep)
    monkeypatch.setattr(reference, "CHUNK", 100)  # fewer candidates than one row of the quad
    split = render(prep)
    np.testing.assert_array_equal(full.triangle, split.triangle)
    np.testing.assert_array_equal(full.depth, split.depth)
    np.testing.assert_array_equal(full.color, split.color)


# ---------------------------------------------------------------------------
# clipping and interpolation
# ---------------------------------------------------------------------------


def test_triangle_through_near_plane_matches_ray_casting():
    # Eye at the origin looking down -z, fov 90, near 0.5. A floor triangle at y = -1 with
    # v1 behind the eye. Ray through pixel centre (xn, yn) in NDC: direction (xn, yn, -1)
    # (t = 1 for 90 degrees, aspect 1) hits y = -1 at s = -1/yn: point (-xn/yn, -1, 1/yn),
    # in front of the near plane when -z >= 0.5.
    W = H = 48
    # counter-clockwise seen from above (normal +y, towards the eye)
    v = np.array([[-3.0, -1, -4], [0.0, -1, 2], [3.0, -1, -4]])
    prep = _prep(v, [(0, 1, 2)], normals=np.tile([0, 1, 0], (3, 1)), width=W, height=H,
                 eye=(0, 0, 0), target=(0, 0, -1), near=0.5, far=50.0, mode="phong",
                 dir_lights=[((0, 1, 0), (1, 1, 1))], objects=[dict(ks=0.3)])
    img = render(prep)
    i, j = np.meshgrid(np.arange(W), np.arange(H))
    xn = 2 * (i + 0.5) / W - 1
    yn = 1 - 2 * (j + 0.5) / H
    with np.errstate(divide="ignore", invalid="ignore"):
        hit = np.stack([-xn / yn, np.full_like(xn, -1.0), 1 / yn], axis=-1)
    # barycentrics of the hit point in the (x, z) plane of the floor
    t2 = v[:, [0, 2]]
    h2 = hit[..., [0, 2]]
    area = cross2(t2[1] - t2[0], t2[2] - t2[0])
    bary = np.stack([cross2(t2[(k + 2) % 3] - t2[(k + 1) % 3], h2 - t2[(k + 1) % 3]) for k in range(3)],
                    axis=-1) / area
    inside = (yn < 0) & (bary > 1e-9).all(-1) & (-hit[..., 2] >= 0.5)
    outside = (yn >= 0) | (bary < -1e-9).any(-1) | (-hit[..., 2] < 0.5 - 1e-9)
    assert inside.sum() > 100  # the test means something
    drawn = img.triangle == 0
    assert drawn[inside].all() and not drawn[outside].any()
    assert (img.fan[drawn] >= 0).all() and (img.fan[drawn] <= 1).all()  # a quad: 2 fan triangles
    np.testing.assert_allclose(img.weights[drawn], bary[drawn], atol=1e-9)
    assert np.isfinite(img.color).all() and np.isfinite(img.depth[drawn]).all()
    # depth: z_ndc of eye depth z_e = -1/yn is (f + n)/(f - n) + 2 f n / ((f - n) z_e)
    n, f = 0.5, 50.0
    ze = hit[..., 2]
    zs = ((f + n) / (f - n) + 2 * f * n / ((f - n) * ze)) * 0.5 + 0.5
    np.testing.assert_allclose(img.depth[drawn], zs[drawn], atol=1e-6)


def test_far_plane_clips():
    # Orthographic, a quad tilted in depth from z = -0.5 (near the camera at z = 3: depth 3.5)
    # to z = -10 (depth 13). With far = 8 the world points deeper than z = -5 are cut:
    # the quad spans world y from -4 to 4 linearly in z, so z = -5 is at y = ((-5 + 0.5) / -9.5) * 8 - 4.
    pos = [(-4, -4, -0.5), (4, -4, -0.5), (4, 4, -10), (-4, 4, -10)]
    img = render(_prep(pos, [(0, 1, 2), (0, 2, 3)], width=8, height=8, ortho_height=8.0, far=8.0))
    y_cut = (-4.5 / -9.5) * 8 - 4  # = -0.2105..., screen row 4 - y_cut = 4.21
    rows_drawn = np.nonzero((img.triangle >= 0).all(axis=1))[0]
    rows_empty = np.nonzero((img.triangle < 0).all(axis=1))[0]
    # centres j + 0.5 > 4.21 drawn (rows 4..7), above it nothing
    assert rows_drawn.tolist() == [4, 5, 6, 7] and rows_empty.tolist() == [0, 1, 2, 3]
    assert 4 - y_cut > 4


def test_perspective_vs_screen_interpolation_by_hand():
    # Eye at the origin, fov 90, 4x4 pixels. Eye-space vertices A = (-1,-1,-1) (w = 1),
    # B = (2,-2,-2) (w = 2), C = (-2,2,-2) (w = 2) project to NDC (-1,-1), (1,-1), (-1,1).
    # Pixel (0, 3) has its centre (0.5, 3.5) at NDC (-0.75, -0.75):
    #   screen weights: lambda_B = (x + 1)/2 = 1/8, lambda_C = (y + 1)/2 = 1/8, lambda_A = 3/4;
    #   perspective: lambda_k / w_k = (3/4, 1/16, 1/16) / (7/8) = (6/7, 1/14, 1/14).
    # Gouraud with ka = 0, kd = 1, a light along +z: N_A = +z gives 1, N_B = N_C at 45 degrees
    # give cos 45 = 0.70710678: colour = 6/7 + (1/7) 0.7071 (perspective), 3/4 + (1/4) 0.7071 (screen).
    v = [(-1, -1, -1), (2, -2, -2), (-2, 2, -2)]
    s = 1 / math.sqrt(2)
    normals = [(0, 0, 1), (s, 0, s), (s, 0, s)]
    prep = _prep(v, [(0, 1, 2)], normals=normals, width=4, height=4, eye=(0, 0, 0), target=(0, 0, -1),
                 near=0.5, far=10.0, objects=[dict(ka=0.0, kd=1.0, color=(1, 1, 1))],
                 dir_lights=[((0, 0, 1), (1, 1, 1))], mode="gouraud")
    per = render(prep, interpolation="perspective")
    scr = render(prep, interpolation="screen")
    np.testing.assert_allclose(per.weights[3, 0], [6 / 7, 1 / 14, 1 / 14], atol=1e-12)
    np.testing.assert_allclose(scr.weights[3, 0], [3 / 4, 1 / 8, 1 / 8], atol=1e-12)
    np.testing.assert_allclose(per.color[3, 0], 6 / 7 + s / 7, atol=1e-12)
    np.testing.assert_allclose(scr.color[3, 0], 3 / 4 + s / 4, atol=1e-12)


def test_screen_interpolation_of_a_clipped_triangle_uses_clip_weights():
    # Orthographic (w = 1): screen-linear and perspective-correct weights coincide, also
    # for pieces made by clipping, since clipped vertices are linear in clip space.
    # eye at z = 3, near 0.1: the near plane is z = 2.9; v0 lies between it and the eye and
    # beyond (orthographic w = 1 everywhere), 0.645 of the way to the others is cut off.
    pos = [(-4, -4, 10.0), (4, -4, -1), (0, 4, -1)]
    prep = _prep(pos, [(0, 1, 2)], width=16, height=16, ortho_height=8.0, near=0.1)
    per = render(prep, interpolation="perspective")
    scr = render(prep, interpolation="screen")
    drawn = per.triangle == 0
    assert drawn.sum() > 20 and (per.fan[drawn] == 1).any()  # clipped to a quad, two fans
    np.testing.assert_array_equal(drawn, scr.triangle == 0)
    np.testing.assert_allclose(per.weights[drawn], scr.weights[drawn], atol=1e-12)


def test_guard_band_triangle_far_larger_than_the_image():
    # Orthographic, one world unit per pixel: a triangle 1e8 pixels across, well past
    # G = 2^22, containing the whole 16x16 image: every pixel drawn, depth 0.5... constant.
    pos = [(-1e8, -1e8, 0), (1e8, -1e8, 0), (0, 1e8, 0)]
    img = render(_prep(pos, [(0, 1, 2)], width=16, height=16, ortho_height=16.0, near=1.0, far=5.0))
    assert (img.triangle == 0).all()
    # eye at z = 3, plane at z = 0: eye depth 3, z_ndc = (2*3 - (5+1)) / (5-1) = 0 -> zs = 0.5
    np.testing.assert_allclose(img.depth, 0.5, atol=1e-7)
    # the pixel centre (0.5, 0.5) is world (-7.5, 7.5): weights of that point in the triangle
    a = np.array(pos)[:, :2]
    p = np.array([-7.5, 7.5])
    area = cross2(a[1] - a[0], a[2] - a[0])
    b = [cross2(a[(k + 2) % 3] - a[(k + 1) % 3], p - a[(k + 1) % 3]) / area for k in range(3)]
    np.testing.assert_allclose(img.weights[0, 0], b, atol=1e-12)


# ---------------------------------------------------------------------------
# visibility, facing
# ---------------------------------------------------------------------------


def test_coincident_triangles_lower_id_wins():
    p, f = quad(-5, -5, 5, 5)
    pos = p + p
    faces = f + [tuple(v + 4 for v in t) for t in f]
    prep = _prep(pos, faces, width=6, height=6, ortho_height=2.0,
                 objects=[dict(color=(1, 0, 0), ka=1.0, kd=0.0), dict(color=(0, 1, 0), ka=1.0, kd=0.0)],
                 face_object=[0, 0, 1, 1], vertex_object=[0] * 4 + [1] * 4)
    img = render(prep)
    assert set(np.unique(img.triangle)) <= {0, 1}
    np.testing.assert_allclose(img.color[..., 0], 1.0)
    np.testing.assert_allclose(img.color[..., 1], 0.0)


def test_nearer_triangle_wins_over_lower_id():
    back, f = quad(-5, -5, 5, 5, z=-1.0)
    front, _ = quad(-5, -5, 5, 5, z=1.0)
    faces = f + [tuple(v + 4 for v in t) for t in f]
    img = render(_prep(back + front, faces, width=5, height=5, ortho_height=2.0))
    assert (img.triangle >= 2).all()


def test_back_faces_culled_or_lit_from_behind():
    # The quad wound clockwise as seen from the camera: a back face.
    pos, faces = quad(-5, -5, 5, 5)
    faces = [(a, c, b) for a, b, c in faces]
    lights = [((0, 0, 1), (1, 1, 1))]
    culled = render(_prep(pos, faces, width=3, height=3, ortho_height=2.0, dir_lights=lights))
    assert (culled.triangle == -1).all()
    # two-sided: normals +z (towards the camera and the light) are negated -> N.L = -1,
    # ambient only: 0.1 * 0.8 = 0.08. With normals -z they become +z: 0.1*0.8 + 0.7*0.8 = 0.64.
    for mode in ("flat", "gouraud", "phong"):
        for nz, expect in ((1.0, 0.08), (-1.0, 0.64)):
            if mode == "flat":
                # flat ignores vertex normals: the clockwise face's N_f is -z, negated -> +z
                expect = 0.64
            prep = _prep(pos, faces, normals=np.tile([0, 0, nz], (4, 1)), width=3, height=3,
                         ortho_height=2.0, dir_lights=lights, objects=[dict(two_sided=True)], mode=mode)
            np.testing.assert_allclose(render(prep).color, expect, atol=1e-12)


def test_gouraud_vertex_without_normal_gets_ambient_only():
    # One vertex of three has no normal (zero row): its colour is ka Cd = 0.08; the others
    # 0.08 + 0.7 * 0.8 = 0.64. At the centroid-ish pixel the colour is sum b_k C_k.
    pos = [(-4, -4, 0), (4, -4, 0), (0, 4, 0)]
    normals = [(0, 0, 1), (0, 0, 0), (0, 0, 1)]
    prep = _prep(pos, [(0, 1, 2)], normals=normals, width=8, height=8, ortho_height=8.0,
                 dir_lights=[((0, 0, 1), (1, 1, 1))], mode="gouraud")
    img = render(prep)
    drawn = img.triangle == 0
    b = img.weights[drawn]
    expect = 0.64 * (b[:, 0] + b[:, 2]) + 0.08 * b[:, 1]
    np.testing.assert_allclose(img.color[drawn][:, 0], expect, atol=1e-12)


# ---------------------------------------------------------------------------
# phong on a sphere
# ---------------------------------------------------------------------------


def uv_sphere(rings, segments):
    """Unit sphere with its poles on the z axis: positions = normals (V, 3), faces CCW outward."""
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]
    phi = np.arange(segments) * 2 * np.pi / segments
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    pos = np.concatenate([[[0, 0, 1]], ring, [[0, 0, -1]]])
    south = len(pos) - 1
    faces = []
    for s in range(segments):
        s1 = (s + 1) % segments
        faces.append((0, 1 + s, 1 + s1))
        for r in range(rings - 3 + 1):
            a, b = 1 + r * segments + s, 1 + r * segments + s1
            c, d = a + segments, b + segments
            faces += [(a, c, d), (a, d, b)]
        last = 1 + (rings - 2) * segments
        faces.append((south, last + s1, last + s))
    return pos, np.array(faces)


def test_phong_sphere_highlight_and_shape():
    # Orthographic view down -z of the unit sphere, light along +z (from the camera): at the
    # front pole N = L = V = R = +z, so C = (ka + kd) Cd + ks Cs = 0.6 Cd + 0.3 = (0.78, 0.54, 0.42).
    # The centre pixel of a 33x33 image looks exactly at the pole vertex.
    pos, faces = uv_sphere(64, 128)
    mat = dict(color=(0.8, 0.4, 0.2), ka=0.1, kd=0.5, ks=0.3, shininess=20.0)
    W = 33
    prep = _prep(pos, faces, normals=pos, width=W, height=W, ortho_height=2.2, objects=[mat],
                 dir_lights=[((0, 0, 1), (1, 1, 1))], mode="phong")
    img = render(prep)
    np.testing.assert_allclose(img.color[16, 16], [0.78, 0.54, 0.42], atol=1e-9)
    # elsewhere: the analytic sphere normal at (x, y), N.L = z, R.V = 2 z^2 - 1
    i, j = np.meshgrid(np.arange(W), np.arange(W))
    x = ((i + 0.5) / W * 2 - 1) * 1.1
    y = (1 - (j + 0.5) / W * 2) * 1.1
    r2 = x * x + y * y
    inner = r2 < 0.8
    z = np.sqrt(np.maximum(1 - r2, 0))
    cd = np.array(mat["color"])
    C = (0.1 + 0.5 * z[..., None]) * cd + 0.3 * np.maximum(2 * z * z - 1, 0)[..., None] ** 20
    assert (img.triangle[inner] >= 0).all()
    np.testing.assert_allclose(img.color[inner], C[inner], atol=0.01)


def test_no_nan_anywhere_with_a_light_at_a_vertex():
    pos, faces = quad(-1, -1, 1, 1)
    for mode in ("flat", "gouraud", "phong"):
        prep = _prep(pos, faces, width=16, height=16, mode=mode, objects=[dict(ks=0.5, shininess=0.0)],
                     point_lights=[((-1, -1, 0), (1, 1, 1), (0, 0, 1))])
        img = render(prep)
        assert np.isfinite(img.color).all()
        assert ((img.color >= 0) & (img.color <= 1)).all()


def test_empty_and_invisible_scenes_draw_background():
    bg = (0.25, 0.5, 0.75)
    empty = _prep(np.zeros((0, 3)), np.zeros((0, 3), np.int64), width=5, height=4, background=bg)
    behind = _prep([(-1, -1, 5), (1, -1, 5), (0, 1, 5)], [(0, 1, 2)], width=5, height=4, background=bg)
    for prep in (empty, behind):  # the second lies wholly behind the eye at z = 3
        img = render(prep)
        assert (img.triangle == -1).all() and (img.fan == -1).all()
        assert np.isinf(img.depth).all() and np.isnan(img.weights).all()
        np.testing.assert_array_equal(img.color, np.broadcast_to(bg, (4, 5, 3)))


def test_triangle_map_holds_global_face_ids():
    # Faces left out upstream (zero area) leave gaps in face_ids; the map reports the ids.
    pos, faces = quad(-4, -4, 4, 4)
    prep = _prep(pos, faces, width=8, height=8, ortho_height=8.0)
    prep.face_ids = np.array([3, 7])
    prep.total_faces = 8
    img = render(prep)
    assert set(np.unique(img.triangle)) == {3, 7}


def test_huge_floor_in_perspective_covers_exactly_the_lower_half():
    # A floor y = -1 reaching 1e7 in every direction, eye at the origin looking down -z.
    # Near clipping cuts it at z = -0.01, where it projects ~1e4 image heights below the
    # image, through the guard band. Its far edge z = -1e7 projects to yn = -1e-7, so every
    # pixel centre below the horizon (yn < 0: rows H/2..H-1) is covered, none above.
    W, H = 24, 16
    r = 1e7
    pos, faces = quad(-r, -r, r, r)
    pos = [(x, -1.0, -y) for x, y, _ in pos]  # the xy quad laid onto the floor, facing +y
    prep = _prep(pos, faces, normals=np.tile([0, 1, 0], (4, 1)), width=W, height=H, eye=(0, 0, 0),
                 target=(0, 0, -1), near=0.01, far=1e9, dir_lights=[((0, 1, 0), (1, 1, 1))], mode="phong")
    img = render(prep)
    expect = np.zeros((H, W), bool)
    expect[H // 2 :] = True
    np.testing.assert_array_equal(img.triangle >= 0, expect)
    assert np.isfinite(img.color).all()
    # kd * N.L * Cd + ka * Cd = (0.7 + 0.1) * 0.8 everywhere on the floor
    np.testing.assert_allclose(img.color[expect], 0.64, atol=1e-9)

"""Ground truth by ray casting: hand-computed pixels, exact silhouettes, the torus quartic."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polyshade.science import truth
from polyshade.errors import InputError
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene

ORTHO = Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=3.0)


def scene(objects, lights=(), camera=ORTHO, size=(33, 33), **kw):
    return Scene(image=Image(width=size[0], height=size[1]), camera=camera, lights=list(lights),
                 objects=list(objects), **kw)


def test_sphere_centre_facing_the_light_by_hand():
    # N = L = V = +z at the centre: C = ka Cd + kd Cd + ks Cs, depth = 3 - 1
    mat = Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.2, shininess=10.0)
    s = scene([Object(primitive="icosphere", material=mat)], [Light(type="directional", direction=(0.0, 0.0, -1.0))])
    t = truth.render(s)
    c = t.color[16, 16]
    np.testing.assert_allclose(c, [0.8 * 0.8 + 0.2, 0.8 * 0.3 + 0.2, 0.8 * 0.2 + 0.2], atol=1e-12)
    np.testing.assert_allclose(t.specular[16, 16], [0.2, 0.2, 0.2], atol=1e-12)
    assert t.depth[16, 16] == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(t.normal[16, 16], [0.0, 0.0, 1.0], atol=1e-12)


def test_off_centre_pixel_by_hand():
    # pixel (20, 16) of 33 px over 3 world units: x = (20.5 / 33 * 2 - 1) * 1.5, N = (x, 0, sqrt(1 - x^2))
    mat = Material(ka=0.0, kd=1.0, ks=0.0)
    s = scene([Object(primitive="uv_sphere", material=mat)], [Light(type="directional", direction=(0.0, 0.0, -1.0))],
              ambient=(0.0, 0.0, 0.0))
    t = truth.render(s)
    x = (20.5 / 33 * 2 - 1) * 1.5
    nz = math.sqrt(1 - x * x)
    np.testing.assert_allclose(t.color[16, 20], np.array(mat.color) * nz, atol=1e-12)
    assert t.depth[16, 20] == pytest.approx(3.0 - nz, abs=1e-12)


def test_perspective_silhouette_radius_from_geometry():
    # a sphere of radius r at distance d subtends asin(r / d): the pixels whose
    # centre ray is within that angle of the axis are covered, no others
    W, H, r, d, fov = 96, 64, 1.0, 4.0, 45.0
    cam = Camera(eye=(0.0, 0.0, d), fov_y=fov)
    t = truth.render(scene([Object(primitive="icosphere", params={"radius": r})], camera=cam, size=(W, H)))
    f = 1 / math.tan(math.radians(fov) / 2)
    xn = 2 * (np.arange(W) + 0.5) / W - 1
    yn = 1 - 2 * (np.arange(H) + 0.5) / H
    X, Y = np.meshgrid(xn * W / H / f, yn / f)
    tan2 = X**2 + Y**2  # tan^2 of the ray's angle off the axis
    expect = tan2 < math.tan(math.asin(r / d)) ** 2
    assert (t.mask == expect).all()
    radius_px = math.tan(math.asin(r / d)) * f * H / 2
    assert abs(t.mask[H // 2].sum() - 2 * radius_px) <= 2


def test_ellipsoid_and_transform():
    # scale (2, 1, 1) then rotate 90 degrees about z: semi-axes 1 along x, 2 along y
    s = scene([Object(primitive="icosphere", scale=(2.0, 1.0, 1.0), rotate=(0.0, 0.0, 90.0), translate=(0.0, 0.1, 0.0))],
              camera=Camera(type="orthographic", eye=(0.0, 0.0, 5.0), height=5.0), size=(41, 41))
    t = truth.render(s)
    c = (np.arange(41) + 0.5) / 41 * 5.0 - 2.5
    X, Y = np.meshgrid(c, -c)
    inside = X**2 + ((Y - 0.1) / 2.0) ** 2
    assert (t.mask[inside < 1 - 1e-9] == 1).all() and (t.mask[inside > 1 + 1e-9] == 0).all()
    # normal at the hit is the gradient of the implicit function, unit length
    hit = t.mask
    n = t.normal[hit]
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)


def test_torus_from_above_is_an_annulus():
    s = scene([Object(primitive="torus", params={"major": 1.0, "minor": 0.25})],
              camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=3.0), size=(61, 61))
    t = truth.render(s)
    c = (np.arange(61) + 0.5) / 61 * 3.0 - 1.5
    X, Y = np.meshgrid(c, -c)
    rho = np.hypot(X, Y)
    inside = np.abs(rho - 1.0) < 0.25
    edge = np.abs(np.abs(rho - 1.0) - 0.25) < 1e-9
    assert (t.mask[~edge] == inside[~edge]).all()
    # depth: the top of the tube, 3 - sqrt(r^2 - (rho - R)^2)
    np.testing.assert_allclose(t.depth[inside], 3 - np.sqrt(0.25**2 - (rho[inside] - 1) ** 2), atol=1e-9)


def test_torus_quartic_roots_are_exact():
    rng = np.random.default_rng(1)
    K = 2000
    o = rng.normal(size=(K, 3)) * 3
    d = -o + rng.normal(size=(K, 3)) * 0.8  # towards the torus, roughly
    roots = truth._torus_roots(o, d, 1.0, 0.3)
    found = ~np.isnan(roots)
    assert found.sum() > 1000
    p = o[:, None, :] + roots[..., None] * d[:, None, :]
    f = (np.sum(p**2, -1) + 1.0 - 0.09) ** 2 - 4.0 * (p[..., 0] ** 2 + p[..., 1] ** 2)
    # |grad f| ~ 1 near the surface; residual / gradient = distance off the surface
    assert np.nanmax(np.abs(f)) < 1e-9
    # against a dense sign-change search along each ray for a sample of rays
    for k in range(0, K, 97):
        ts = np.linspace(-10, 10, 200001)
        q = o[k] + ts[:, None] * d[k]
        g = (np.sum(q**2, 1) + 0.91) ** 2 - 4 * (q[:, 0] ** 2 + q[:, 1] ** 2)
        changes = ts[np.nonzero(np.diff(np.sign(g)))[0]]
        got = np.sort(roots[k][~np.isnan(roots[k])])
        assert len(got) >= len(changes)
        for c in changes:
            assert np.min(np.abs(got - c)) < 1e-3


def test_unsupported_object_is_a_clear_error():
    s = scene([Object(primitive="box")])
    with pytest.raises(InputError, match=r"object\[0\].*box"):
        truth.render(s)
    assert "box" in truth.supported(s)
    assert truth.supported(scene([Object(primitive="torus")])) is None


def test_supersampled_coverage_is_fractional_and_consistent():
    s = scene([Object(primitive="icosphere")], [Light(type="directional")], size=(16, 16))
    t1, t4 = truth.render(s), truth.render(s, samples=4)
    big = truth.render(s.replace(width=64, height=64))
    np.testing.assert_allclose(t4.color, truth.box_filter(big.color, 4))
    assert ((t4.coverage > 0) & (t4.coverage < 1)).any()
    assert abs(t4.coverage.sum() - math.pi * (16 / 3) ** 2) < abs(t1.coverage.sum() - math.pi * (16 / 3) ** 2) + 1


def test_fine_tessellation_phong_converges_to_truth(renderer):
    s = scene([Object(primitive="icosphere", params={"subdivisions": 6})],
              [Light(type="directional", direction=(-1.0, -0.5, -1.0))], camera=Camera(), size=(64, 64))
    t = truth.render(s)
    f = renderer.render(s, mode="phong", precision="fp32")
    both = t.mask & (f.visibility >= 0)
    assert both.sum() > 0.97 * t.mask.sum()
    err = np.sqrt(np.mean((f.color[both] - t.color[both]) ** 2))
    assert err < 1e-3


def test_coverage_is_the_discs_area():
    """A unit sphere seen from distance 3 with fov_y 45 at 64 x 64: its silhouette is a disc of radius
    32 tan(asin(1/3)) / tan(22.5 deg) = 27.31 px, area pi r^2 = 2343 px. With 8 x 8 rays a pixel the
    coverage sums to that within 0.3% (the sampling error of an edge pixel is under 1/64 of it) and
    edge pixels are partly covered."""
    scene = Scene(image=Image(width=64, height=64), camera=Camera(eye=(0.0, 0.0, 3.0)),
                  objects=[Object(primitive="icosphere")])
    c = truth.coverage(scene, samples=8)
    r = 32 * math.tan(math.asin(1 / 3)) / math.tan(math.radians(22.5))
    assert c.sum() == pytest.approx(math.pi * r * r, rel=3e-3)
    assert ((c > 0) & (c < 1)).sum() > 100 and c.min() >= 0 and c.max() <= 1


def test_truth_has_its_own_transform_camera_and_lighting():
    # the truth must not borrow what it is meant to check: no import of the
    # scene's transform or camera, nor of the reference's lighting
    import ast
    from pathlib import Path

    src = Path(truth.__file__).read_text()
    names = set()
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, ast.ImportFrom):
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    assert not {"polyshade.scene.prepare", "polyshade.scene.camera", "polyshade.science.reference"} & names, names


def test_truth_pixel_by_hand_on_a_rotated_stretched_ellipsoid():
    # unit sphere scaled (2, 1, 1), then rotated 90 degrees about Z: semi-axes 1 along x, 2 along y:
    #   x^2 + y^2 / 4 + z^2 = 1 in world space.
    # Orthographic camera from +z, vertical extent 4 over 20 x 20 pixels: pixel (col 12, row 9) has its
    # centre ray at x = -2 + 12.5 * 0.2 = 0.5, y = 2 - 9.5 * 0.2 = 0.1, along -z.
    # Hit: z = sqrt(1 - 0.25 - 0.0025) = sqrt(0.7475); normal = grad / |grad|, grad = (x, y / 4, z).
    # Light along -z: L = (0, 0, 1); V = (0, 0, 1); R = 2 (N.L) N - L.
    mat = Material(color=(0.6, 0.4, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=8.0)
    s = Scene(image=Image(width=20, height=20),
              camera=Camera(type="orthographic", eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), height=4.0),
              ambient=(1.0, 1.0, 1.0), lights=[Light(type="directional", direction=(0.0, 0.0, -1.0))],
              objects=[Object(primitive="icosphere", scale=(2.0, 1.0, 1.0), rotate=(0.0, 0.0, 90.0), material=mat)])
    t = truth.render(s)
    z = np.sqrt(1 - 0.25 - 0.0025)
    n = np.array([0.5, 0.1 / 4, z])
    n /= np.linalg.norm(n)
    ndl = n[2]
    rv = 2 * ndl * n[2] - 1.0
    expected = 0.1 * np.array(mat.color) + 0.7 * ndl * np.array(mat.color) + 0.5 * rv ** 8
    np.testing.assert_allclose(t.normal[9, 12], n, atol=1e-9)
    np.testing.assert_allclose(t.depth[9, 12], 5.0 - z, atol=1e-9)
    np.testing.assert_allclose(t.color[9, 12], expected, atol=1e-9)

"""GPU pixels of a rotated, non-uniformly scaled, translated object under a perspective camera, by hand.

Set-up (every number below is worked out in this file; nothing comes from polyshade):

- a square written as an OBJ file, object space: v0 (-1, -1, 1), v1 (1, -1, -1),
  v2 (1, 1, -1), v3 (-1, 1, 1): the plane x + z = 0, faces (0, 1, 2) and
  (0, 2, 3), counter-clockwise about n_obj = cross(v1 - v0, v2 - v0) / |.| =
  (4, 0, 4) / |(4, 0, 4)| = (1, 0, 1) / sqrt(2); a flat square, so every
  vertex normal ("average") is n_obj;
- the object transform: scale (2, 1, 1), then rotate -30 degrees about Y, then
  translate (0, 0, -1);
- the camera: perspective, eye (0, 0, 2), target the origin, up +y, fov_y 90
  degrees, a 32 x 32 image; so the eye axes are the world axes, tan(fov_y / 2)
  = 1 and aspect 1: the ray through the centre of pixel (col i, row j) leaves
  the eye along D = (xn, yn, -1) with xn = 2 (i + 0.5) / 32 - 1, yn = 1 - 2 (j + 0.5) / 32;
- one directional light travelling along (-1, -0.5, -1), intensity 0.9, and a
  point light at (1, 1, 2), intensity 1, attenuation (1, 0, 0.1); ambient 1;
- material Cd (0.8, 0.5, 0.3), Cs (1, 1, 1), ka 0.1, kd 0.7, ks 0.4, shininess 20.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene

SQUARE = """\
v -1 -1 1
v 1 -1 -1
v 1 1 -1
v -1 1 1
f 1 2 3
f 1 3 4
"""
MAT = Material(color=(0.8, 0.5, 0.3), specular_color=(1.0, 1.0, 1.0), ka=0.1, kd=0.7, ks=0.4, shininess=20.0)
EYE = np.array([0.0, 0.0, 2.0])
# The error bounds each precision keeps on ordinary scenes (docs/stability.md).
BOUND = {"fp64": 1e-6, "fp32": 1e-4, "fp16": 0.08}
# (col, row) of pixels well inside face 0 (object y < x) and face 1
PIXELS = [(22, 17), (25, 14), (16, 19), (8, 13), (12, 15), (18, 12)]


def scene(tmp_path):
    path = tmp_path / "square.obj"
    path.write_text(SQUARE)
    return Scene(
        image=Image(width=32, height=32),
        camera=Camera(type="perspective", eye=tuple(EYE), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=90.0,
                      near=0.5, far=20.0),
        ambient=(1.0, 1.0, 1.0),
        lights=[Light(type="directional", direction=(-1.0, -0.5, -1.0), intensity=(0.9, 0.9, 0.9)),
                Light(type="point", position=(1.0, 1.0, 2.0), intensity=(1.0, 1.0, 1.0), attenuation=(1.0, 0.0, 0.1))],
        objects=[Object(mesh=str(path), scale=(2.0, 1.0, 1.0), rotate=(0.0, -30.0, 0.0), translate=(0.0, 0.0, -1.0),
                        material=MAT)],
    )


# --- the transform, by hand ------------------------------------------------------------------------
C30, S30 = math.cos(math.radians(-30)), math.sin(math.radians(-30))  # sqrt(3)/2, -1/2


def to_world(p):
    # scale (2, 1, 1): (2x, y, z); rotate about Y: (x c + z s, y, -x s + z c); translate (0, 0, -1)
    x, y, z = 2.0 * p[0], p[1], p[2]
    return np.array([x * C30 + z * S30, y, -x * S30 + z * C30 - 1.0])


def to_object(P):
    # the inverse, step by step: untranslate, rotate by -30 degrees about Y, unscale
    x, y, z = P[0], P[1], P[2] + 1.0
    x, z = x * C30 - z * S30, x * S30 + z * C30
    return np.array([x / 2.0, y, z])


# The normal goes by the inverse transpose R S^-1: S^-1 (1, 0, 1) = (1/2, 0, 1), then rotated:
#   (0.5 c + 1 s, 0, -0.5 s + 1 c) = (0.5 * 0.866025 - 0.5, 0, 0.25 + 0.866025) = (-0.066987, 0, 1.116025),
# length sqrt(0.004487 + 1.245513) = sqrt(1.25) = 1.118034:  N = (-0.059915, 0, 0.998203).
N = np.array([0.5 * C30 + S30, 0.0, -0.5 * S30 + C30]) / math.sqrt(1.25)
ORIGIN = np.array([0.0, 0.0, -1.0])  # the object's origin, on the plane


def phong(P, Nrm, V):
    """The contract's lighting, written out for one point (scalars and 3-vectors)."""
    cd, cs = np.array(MAT.color), np.array(MAT.specular_color)
    c = MAT.ka * 1.0 * cd
    lights = []
    L = -np.array([-1.0, -0.5, -1.0]) / math.sqrt(1 + 0.25 + 1)  # directional: normalize(-direction)
    lights.append((L, 0.9))
    D = np.array([1.0, 1.0, 2.0]) - P  # point: towards the light, divided by 1 + 0.1 d^2
    d = math.sqrt(D @ D)
    lights.append((D / d, 1.0 / (1.0 + 0.1 * d * d)))
    for L, I in lights:
        ndl = Nrm @ L
        R = 2.0 * ndl * Nrm - L
        spec = max(0.0, R @ V) ** MAT.shininess if ndl > 0 else 0.0
        c = c + I * (MAT.kd * max(0.0, ndl) * cd + MAT.ks * spec * cs)
    return np.clip(c, 0.0, 1.0)


def ray_hit(i, j):
    """World point where the centre ray of pixel (col i, row j) meets the square's plane."""
    xn, yn = 2.0 * (i + 0.5) / 32 - 1.0, 1.0 - 2.0 * (j + 0.5) / 32
    D = np.array([xn, yn, -1.0])  # fov 90, aspect 1: tan(45) = 1 scales nothing
    t = N @ (ORIGIN - EYE) / (N @ D)  # N.(O + t D - origin) = 0
    return EYE + t * D


def test_the_hand_transform_is_the_contract():
    # the corners land where the written-out steps put them, and the plane's normal is N
    w = [to_world(np.array(v, float)) for v in ((-1, -1, 1), (1, -1, -1), (1, 1, -1))]
    n = np.cross(w[1] - w[0], w[2] - w[0])
    np.testing.assert_allclose(n / np.linalg.norm(n), N, atol=1e-12)
    np.testing.assert_allclose(N, [-0.059915, 0.0, 0.998203], atol=1e-6)
    for i, j in PIXELS:
        p = to_object(ray_hit(i, j))
        assert abs(p[0] + p[2]) < 1e-12 and max(abs(p[0]), abs(p[1])) < 0.9  # on the plane, well inside


@pytest.mark.parametrize("precision", ["fp32", "fp64", "fp16"])
def test_phong_pixels_by_hand(renderer, tmp_path, precision):
    f = renderer.render(scene(tmp_path), mode="phong", precision=precision)
    for i, j in PIXELS:
        P = ray_hit(i, j)
        p = to_object(P)
        face = 0 if p[1] < p[0] else 1  # the diagonal v0 v2 is y = x in object space
        assert f.visibility[j, i] == face, (i, j)
        V = (EYE - P) / np.linalg.norm(EYE - P)
        np.testing.assert_allclose(f.color[j, i], phong(P, N, V), atol=BOUND[precision], err_msg=str((i, j)))


@pytest.mark.parametrize("precision", ["fp32", "fp64", "fp16"])
def test_flat_pixels_by_hand(renderer, tmp_path, precision):
    # flat: one evaluation per face at its world centroid, with the face normal N
    f = renderer.render(scene(tmp_path), mode="flat", precision=precision)
    corners = [np.array(v, float) for v in ((-1, -1, 1), (1, -1, -1), (1, 1, -1), (-1, 1, 1))]
    for face, (a, b, c) in enumerate([(0, 1, 2), (0, 2, 3)]):
        Pc = (to_world(corners[a]) + to_world(corners[b]) + to_world(corners[c])) / 3.0
        expected = phong(Pc, N, (EYE - Pc) / np.linalg.norm(EYE - Pc))
        drawn = f.visibility == face
        assert drawn.sum() > 50
        np.testing.assert_allclose(f.color[drawn], np.broadcast_to(expected, f.color[drawn].shape),
                                   atol=BOUND[precision])


def test_the_pixels_differ_across_the_square(renderer, tmp_path):
    # the check is not of a constant: V and the point light's L vary, so do the hand values
    vals = np.array([phong(ray_hit(i, j), N, (EYE - ray_hit(i, j)) / np.linalg.norm(EYE - ray_hit(i, j)))
                     for i, j in PIXELS])
    assert np.ptp(vals, axis=0).max() > 0.05

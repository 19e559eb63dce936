"""Pixels of the GPU image checked against values worked out by hand.

Common set-up: an orthographic camera at (0, 0, 5) looking at the origin,
vertical extent 2, an 8 x 8 image, so that world x = (col + 0.5) / 4 - 1 and
world y = 1 - (row + 0.5) / 4 at pixel centres, and V = (0, 0, 1) (the
orthographic view vector). Ambient intensity 1. Every expected number is
written out below; none comes from polyshade.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene

TOL = 1e-5  # float32 shading arithmetic


def ortho_scene(objects, lights, **image):
    return Scene(
        image=Image(width=8, height=8, **image),
        camera=Camera(type="orthographic", eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), height=2.0),
        ambient=(1.0, 1.0, 1.0),
        lights=lights,
        objects=objects,
    )


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_directional_light_at_known_angle(renderer, mode):
    # plane facing +z, N = (0, 0, 1); light travels along (-3, 0, -4), so
    # L = (3, 0, 4) / 5 = (0.6, 0, 0.8), N.L = 0.8;
    # R = 2 (N.L) N - L = (0, 0, 1.6) - (0.6, 0, 0.8) = (-0.6, 0, 0.8), R.V = 0.8;
    # shininess 3: 0.8^3 = 0.512.
    # Cd = (0.5, 0.25, 1), Cs = (1, 1, 1), ka = 0.2, kd = 0.5, ks = 0.25:
    # C = 0.2 Cd + 0.5 * 0.8 Cd + 0.25 * 0.512 = 0.6 Cd + 0.128 = (0.428, 0.278, 0.728)
    # The plane (size 4) covers the whole image; every pixel has this colour.
    mat = Material(color=(0.5, 0.25, 1.0), specular_color=(1.0, 1.0, 1.0), ka=0.2, kd=0.5, ks=0.25, shininess=3.0)
    scene = ortho_scene([Object(primitive="plane", params={"size": 4.0}, material=mat)],
                        [Light(type="directional", direction=(-3.0, 0.0, -4.0), intensity=(1.0, 1.0, 1.0))])
    f = renderer.render(scene, mode=mode)
    expected = np.array([0.428, 0.278, 0.728])
    assert (f.visibility >= 0).all()
    np.testing.assert_allclose(f.color[3, 4], expected, atol=TOL)
    np.testing.assert_allclose(f.color.reshape(-1, 3), np.broadcast_to(expected, (64, 3)), atol=TOL)
    # 8 bit: floor(255 c + 0.5): 109.14 -> 109, 70.89 -> 71, 185.64 -> 186
    assert f.image[3, 4].tolist() == [109, 71, 186]


FLAT_MAT = Material(color=(0.5, 0.25, 1.0), specular_color=(1.0, 1.0, 1.0), ka=0.2, kd=0.6, ks=0.2, shininess=2.0)


def test_flat_point_light_at_centroid(renderer):
    # plane size 6: faces (0, 1, 2) = (-3,-3,0), (3,-3,0), (3,3,0) and (0, 2, 3).
    # Face 0 covers y < x. Its centroid is (1, -1, 0), N_f = (0, 0, 1).
    # Point light at (1, -1, 2), attenuation (1, 0, 0.25):
    #   d = 2, 1 + 0.25 * 4 = 2, I = 1 / 2; L = (0, 0, 1), N.L = 1, R = (0, 0, 1), R.V = 1.
    #   C = 0.2 Cd + 0.5 (0.6 Cd + 0.2) = 0.5 Cd + 0.1 = (0.35, 0.225, 0.6)
    # Face 1 (y > x), centroid (-1, 1, 0): D = (2, -2, 2), d^2 = 12, 1 + 0.25 * 12 = 4, I = 1/4;
    #   L = (1, -1, 1)/sqrt3, N.L = 1/sqrt3, R = (-1, 1, 1)/sqrt3, R.V = 1/sqrt3, ^2 = 1/3.
    #   C = 0.2 Cd + 0.25 (0.6/sqrt3 Cd + 0.2/3)
    scene = ortho_scene([Object(primitive="plane", params={"size": 6.0}, material=FLAT_MAT)],
                        [Light(type="point", position=(1.0, -1.0, 2.0), attenuation=(1.0, 0.0, 0.25))])
    f = renderer.render(scene, mode="flat")
    cd = np.array([0.5, 0.25, 1.0])
    c0 = np.array([0.35, 0.225, 0.6])
    c1 = 0.2 * cd + 0.25 * (0.6 / math.sqrt(3) * cd + 0.2 / 3)
    # pixel (col 6, row 6): x = 0.625, y = -0.625 (face 0); (col 1, row 1): x = -0.625, y = 0.625 (face 1)
    assert f.visibility[6, 6] == 0 and f.visibility[1, 1] == 1
    np.testing.assert_allclose(f.color[6, 6], c0, atol=TOL)
    np.testing.assert_allclose(f.color[1, 1], c1, atol=TOL)
    # flat: one colour per face, over all of it
    np.testing.assert_allclose(f.color[f.visibility == 0], np.broadcast_to(c0, f.color[f.visibility == 0].shape), atol=TOL)
    np.testing.assert_allclose(f.color[f.visibility == 1], np.broadcast_to(c1, f.color[f.visibility == 1].shape), atol=TOL)


def test_flat_point_light_without_falloff(renderer):
    # as above with the default attenuation (1, 0, 0): I = 1 at the centroid (1, -1, 0) of face 0:
    # C = 0.2 Cd + 0.6 Cd + 0.2 = 0.8 Cd + 0.2 = (0.6, 0.4, 1.0)
    scene = ortho_scene([Object(primitive="plane", params={"size": 6.0}, material=FLAT_MAT)],
                        [Light(type="point", position=(1.0, -1.0, 2.0))])
    f = renderer.render(scene, mode="flat")
    assert f.visibility[6, 6] == 0
    np.testing.assert_allclose(f.color[6, 6], [0.6, 0.4, 1.0], atol=TOL)


# A square [-1, 1]^2 at z = 0, exactly filling the image, with stored vertex
# normals: v0 = (-1,-1) and v3 = (-1, 1) have N = (0, 0, 1), v1 = (1, -1) and
# v2 = (1, 1) have N = (1, 0, 0). Faces (v0, v1, v2) (covers y < x) and (v0, v2, v3).
SQUARE_OBJ = """\
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vn 0 0 1
vn 1 0 0
vn 1 0 0
vn 0 0 1
f 1//1 2//2 3//3
f 1//1 3//3 4//4
"""
# Light along (0, 0, -1): L = (0, 0, 1), intensity 1.5. Cd = (1, 0.5, 0.25), ka = 0.2, kd = 1, ks = 0.
# Pixel (col 5, row 6): x = 5.5/4 - 1 = 0.375, y = 1 - 6.5/4 = -0.625, in face 0.
# Barycentrics in face 0: x = 1 - 2 b0, y = 2 b2 - 1  ->  b0 = 0.3125, b2 = 0.1875, b1 = 0.5.
SQUARE_MAT = Material(color=(1.0, 0.5, 0.25), ka=0.2, kd=1.0, ks=0.0, shininess=1.0)
SQUARE_LIGHT = Light(type="directional", direction=(0.0, 0.0, -1.0), intensity=(1.5, 1.5, 1.5))


def square_scene(tmp_path):
    path = tmp_path / "square.obj"
    path.write_text(SQUARE_OBJ)
    return ortho_scene([Object(mesh=str(path), normals="file", material=SQUARE_MAT)], [SQUARE_LIGHT])


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
def test_gouraud_interpolates_clamped_vertex_colours(renderer, tmp_path, interpolation):
    # v0: N.L = 1: 0.2 Cd + 1.5 Cd = 1.7 Cd = (1.7, 0.85, 0.425) -> clamped (1, 0.85, 0.425)
    # v1, v2: N.L = 0: 0.2 Cd = (0.2, 0.1, 0.05)
    # pixel: 0.3125 (1, 0.85, 0.425) + 0.6875 (0.2, 0.1, 0.05)
    #      = (0.3125 + 0.1375, 0.265625 + 0.06875, 0.1328125 + 0.034375) = (0.45, 0.334375, 0.1671875)
    # (without the per-vertex clamp it would be 0.825 Cd = (0.825, 0.4125, 0.20625))
    f = renderer.render(square_scene(tmp_path), mode="gouraud", interpolation=interpolation)
    assert f.visibility[6, 5] == 0
    np.testing.assert_allclose(f.color[6, 5], [0.45, 0.334375, 0.1671875], atol=TOL)
    # 8 bit: 114.75 + 0.5 -> 115, 85.27 -> 85, 42.63 -> 43
    assert f.image[6, 5].tolist() == [115, 85, 43]


@pytest.mark.parametrize("interpolation", ["perspective", "screen"])
def test_phong_renormalizes_interpolated_normal(renderer, tmp_path, interpolation):
    # N = 0.3125 (0, 0, 1) + 0.6875 (1, 0, 0) = (0.6875, 0, 0.3125), |N| = sqrt(0.5703125)
    # N.L = 0.3125 / sqrt(0.5703125) = 0.413803...
    # C = 0.2 Cd + 1.5 * 0.413803 Cd = 0.820705 Cd = (0.820705, 0.410352, 0.205176)
    # (without renormalizing, N.L = 0.3125: C = 0.66875 Cd)
    ndl = 0.3125 / math.sqrt(0.6875**2 + 0.3125**2)
    expected = (0.2 + 1.5 * ndl) * np.array([1.0, 0.5, 0.25])
    f = renderer.render(square_scene(tmp_path), mode="phong", interpolation=interpolation)
    assert f.visibility[6, 5] == 0
    np.testing.assert_allclose(expected, [0.820705, 0.410352, 0.205176], atol=1e-6)  # the arithmetic above
    np.testing.assert_allclose(f.color[6, 5], expected, atol=TOL)


def test_background_and_srgb(renderer):
    # nothing drawn: every pixel is the background; sRGB of 0.5 linear:
    # 1.055 * 0.5^(1/2.4) - 0.055 = 0.735357, * 255 = 187.52 -> 188; 0.0 -> 0; 1.0 -> 255
    scene = ortho_scene([], [], background=(0.5, 0.0, 1.0), srgb=True)
    f = renderer.render(scene, mode="phong")
    assert (f.visibility == -1).all()
    np.testing.assert_array_equal(f.color.reshape(-1, 3), np.broadcast_to(np.float32([0.5, 0.0, 1.0]), (64, 3)))
    assert f.image[0, 0].tolist() == [188, 0, 255]

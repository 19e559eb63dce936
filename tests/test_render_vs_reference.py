"""Every shading mode and both interpolations against the float64 reference.

Each scene is rendered by the GPU pipeline (lavapipe) and by
``polyshade.science.reference`` and compared with ``imagecheck.compare``: the visible
triangle must agree on every pixel (bound 0: both snap to the same 1/256 px
grid and use the same exact integer edge tests and float32 depth), and the
linear colour within 1/255 on interior pixels.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from imagecheck import compare
from palette import BLUE, DULL, GREEN, INTERPOLATIONS, LAMP, MODES, RED, SUN
from polyshade.science import reference
from polyshade.scene.prepare import prepare
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from rasterizers import renderer  # noqa: F401  (every test over both rasterizers)



def icosphere(tmp_path):
    return Scene(
        image=Image(width=96, height=96),
        lights=[SUN],
        objects=[Object(primitive="icosphere", params={"subdivisions": 2}, rotate=(15, 20, 0), material=RED)],
    )


def uv_sphere_point_light(tmp_path):
    # point light with linear and quadratic falloff, close to the surface
    return Scene(
        image=Image(width=120, height=90),
        camera=Camera(eye=(0.0, 0.5, 3.5)),
        lights=[Light(type="point", position=(1.2, 1.0, 1.6), intensity=(2.0, 1.8, 1.5), attenuation=(0.5, 0.4, 0.3))],
        objects=[Object(primitive="uv_sphere", params={"rings": 12, "segments": 24}, rotate=(30, 0, 10), material=GREEN)],
    )


def torus_two_lights(tmp_path):
    return Scene(
        image=Image(width=128, height=96),
        camera=Camera(eye=(0.0, 1.0, 3.0)),
        ambient=(0.6, 0.6, 0.7),
        lights=[SUN, LAMP],
        objects=[Object(primitive="torus", params={"major_sections": 24, "minor_sections": 12},
                        rotate=(60, 0, 20), material=BLUE)],
    )


def box_orthographic(tmp_path):
    return Scene(
        image=Image(width=80, height=80),
        camera=Camera(type="orthographic", eye=(1.0, 2.0, 4.0), height=2.4),
        lights=[SUN, Light(type="directional", direction=(1.0, 0.2, -0.5), intensity=(0.3, 0.4, 0.5))],
        objects=[Object(primitive="box", params={"extents": (1.2, 0.8, 1.0)}, rotate=(30, 45, 0), material=RED)],
    )


def cylinder_srgb_background(tmp_path):
    return Scene(
        image=Image(width=100, height=75, background=(0.2, 0.3, 0.4), srgb=True),
        camera=Camera(eye=(0.5, 1.5, 4.5), fov_y=40.0),
        lights=[SUN, LAMP],
        objects=[Object(primitive="cylinder", params={"radius": 0.7, "height": 1.6, "sections": 20},
                        rotate=(20, 0, 30), material=GREEN)],
    )


def plane_from_behind(tmp_path):
    # an open mesh (one square) with cull = "none", seen from behind: two-sided lighting
    return Scene(
        image=Image(width=96, height=72, background=(0.05, 0.05, 0.05)),
        camera=Camera(eye=(0.7, 0.8, -3.0)),
        lights=[Light(type="directional", direction=(0.3, -0.4, 1.0), intensity=(1.0, 1.0, 1.0)),
                Light(type="point", position=(-1.0, 1.0, -1.5), intensity=(0.8, 0.8, 0.8), attenuation=(1.0, 0.0, 0.2))],
        objects=[Object(primitive="plane", params={"size": 2.2}, rotate=(-20, 15, 10), cull="none", material=BLUE)],
    )


def _bowl(tmp_path):
    """An open hemisphere (icosphere faces with centroid z < 0.1) as an OBJ file."""
    m = trimesh.creation.icosphere(subdivisions=2)
    keep = m.triangles_center[:, 2] < 0.1
    bowl = trimesh.Trimesh(m.vertices, m.faces[keep], process=False)
    path = tmp_path / "bowl.obj"
    bowl.export(path)
    return str(path)


def bowl_obj_cull_none(tmp_path):
    # OBJ written by the test; open mesh seen from above its rim: the inside
    # (back faces, lit with negated normals) and the outside both show
    return Scene(
        image=Image(width=112, height=84),
        camera=Camera(eye=(0.0, 1.2, 3.0)),
        lights=[SUN, LAMP],
        objects=[Object(mesh=_bowl(tmp_path), rotate=(-50, 0, 0), cull="none", material=RED)],
    )


def capsule_obj(tmp_path):
    path = tmp_path / "capsule.obj"
    trimesh.creation.capsule(height=1.0, radius=0.5, count=[10, 10]).export(path)
    return Scene(
        image=Image(width=96, height=96),
        lights=[SUN, LAMP],
        objects=[Object(mesh=str(path), rotate=(70, 10, 30), material=GREEN, normals="area")],
    )


def cone_ply(tmp_path):
    path = tmp_path / "cone.ply"
    trimesh.creation.cone(radius=0.8, height=1.5, sections=18).export(path)
    return Scene(
        image=Image(width=90, height=120),
        camera=Camera(eye=(0.0, 0.5, 4.0)),
        lights=[SUN],
        objects=[Object(mesh=str(path), rotate=(-80, 0, 15), translate=(0.0, -0.5, 0.0), material=BLUE,
                        normals="angle")],
    )


def mirrored_torus(tmp_path):
    return Scene(
        image=Image(width=112, height=84),
        camera=Camera(eye=(0.0, 1.5, 3.0)),
        lights=[SUN, LAMP],
        objects=[Object(primitive="torus", params={"major_sections": 20, "minor_sections": 10},
                        rotate=(50, 20, 0), scale=(-1.0, 1.0, 1.0), material=RED),
                 Object(primitive="box", rotate=(10, 30, 0), translate=(1.2, 0.0, -0.5), scale=(0.6, -0.6, 0.6),
                        material=GREEN)],
    )


def overlapping_objects(tmp_path):
    # interpenetrating spheres and a box behind them: depth decides per pixel
    return Scene(
        image=Image(width=160, height=120, background=(0.1, 0.1, 0.15)),
        camera=Camera(eye=(0.3, 0.6, 4.0)),
        lights=[SUN, LAMP],
        objects=[
            Object(primitive="icosphere", params={"subdivisions": 2, "radius": 0.8}, translate=(-0.4, 0.0, 0.0), material=RED),
            Object(primitive="uv_sphere", params={"rings": 10, "segments": 20, "radius": 0.7},
                   translate=(0.4, 0.1, 0.2), material=GREEN),
            Object(primitive="box", params={"extents": (3.0, 2.0, 0.3)}, translate=(0.0, 0.0, -0.6),
                   rotate=(0, 10, 5), material=DULL),
        ],
    )


def ground_through_near_plane(tmp_path):
    # a large floor passing under and behind the eye: triangles clipped at the
    # near plane (vertices behind the eye), wide field of view
    return Scene(
        image=Image(width=128, height=96, background=(0.3, 0.4, 0.6)),
        camera=Camera(eye=(0.0, 0.6, 0.0), target=(0.0, 0.3, -2.0), fov_y=80.0, near=0.05),
        lights=[Light(type="point", position=(0.5, 1.0, -1.5), intensity=(1.5, 1.5, 1.5), attenuation=(1.0, 0.3, 0.3)),
                SUN],
        objects=[Object(primitive="plane", params={"size": 12.0}, rotate=(-90, 0, 0), material=DULL),
                 Object(primitive="icosphere", params={"subdivisions": 1, "radius": 0.4}, translate=(0.3, 0.4, -1.8),
                        material=BLUE)],
    )


def saturated_shininess_zero(tmp_path):
    # bright lights that clamp, shininess 0 (max(0, x)^0 = 1), orthographic from the side
    return Scene(
        image=Image(width=64, height=64),
        camera=Camera(type="orthographic", eye=(3.0, 0.5, 1.0), height=2.5),
        lights=[Light(type="directional", direction=(-1.0, -0.2, -0.3), intensity=(2.5, 2.0, 1.5)),
                Light(type="point", position=(1.5, -1.0, 1.0), intensity=(1.0, 1.0, 1.0), attenuation=(0.5, 0.0, 0.1))],
        objects=[Object(primitive="icosphere", params={"subdivisions": 1},
                        material=Material(color=(0.7, 0.5, 0.3), ka=0.2, kd=0.5, ks=0.2, shininess=0.0))],
    )


SCENES = [
    icosphere,
    uv_sphere_point_light,
    torus_two_lights,
    box_orthographic,
    cylinder_srgb_background,
    plane_from_behind,
    bowl_obj_cull_none,
    capsule_obj,
    cone_ply,
    mirrored_torus,
    overlapping_objects,
    ground_through_near_plane,
    saturated_shininess_zero,
]


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("build", SCENES, ids=lambda f: f.__name__)
def test_matches_reference(renderer, tmp_path, build, mode, interpolation):
    scene = build(tmp_path).replace(mode=mode, interpolation=interpolation)
    frame = renderer.render(scene)
    ref = reference.render(prepare(scene))
    stats = compare(frame, ref, max_coverage_mismatch=0, name=f"{build.__name__}_{mode}_{interpolation}")
    # the scene must actually draw a good part of the image, with interior pixels to compare
    assert stats["covered"] > 0.05 * frame.width * frame.height
    assert stats["interior"] > 0.3 * stats["covered"]
    # srgb and the background colour reach the output
    if scene.image.srgb:
        assert frame.srgb
    bg = frame.visibility < 0
    if bg.any():
        assert np.array_equal(frame.color[bg], np.broadcast_to(np.float32(scene.image.background), frame.color[bg].shape))


def test_reference_point_light_without_falloff_by_hand():
    # The reference once raised IndexError for attenuation (1, 0, 0) (a scalar
    # attenuation indexed per point); it must give the value worked out here:
    # light at (0, 0, 2), P at the origin, N = V = (0, 0, 1): d = 2, att = 1,
    # L = (0, 0, 1), N.L = 1, R = (0, 0, 1), R.V = 1.
    # C = ka Cd + kd * 1 * Cd + ks * 1^n * Cs = 0.1 * 0.5 + 0.6 * 0.5 + 0.3 = 0.65 per channel.
    one = np.ones((1, 3))
    c = reference.lighting(
        np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, 1.0]]),
        color=one * 0.5, specular_color=one, ka=np.full(1, 0.1), kd=np.full(1, 0.6), ks=np.full(1, 0.3),
        shininess=np.full(1, 7.0), ambient=np.ones(3), dir_to_light=np.zeros((0, 3)), dir_intensity=np.zeros((0, 3)),
        point_position=np.array([[0.0, 0.0, 2.0]]), point_intensity=one, point_attenuation=np.array([[1.0, 0.0, 0.0]]),
    )
    np.testing.assert_allclose(c, [[0.65, 0.65, 0.65]], atol=1e-12)


@pytest.mark.parametrize("mode", MODES)
def test_point_light_without_falloff_matches_reference(renderer, tmp_path, mode):
    scene = Scene(
        image=Image(width=64, height=64),
        lights=[Light(type="point", position=(1.5, 1.0, 2.0), intensity=(0.8, 0.8, 0.8))],  # attenuation [1, 0, 0]
        objects=[Object(primitive="icosphere", params={"subdivisions": 1}, material=RED)],
    ).replace(mode=mode)
    frame = renderer.render(scene)
    ref = reference.render(prepare(scene))
    compare(frame, ref, max_coverage_mismatch=0, name=f"point_no_falloff_{mode}")

"""Image tests whose reference never passes through polyshade.scene.

The GPU renders a scene file the ordinary way (``Scene.load`` and
``polyshade.scene.prepare``: polyshade's mesh readers, normals, object
transform, mirror winding and camera). The expected image is the float64
reference's rasterization and shading of arrays built from the same file by
``tests/independent.py`` (tomllib, trimesh, the transform, normals and
camera written anew from the contract). So a bug anywhere before the
``Prepared`` in polyshade fails here as an image difference, which the
ordinary reference tests (``reference.render(prepare(scene))``) cannot see:
they hand the reference polyshade's own ``Prepared``.

Scenes are small (at most 48 px) and cover: a rotated, non-uniformly scaled
and translated object under a perspective camera with a tilted up vector;
mirrored objects (one negative scale, and a uniform negative scale) with
"angle" normals; a cylinder with "area" normals kept sharp at a 40 degree
crease angle (smooth round the side, sharp at the caps); the two OBJ meshes of tests/meshes ("area" normals; an
open teapot with two-sided lighting under an orthographic camera); each in
every mode. Coverage must agree on every pixel (both sides snap the same
float64 screen positions, which here differ by rounding only); colour as in
imagecheck.compare, and on every covered pixel within 1e-4.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import independent
from imagecheck import compare
from palette import MODES
from polyshade.science import reference
from polyshade.scene.format import Scene

MESHES = Path(__file__).resolve().parent / "meshes"

LIGHTS = """
[ambient]
intensity = [0.6, 0.6, 0.7]

[[light]]
type = "directional"
direction = [-1.0, -0.7, -0.9]
intensity = [0.8, 0.8, 0.8]

[[light]]
type = "point"
position = [1.5, 2.0, 2.5]
intensity = [1.2, 1.0, 0.9]
attenuation = [1.0, 0.1, 0.05]

# from behind the objects towards the camera: N.L < 0 on what the camera
# sees, while R.V > 0 where the surface is seen at a slant (R.V = 1 - 2 (N.V)^2
# for L = -V), so a highlight not gated on N.L > 0 would show near silhouettes
[[light]]
type = "directional"
direction = [0.1, -0.2, 1.0]
intensity = [0.6, 0.6, 0.6]
"""

SCENES = {
    "transformed_perspective": """
[image]
width = 48
height = 40

[camera]
eye = [0.6, 0.9, 3.4]
target = [0.1, -0.1, -0.2]
up = [0.15, 1.0, 0.0]
fov_y = 38.0
near = 0.5
far = 20.0

[[object]]
primitive = "icosphere"
subdivisions = 2
scale = [1.3, 0.6, 0.9]
rotate = [25.0, 40.0, -15.0]
translate = [0.2, -0.1, -0.3]

[object.material]
color = [0.8, 0.3, 0.2]
ks = 0.6
shininess = 24.0
""",
    "mirrored": """
[image]
width = 48
height = 48

[camera]
eye = [0.4, 1.6, 3.6]
target = [0.0, 0.0, 0.0]
fov_y = 42.0

[[object]]
primitive = "box"
extents = [1.4, 1.2, 1.4]
scale = [-0.8, 0.7, 0.9]
rotate = [10.0, 30.0, 0.0]
translate = [-0.6, 0.0, 0.0]
normals = "angle"

[[object]]
primitive = "torus"
major_sections = 16
minor_sections = 8
scale = -0.7
rotate = [-30.0, 0.0, 20.0]
translate = [0.6, 0.2, 0.1]
normals = "angle"

[object.material]
color = [0.25, 0.35, 0.9]
specular_color = [1.0, 0.9, 0.6]
ks = 0.4
shininess = 60.0
""",
    "creased_cylinder": """
[image]
width = 44
height = 40

[camera]
eye = [2.4, 1.8, 2.6]
target = [0.0, 0.0, 0.0]
fov_y = 40.0

[[object]]
primitive = "cylinder"
radius = 0.8
height = 1.4
sections = 14
normals = "area"
crease_angle = 40.0
rotate = [15.0, 0.0, -25.0]
scale = [1.0, 0.8, 1.1]

[object.material]
color = [0.7, 0.7, 0.2]
ks = 0.5
shininess = 30.0
""",
    "spot_obj": f"""
[image]
width = 40
height = 48

[camera]
eye = [2.2, 1.0, 1.6]
target = [0.0, 0.1, 0.2]
fov_y = 35.0

[[object]]
mesh = "{MESHES / 'spot.obj'}"
normals = "area"
rotate = [0.0, 20.0, 5.0]
scale = [1.0, 1.1, 0.9]

[object.material]
color = [0.9, 0.6, 0.3]
ks = 0.5
shininess = 40.0
""",
    "teapot_obj_two_sided_orthographic": f"""
[image]
width = 48
height = 36

[camera]
type = "orthographic"
eye = [3.0, 4.0, 6.0]
target = [0.2, 1.2, 0.0]
height = 5.0
near = 0.1
far = 30.0

[[object]]
mesh = "{MESHES / 'teapot.obj'}"
cull = "none"
rotate = [-10.0, 35.0, 0.0]
translate = [0.0, 0.3, 0.0]

[object.material]
color = [0.3, 0.8, 0.4]
ks = 0.7
shininess = 90.0
""",
}


def scene_file(tmp_path, name, mode):
    path = tmp_path / f"{name}.toml"
    path.write_text(SCENES[name] + LIGHTS + f'\n[render]\nmode = "{mode}"\n')
    return path


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", sorted(SCENES))
def test_gpu_matches_the_independent_path(renderer, tmp_path, name, mode):
    path = scene_file(tmp_path, name, mode)
    frame = renderer.render(Scene.load(str(path)))
    ref = reference.render(independent.prepared(path))
    stats = compare(frame, ref, max_coverage_mismatch=0, name=f"independent_{name}_{mode}")
    assert stats["covered"] > 0.15 * frame.width * frame.height
    # The meshes' triangles are about a pixel here, so few pixels are "interior"
    # (3x3 of one triangle); no triangle of these scenes is clipped, so every
    # covered pixel's weights lie inside its triangle and all of them are held
    # to the fp32 bound of ordinary scenes (docs/stability.md: 1e-4; measured
    # <= 5e-6 here).
    assert stats["max_diff_all"] <= 1e-4, stats


def test_the_mirrored_scene_has_mirrors_and_the_transformed_scene_is_uneven(tmp_path):
    # what the scenes are for: determinants below zero, a non-uniform scale
    for name, obj, negative in (("mirrored", 0, True), ("mirrored", 1, True), ("transformed_perspective", 0, False)):
        import tomllib

        doc = tomllib.loads(SCENES[name])
        M, _ = independent.transform(doc["object"][obj])
        assert (np.linalg.det(M) < 0) == negative
    M, _ = independent.transform(tomllib.loads(SCENES["transformed_perspective"])["object"][0])
    assert np.ptp(np.linalg.svd(M, compute_uv=False)) > 0.5


def test_independent_path_can_tell_a_wrong_transform(renderer, tmp_path):
    # the comparison is not blind: the same file with one rotation angle off by
    # 3 degrees on the independent side fails the image check
    path = scene_file(tmp_path, "transformed_perspective", "phong")
    frame = renderer.render(Scene.load(str(path)))
    wrong = tmp_path / "wrong.toml"
    wrong.write_text(path.read_text().replace("rotate = [25.0, 40.0, -15.0]", "rotate = [25.0, 43.0, -15.0]"))
    with pytest.raises(AssertionError, match="coverage"):
        compare(frame, reference.render(independent.prepared(wrong)), name="independent_wrong_transform",
                failure_dir=tmp_path)

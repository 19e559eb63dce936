"""Per-pixel outputs beside the colour: depth, distance, position, normal; and the notebook picture.

A plane z = 0 facing +z under the default perspective camera (eye (0, 0, 3),
fov_y 45, near 0.1, far 100) at 16 x 16: the pixel centre (i + 0.5, j +
0.5) has NDC x = (2 i + 1) / 16 - 1, y = 1 - (2 j + 1) / 16, and its ray
meets the plane at x_w = 3 tan(22.5) x, y_w = 3 tan(22.5) y, z_w = 0, at
distance sqrt(x_w^2 + y_w^2 + 9) from the eye. Every pixel's eye depth is 3:
z_ndc = (f + n) / (f - n) - 2 f n / ((f - n) 3), depth = z_ndc / 2 + 1/2.
"""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image as PILImage

from polyshade.scene.format import Image, Light, Material, Object, Scene
from polyshade.shading.modes import MODE_NAMES

T = math.tan(math.radians(22.5))
N_, F_ = 0.1, 100.0
DEPTH = 0.5 * ((F_ + N_) / (F_ - N_) - 2 * F_ * N_ / ((F_ - N_) * 3.0)) + 0.5


def plane(**obj):
    return Scene(image=Image(width=16, height=16), lights=[Light(type="directional")],
                 objects=[Object(primitive="plane", params={"size": 4.0}, material=Material(), **obj)])


def expected_position():
    i, j = np.meshgrid(np.arange(16), np.arange(16))
    x, y = (2 * i + 1) / 16 - 1, 1 - (2 * j + 1) / 16
    return np.stack([3 * T * x, 3 * T * y, np.zeros_like(x, dtype=float)], axis=-1)


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_plane_by_hand(renderer, mode):
    f = renderer.render(plane(), mode=mode)
    assert (f.visibility >= 0).all()
    P = expected_position()
    assert np.abs(f.position - P).max() <= 1e-12
    assert np.abs(f.distance - np.sqrt((P**2).sum(-1) + 9)).max() <= 1e-12
    assert np.abs(f.depth.astype(np.float64) - DEPTH).max() <= 2**-24  # the float32 depth of visibility
    assert np.abs(f.normal - (0, 0, 1)).max() <= 1e-15


def test_background_is_nan_and_inf(renderer):
    f = renderer.render(Scene(image=Image(width=16, height=16), lights=[Light(type="directional")],
                              objects=[Object(primitive="plane", params={"size": 0.5})]))
    bg = f.visibility < 0
    assert bg.any() and (~bg).any()
    assert np.isnan(f.position[bg]).all() and np.isnan(f.normal[bg]).all()
    assert np.isinf(f.depth[bg]).all() and np.isinf(f.distance[bg]).all()


def test_two_sided_back_face_normal_faces_the_camera(renderer):
    """The plane turned over (rotate 180 about x: facing -z) and drawn two-sided: lit, and its shading
    normal turned to the eye's side, (0, 0, 1)."""
    f = renderer.render(plane(rotate=(180.0, 0.0, 0.0), cull="none"))
    assert (f.visibility >= 0).all() and np.abs(f.normal - (0, 0, 1)).max() <= 1e-12


def test_sphere_normals_interpolate_the_vertex_normals(renderer):
    """Phong: an icosphere's vertex normals are radial, so the interpolated normal is close to radial
    (within the facets' angle: subdivisions 2 facets span about 20 degrees, cos 10 deg = 0.985);
    flat: one normal per triangle."""
    scene = Scene(image=Image(width=48, height=48), lights=[Light(type="directional")],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2})])
    f = renderer.render(scene, mode="phong")
    cov = f.visibility >= 0
    radial = f.position[cov] / np.linalg.norm(f.position[cov], axis=1, keepdims=True)
    assert np.einsum("kc,kc->k", f.normal[cov], radial).min() > 0.985
    flat = renderer.render(scene, mode="flat")
    ids, normals = flat.visibility[cov], flat.normal[cov]
    for t in np.unique(ids)[:20]:
        assert np.ptp(normals[ids == t], axis=0).max() <= 1e-12


def test_repr_png_is_the_image(renderer):
    f = renderer.render(plane())
    png = PILImage.open(io.BytesIO(f._repr_png_()))
    assert np.array_equal(np.asarray(png), f.image)


def test_aov_files_from_the_command_line(tmp_path):
    (tmp_path / "s.toml").write_text('[image]\nwidth = 16\nheight = 16\n[camera]\neye = [0.0, 0.0, 3.0]\n'
                                     '[[object]]\nprimitive = "plane"\nsize = 4.0\n')
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    proc = subprocess.run([sys.executable, "-m", "polyshade", "render", "s.toml", "-o", "o.png",
                           "--aov", "position,depth,id"], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert np.abs(np.load(tmp_path / "o_position.npy") - expected_position()).max() <= 1e-12
    assert np.load(tmp_path / "o_depth.npy").dtype == np.float32 and (np.load(tmp_path / "o_id.npy") >= 0).all()
    proc = subprocess.run([sys.executable, "-m", "polyshade", "render", "s.toml", "-o", "o.png", "--aov", "depth"],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert proc.returncode == 2 and "file exists" in proc.stderr  # o.png and o_depth.npy are kept


def test_preview_for_notebooks():
    """polyshade.preview: a scene file at 64 px on its longer side, as a Frame a notebook can show."""
    import polyshade

    f = polyshade.preview(os.path.join(os.path.dirname(__file__), "..", "scenes", "eight-points.toml"), 64)
    assert (f.width, f.height) == (64, 48)  # 320 x 240 scaled to 64 on the longer side
    assert (f.visibility >= 0).any() and PILImage.open(io.BytesIO(f._repr_png_())).size == (64, 48)

"""Real public meshes (tests/meshes/, licences beside them) as a user would render them.

A scene file with nothing but ``mesh = FILE``: framed by the default camera,
lit by the headlight. Each must fill a fair share of the image in every mode
and backend, and match the float64 reference there (fp32 bounds of
docs/stability.md, on pixels whose four neighbours show the same triangle).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from polyshade.scene.format import Scene
from polyshade.scene.prepare import prepare
from polyshade.science import reference
from polyshade.shading.modes import MODE_NAMES

MESHES = Path(__file__).resolve().parent / "meshes"


def scene(name, size=256):
    return Scene.from_dict({"image": {"width": size, "height": size}, "object": [{"mesh": str(MESHES / name)}]},
                           source=name)


def interior(tri):
    """Pixels whose four neighbours show the same triangle (an edge pixel may round to the other)."""
    t = np.pad(tri, 1, constant_values=-2)
    same = (t[:-2, 1:-1] == tri) & (t[2:, 1:-1] == tri) & (t[1:-1, :-2] == tri) & (t[1:-1, 2:] == tri)
    return same & (tri >= 0)


@pytest.mark.parametrize("name, faces", [("spot.obj", 5856), ("teapot.obj", 6320)])
def test_loads_every_face(name, faces):
    p = prepare(scene(name))
    assert p.total_faces == faces and len(p.faces) >= faces - 10  # a few zero-area faces left out at most


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("name", ["spot.obj", "teapot.obj"])
def test_default_camera_shows_it_and_it_matches_the_reference(renderer, name, mode):
    prep = prepare(scene(name).replace(mode=mode))
    frame = renderer.render(prep)
    covered = (frame.visibility >= 0).mean()
    assert covered > 0.12, f"{name}: {covered:.0%} of the image"
    # framed: the silhouette touches neither edge of the image
    vis = frame.visibility >= 0
    assert not (vis[0].any() or vis[-1].any() or vis[:, 0].any() or vis[:, -1].any())
    ref = reference.render(prep)
    same = frame.visibility == ref.triangle
    assert same.mean() > 0.995  # edge pixels where float32 and float64 snapping differ, at most
    inner = interior(ref.triangle) & same
    assert inner.sum() > 100
    assert np.abs(frame.color.astype(np.float64) - ref.color).max(axis=-1)[inner].max() <= 1e-4


def test_the_graphics_backend_agrees(renderer):
    s = scene("spot.obj")
    a, b = renderer.render(s), renderer.render(s, backend="graphics")
    same = (a.visibility == b.visibility) & (a.visibility >= 0)
    assert same.sum() > 0.99 * (a.visibility >= 0).sum()
    assert np.abs(a.color - b.color)[same].max() <= 1 / 255

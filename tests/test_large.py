"""Large images in bands: every pixel of a 16384 x 16384 image, and band splitting bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from rasterizers import renderer  # noqa: F401  (every test over both rasterizers)

N = 16384


@pytest.mark.slow
def test_16384_square_single_triangle_covers_every_pixel(renderer, tmp_path):
    """One triangle over all of a 16384 x 16384 image draws every pixel.

    Rendered band by band with ``render_bands`` (512 rows a band on lavapipe,
    whose storage buffers hold 128 MiB: 16 bytes of colour a pixel), never
    holding the whole image.
    Measured on the 2-core test machine (lavapipe): 41-54 s for the 16
    bands, peak memory about 1.9 GB.
    """
    # orthographic, vertical extent 2: the image is [-1, 1]^2; the triangle
    # (-1.5, -1.5), (4, -1.5), (-1.5, 4) contains it (its hypotenuse x + y = 2.5
    # passes outside the corner (1, 1))
    path = tmp_path / "big.obj"
    path.write_text("v -1.5 -1.5 0\nv 4 -1.5 0\nv -1.5 4 0\nf 1 2 3\n")
    scene = Scene(
        image=Image(width=N, height=N),
        camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0),
        lights=[Light(type="directional", direction=(-1.0, -1.0, -1.0))],
        objects=[Object(mesh=str(path), material=Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=32.0))],
    ).replace(mode="flat")
    # flat colour by hand: N = (0, 0, 1), L = (1, 1, 1)/sqrt3, N.L = 1/sqrt3,
    # R = (-1, -1, 1)/sqrt3, V = (0, 0, 1), R.V = 1/sqrt3, (1/sqrt3)^32 = 3^-16:
    # C = 0.1 Cd + 0.7/sqrt3 Cd + 0.5 * 3^-16
    cd = np.array([0.8, 0.3, 0.2])
    expected = 0.1 * cd + 0.7 / math.sqrt(3) * cd + 0.5 * 3.0**-16
    total = 0
    next_row = 0
    bands = 0
    for y0, frame in renderer.render_bands(scene):
        assert y0 == next_row
        assert frame.visibility.shape[1] == N and frame.color.shape == (*frame.visibility.shape, 3)
        assert not (frame.visibility == -1).any(), f"band at row {y0}: {(frame.visibility == -1).sum()} pixels not drawn"
        assert (frame.visibility == 0).all()
        assert np.abs(frame.color - expected.astype(np.float32)).max() < 1e-5
        total += frame.visibility.size
        next_row += frame.height
        bands += 1
        del frame
    assert total == N * N
    assert next_row == N
    assert bands > 1


@pytest.mark.parametrize("mode,interpolation", [("flat", "perspective"), ("gouraud", "screen"), ("phong", "perspective"), ("phong", "screen")])
def test_bands_equal_single_render(renderer, mode, interpolation):
    scene = Scene(
        image=Image(width=100, height=75, background=(0.1, 0.1, 0.2)),
        camera=Camera(eye=(0.2, 0.8, 3.2)),
        lights=[Light(type="directional"),
                Light(type="point", position=(1.5, 1.0, 2.0), intensity=(0.7, 0.7, 0.7), attenuation=(1.0, 0.1, 0.1))],
        objects=[
            Object(primitive="torus", rotate=(60, 10, 0), material=Material(color=(0.3, 0.6, 0.9))),
            Object(primitive="icosphere", params={"subdivisions": 2, "radius": 0.5}, translate=(0.0, 0.0, 0.2)),
            # a floor through the near plane: clipped triangles in every band
            Object(primitive="plane", params={"size": 20.0}, rotate=(-90, 0, 0), translate=(0.0, -0.7, 0.0),
                   material=Material(color=(0.7, 0.7, 0.6), ks=0.1)),
        ],
    ).replace(mode=mode, interpolation=interpolation)
    whole = renderer.render(scene)
    assert whole.bands == 1
    parts = list(renderer.render_bands(scene, max_band_rows=16))
    assert [y0 for y0, _ in parts] == [0, 16, 32, 48, 64]
    assert [f.height for _, f in parts] == [16, 16, 16, 16, 11]
    color = np.concatenate([f.color for _, f in parts])
    vis = np.concatenate([f.visibility for _, f in parts])
    assert (vis >= 0).sum() > 2000
    np.testing.assert_array_equal(vis, whole.visibility)
    assert color.tobytes() == whole.color.tobytes(), "band colours differ from the single-band render"

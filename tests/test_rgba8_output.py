"""``output="rgba8"``: the shade pass writes the 8-bit image itself.

The GPU counts how many of the host's quantization thresholds lie at or
below each float32 colour; the thresholds are found from
``polyshade.render.frame.quantize`` itself, so the codes must equal, bit for bit,
those the host makes from the float output of the same scene. The float
output is checked against the float64 reference elsewhere; here the
thresholds are checked against docs/scene-format.md's formula, floor(255 c + 0.5) after
the IEC 61966-2-1 encoding, written out below without polyshade's code.
"""

from __future__ import annotations

import numpy as np
import pytest

from palette import LAMP, MODES, RED, SUN
from polyshade.errors import InputError, PolyshadeError
from polyshade.render.frame import quantize_thresholds
from polyshade.scene.format import Camera, Image, Material, Object, Scene
from test_render_vs_reference import cylinder_srgb_background, overlapping_objects


def _srgb_code(c: float) -> int:
    # IEC 61966-2-1, then floor(255 x + 0.5), in Python floats (float64)
    x = 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055
    return int(np.floor(255.0 * x + 0.5))


@pytest.mark.parametrize("srgb", [False, True])
def test_thresholds_split_the_codes_exactly(srgb):
    t = quantize_thresholds(srgb)
    assert t.dtype == np.float32 and t.shape == (256,)
    assert np.all(np.diff(t[1:]) > 0)
    for k in (1, 2, 17, 128, 200, 254, 255):
        below = float(np.nextafter(t[k], np.float32(0)))
        at = float(t[k])
        code = _srgb_code if srgb else (lambda c: int(np.floor(255.0 * c + 0.5)))
        assert code(at) == k and code(below) == k - 1, (k, at, below)
    if not srgb:
        # linear: k / 255 - 1 / 510 is the boundary, within a float32 step
        k = np.arange(1, 256)
        assert np.allclose(t[1:], (k - 0.5) / 255.0, rtol=0, atol=6e-8)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("build", [overlapping_objects, cylinder_srgb_background], ids=lambda f: f.__name__)
def test_rgba8_equals_the_host_quantized_float_output(renderer, tmp_path, build, mode):
    scene = build(tmp_path).replace(mode=mode)
    full = renderer.render(scene)
    fast = renderer.render(scene, output="rgba8")
    assert fast.color is None
    assert fast.image.shape == full.image.shape == (scene.image.height, scene.image.width, 3)
    assert fast.image.dtype == np.uint8
    assert fast.srgb == bool(scene.image.srgb)
    assert np.array_equal(fast.image, full.image)
    # the image is not a constant: the comparison means something
    assert len(np.unique(fast.image.reshape(-1, 3), axis=0)) > 20
    with pytest.raises(PolyshadeError, match="visibility: not read back"):
        fast.visibility


@pytest.mark.parametrize("precision", ["fp16", "fp64"])
def test_rgba8_srgb_in_every_precision(renderer, tmp_path, precision):
    """The sRGB table read as a texel buffer (fp16, as fp32 above) and from the storage buffer (fp64, which
    reads nothing as texels): the host's codes of the float output either way."""
    scene = cylinder_srgb_background(tmp_path).replace(mode="phong", precision=precision)
    assert scene.image.srgb
    backend = renderer.upload(scene, output="rgba8")
    assert backend.passes["shade"].bindings[18] == ("storage" if precision == "fp64" else "sampled")
    full = renderer.render(scene)
    fast = renderer.render(scene, output="rgba8")
    assert np.array_equal(fast.image, full.image)
    assert len(np.unique(fast.image.reshape(-1, 3), axis=0)) > 20


def test_rgba8_in_bands_and_chunks(renderer, tmp_path):
    scene = overlapping_objects(tmp_path).replace(mode="phong")
    full = renderer.render(scene)
    fast = renderer.render(scene, output="rgba8", max_band_rows=17, max_chunk_faces=300)
    assert fast.bands == 8 and fast.chunks > 1  # 120 rows in bands of 17
    assert np.array_equal(fast.image, full.image)


def test_rgba8_band_by_band(renderer, tmp_path):
    scene = cylinder_srgb_background(tmp_path).replace(mode="gouraud")
    full = renderer.render(scene)
    parts = list(renderer.render_bands(scene, output="rgba8", max_band_rows=20))
    assert [y0 for y0, _ in parts] == [0, 20, 40, 60]
    assert np.array_equal(np.concatenate([f.image for _, f in parts]), full.image)


def test_rgba8_saturated_and_background_codes(renderer):
    """Ambient light far too bright saturates: ka I_a Cd = 0.5 * 9 * (1, 0.5, 0.2)
    = (4.5, 2.25, 0.9) before the diffuse and specular terms (never negative)
    add to it, so the red and green channels clamp to 255 and blue is at
    least floor(255 * 0.9 + 0.5) = 230; the background (0.5, 0, 1) encodes
    to (floor(127.5 + 0.5), 0, 255) = (128, 0, 255)."""
    white = Material(color=(1.0, 0.5, 0.2), ka=0.5, kd=0.5, ks=0.5, shininess=8.0)
    scene = Scene(image=Image(width=24, height=24, background=(0.5, 0.0, 1.0)),
                  camera=Camera(eye=(0.0, 0.0, 3.0)), ambient=(9.0, 9.0, 9.0), lights=[SUN, LAMP],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 1, "radius": 0.5}, material=white)])
    frame = renderer.render(scene, mode="phong", output="rgba8")
    assert tuple(frame.image[0, 0]) == (128, 0, 255)
    r, g, b = (int(v) for v in frame.image[12, 12])
    assert (r, g) == (255, 255) and b >= 230


def test_rgba8_refused_where_it_cannot_apply(renderer):
    scene = Scene(image=Image(width=16, height=16), lights=[SUN],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 1}, material=RED)])
    with pytest.raises(InputError, match="output rgba8: the shade pass packs"):
        renderer.render(scene, output="rgba8", color_target="image")
    with pytest.raises(InputError, match="backend graphics: output rgba8: for the compute backend only"):
        renderer.render(scene, output="rgba8", backend="graphics")
    with pytest.raises(InputError, match="output 'rgb16'"):
        renderer.render(scene, output="rgb16")

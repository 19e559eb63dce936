"""The scanline path (raster = "scanline") against the barycentric path and by hand.

Both paths share the vertex, facet and raster passes, so coverage must be
identical bit for bit; the colours agree up to the rounding drift of the
incremental form I' = I + dI, whose bounds per precision are stated here
and measured in docs/scanline.md (bench/scanline_drift.py).

What this cannot see: both paths evaluate lighting with the same GLSL
(glsl/lighting/*.glsl), so a wrong lighting formula is wrong in both and the
agreement holds. Lighting is checked against independent code elsewhere: the
float64 reference (tests/test_render_vs_reference.py,
tests/test_independent_path.py), the ray-cast truth's own Phong
(tests/test_truth.py) and the hand values of tests/test_hand_values.py; the
by-hand scanline values below check the incremental interpolation only.
"""

from __future__ import annotations

import numpy as np
import pytest

from polyshade.render.renderer import Renderer
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene

RED = Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=32.0)
SUN = Light(type="directional", direction=(-1.0, -1.0, -1.0), intensity=(0.9, 0.9, 0.9))
LAMP = Light(type="point", position=(2.0, 1.5, 2.5), intensity=(1.2, 1.0, 0.9), attenuation=(1.0, 0.1, 0.05))

# Max |scanline - barycentric| of linear colour on small triangles (spans of
# a few dozen pixels). fp64: rounding of 1e-16 per step, nothing visible in
# the float32 image. fp32: measured <= 8e-6 (Phong, where the renormalized
# normal and the specular power amplify it). fp16: one step rounds by up to
# half an ulp of ~0.5 (2.4e-4), and the barycentric path itself is only good
# to ~2e-2 in Phong; measured 4.9e-3 (Gouraud) and 5.0e-2 (Phong).
BOUND = {
    ("fp64", "gouraud"): 1e-9, ("fp64", "phong"): 1e-9,
    ("fp32", "flat"): 0.0, ("fp32", "gouraud"): 1e-5, ("fp32", "phong"): 1e-4,
    ("fp16", "gouraud"): 2e-2, ("fp16", "phong"): 0.15,
}


@pytest.fixture(scope="module")
def r():
    """A Renderer whose scanline path starts covered pixels at -1 (POISON): a pixel no span wrote shows."""
    with Renderer(validation=True, shader_defines={"POISON": 1}) as renderer:
        yield renderer


def sphere(width=96, height=96):
    return Scene(
        image=Image(width=width, height=height),
        lights=[SUN, LAMP],
        objects=[Object(primitive="icosphere", params={"subdivisions": 2}, rotate=(15, 20, 0), material=RED)],
    )


def near_clipped_plane():
    # the plane reaches behind the eye: near clipping makes fan triangles,
    # whose clip-made vertices carry clip-space-linear attributes
    return Scene(
        image=Image(width=80, height=60),
        camera=Camera(eye=(0.0, 0.3, 1.0), target=(0.0, 0.0, -2.0), near=0.5),
        lights=[SUN, LAMP],
        objects=[Object(primitive="plane", params={"size": 6.0}, rotate=(-80, 10, 0), material=RED)],
    )


def wide_quad(width, height, tmp_path):
    """A quad with tilted vertex normals filling an orthographic view: spans as long as the image."""
    a = 0.98 * width / height
    path = tmp_path / f"quad_{width}x{height}.obj"
    path.write_text("\n".join([
        f"v {-a} -0.98 0", f"v {a} -0.98 0", f"v {a} 0.98 0", f"v {-a} 0.98 0",
        "vn -0.5 -0.3 1", "vn 0.6 -0.4 1", "vn 0.4 0.5 1", "vn -0.3 0.6 1",
        "f 1//1 2//2 3//3", "f 1//1 3//3 4//4",
    ]) + "\n")
    return Scene(
        image=Image(width=width, height=height),
        camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0),
        lights=[Light(type="directional", direction=(-0.3, -0.2, -1.0))],
        objects=[Object(mesh=str(path), normals="file",
                        material=Material(color=(0.85, 0.55, 0.3), ka=0.1, kd=0.75, ks=0.6, shininess=20.0))],
    )


def both(r, scene, **kw):
    scan = r.render(scene, raster="scanline", **kw)
    bary = r.render(scene, raster="barycentric", **kw)
    np.testing.assert_array_equal(scan.visibility, bary.visibility)  # coverage and visibility: the same passes
    covered = bary.visibility >= 0
    return scan, bary, covered


def drift(scan, bary, covered) -> float:
    return float(np.abs(scan.color - bary.color)[covered].max(initial=0.0))


@pytest.mark.parametrize("precision, mode", sorted(BOUND))
def test_matches_barycentric_screen(r, precision, mode):
    scan, bary, covered = both(r, sphere(), mode=mode, precision=precision, interpolation="screen")
    assert covered.sum() > 2000
    assert (scan.color[covered] >= 0).all(), "a covered pixel was not written"
    np.testing.assert_array_equal(scan.color[~covered], bary.color[~covered])  # background
    assert drift(scan, bary, covered) <= BOUND[precision, mode]


@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_matches_barycentric_perspective(r, mode):
    # A/w and q = w_min/w interpolated along edges and spans, divided per pixel
    scan, bary, covered = both(r, sphere(), mode=mode, precision="fp32", interpolation="perspective")
    assert (scan.color[covered] >= 0).all()
    assert drift(scan, bary, covered) <= BOUND["fp32", mode]
    screen = r.render(sphere(), mode=mode, precision="fp32", interpolation="screen", raster="scanline")
    assert np.abs(screen.color - scan.color)[covered].max() > 1e-3  # the two forms do differ here


@pytest.mark.parametrize("interpolation", ["screen", "perspective"])
def test_near_clipped_fans(r, interpolation):
    scene = near_clipped_plane()
    scan, bary, covered = both(r, scene, mode="gouraud", precision="fp32", interpolation=interpolation)
    assert covered.mean() > 0.3
    assert (scan.color[covered] >= 0).all()
    assert drift(scan, bary, covered) <= 1e-4  # spans of ~80 px, edges of ~60 rows


def test_gouraud_pixel_by_hand(r, tmp_path):
    # Orthographic 64x64, height 2: screen x = 32 X + 32, y = 32 - 32 Y.
    # Ambient 1, one light straight down the view (L = +z), ks = 0, so a
    # vertex colour is Cd (ka + kd nz): A (nz 1) -> 1.0 Cd, B (0.8) -> 0.84 Cd,
    # C (0.96) -> 0.968 Cd.
    path = tmp_path / "tri.obj"
    path.write_text("v -0.75 -0.6 0\nv 0.8 -0.3 0\nv -0.1 0.7 0\n"
                    "vn 0 0 1\nvn 0.6 0 0.8\nvn 0 -0.28 0.96\nf 1//1 2//2 3//3\n")
    cd = np.array([1.0, 0.5, 0.25])
    scene = Scene(
        image=Image(width=64, height=64),
        camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0),
        lights=[Light(type="directional", direction=(0.0, 0.0, -1.0))],
        objects=[Object(mesh=str(path), normals="file",
                        material=Material(color=tuple(cd), ka=0.2, kd=0.8, ks=0.0))],
    )
    A, B, C = (8.0, 51.2, 1.0 * cd), (57.6, 41.6, 0.84 * cd), (28.8, 9.6, 0.968 * cd)
    i, j = 30, 30
    y4 = j + 0.5  # the row centre; C is the top vertex, B the middle, A the bottom

    def along_edge(v1, v2):  # I4 = (y4 - y2)/(y1 - y2) I1 + (y1 - y4)/(y1 - y2) I2, x likewise
        (x1, y1, i1), (x2, y2, i2) = v1, v2
        u, v = (y4 - y2) / (y1 - y2), (y1 - y4) / (y1 - y2)
        return u * x1 + v * x2, u * i1 + v * i2

    x4, I4 = along_edge(C, A)  # the long edge, on the left at this row
    x5, I5 = along_edge(C, B)  # the upper short edge (y4 < 41.6)
    assert x4 < i + 0.5 < x5
    xp = i + 0.5
    expected = (x5 - xp) / (x5 - x4) * I4 + (xp - x4) / (x5 - x4) * I5
    for precision, tol in (("fp64", 1e-12), ("fp32", 2e-6)):
        got = r.render(scene, mode="gouraud", precision=precision, interpolation="screen", raster="scanline")
        assert got.visibility[j, i] == 0
        np.testing.assert_allclose(got.color[j, i], expected, rtol=0, atol=tol + 1e-7)  # + float32 readback


@pytest.mark.parametrize("mode, precision, bound", [
    # spans of up to 4096 px walked incrementally: measured 8.2e-5 (Gouraud
    # fp32) and 5.5e-5 (Phong fp32) on this quad (docs/scanline.md)
    ("gouraud", "fp32", 3e-4),
    ("phong", "fp32", 3e-4),
    # fp16: the increment is about one ulp of the value, so it is rounded
    # away or doubled at every step; measured 0.12 at 4096 px (docs/scanline.md)
    ("gouraud", "fp16", 0.5),
])
def test_span_4096_pixels_long(r, tmp_path, mode, precision, bound):
    scene = wide_quad(4096, 24, tmp_path)
    scan, bary, covered = both(r, scene, mode=mode, precision=precision, interpolation="screen")
    assert covered.sum() > 0.95 * 4096 * 24
    # no lane stopped early at lavapipe's 65,535 iterations: every covered pixel written
    assert (scan.color[covered] >= 0).all()
    d = drift(scan, bary, covered)
    assert d <= bound
    if precision == "fp32":
        assert d > 0  # the incremental form is not direct evaluation


def test_image_width_span_16384(r, tmp_path):
    # the widest image: one Gouraud span per row through the whole width in one lane
    scene = wide_quad(16384, 4, tmp_path)
    scan, bary, covered = both(r, scene, mode="gouraud", precision="fp32", interpolation="screen")
    assert (scan.color[covered] >= 0).all()
    assert drift(scan, bary, covered) <= 2e-3  # measured 4.1e-4 (docs/scanline.md)


def test_bands(r):
    # several bands: each records its own spans over its own rows
    from polyshade.scene.prepare import prepare

    prep = prepare(sphere(64, 64).replace(mode="phong", interpolation="screen"))
    whole = r.render(prep, raster="scanline")
    parts = [f for _, f in r.render_bands(prep, raster="scanline", max_band_rows=13)]
    stacked = np.concatenate([f.color for f in parts])
    covered = whole.visibility >= 0
    assert (stacked[covered] >= 0).all()
    # a band restarts the row walk by direct evaluation at its first row, so
    # the drift differs a little; within the fp32 Phong bound
    np.testing.assert_allclose(stacked, whole.color, rtol=0, atol=BOUND["fp32", "phong"])


def test_ambient_only_phong(r):
    """No light reaches the sphere (no lights at all): every covered pixel is ka I_ambient Cd, here
    0.25 x (0.5, 0.4, 0.2) x (0.8, 0.6, 1.0) = (0.1, 0.06, 0.05); the background elsewhere."""
    scene = Scene(image=Image(width=48, height=48, background=(0.0, 0.0, 0.5)), ambient=(0.8, 0.6, 1.0),
                  objects=[Object(primitive="icosphere", params={"subdivisions": 1},
                                  material=Material(color=(0.5, 0.4, 0.2), ka=0.25))])
    for precision, tol in (("fp32", 1e-7), ("fp64", 1e-8), ("fp16", 1e-4)):
        scan, bary, covered = both(r, scene, mode="phong", precision=precision)
        assert covered.sum() > 500
        assert np.abs(scan.color[covered] - (0.1, 0.06, 0.05)).max() <= tol
        assert (scan.color[~covered] == (0.0, 0.0, 0.5)).all()


@pytest.mark.parametrize("lighting", ["blinn-phong", "examples/cel/cel.glsl"])
@pytest.mark.parametrize("mode", ["gouraud", "phong"])
def test_other_lighting_models(r, lighting, mode):
    """The spans light with the scene's model: within the fp32 bounds of the barycentric path's
    image with the same model, and far from Phong's where the highlight is."""
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    model = str(root / lighting) if lighting.endswith(".glsl") else lighting
    scene = sphere().replace(lighting=model)
    scan, bary, covered = both(r, scene, mode=mode, precision="fp32", interpolation="screen")
    # the cel model's band edges are 30 times steeper than Phong's terms (tests/test_lighting_models.py)
    bound = BOUND[("fp32", mode)] * (30 if lighting.endswith(".glsl") else 1)
    assert drift(scan, bary, covered) <= bound
    phong = r.render(sphere(), raster="scanline", mode=mode, precision="fp32", interpolation="screen")
    assert np.abs(phong.color - scan.color)[covered].max() > 0.02

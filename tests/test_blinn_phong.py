"""The built-in Blinn-Phong model: by hand, at its edge cases, and against its twin.

Blinn-Phong's specular base is N.H, H = normalize(L + V), where Phong's is
R.V; everything else is Phong's. A plane facing +z seen by an orthographic
camera from +z (V = (0, 0, 1)) under a directional light 45 degrees off the
normal (L = (1, 0, 1) / sqrt 2) has N.L = cos 45, and H halfway between L
and V, 22.5 degrees off N: N.H = cos 22.5 = 0.9238795. Phong's R.V there is
cos 45 = 0.7071068. With kd = 0.4, Cd = 0.5, ks = 0.5, Cs = 1, n = 10, no
ambient: C = 0.4 cos45 0.5 + 0.5 cos(22.5)^10 = 0.3679502 (Blinn-Phong) and
0.4 cos45 0.5 + 0.5 cos(45)^10 = 0.1570464 (Phong). The plane is faceted,
the light directional and the camera orthographic, so every mode gives it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from palette import LAMP, SUN
from probe import run_probe as probe_shader
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import reference
from polyshade.shading import models
from polyshade.shading.modes import MODE_NAMES

C45, C225 = math.cos(math.pi / 4), math.cos(math.pi / 8)
BLINN = 0.4 * C45 * 0.5 + 0.5 * C225**10
PHONG = 0.4 * C45 * 0.5 + 0.5 * C45**10
# fp16 keeps 11 significant bits: the power of a base rounded by 2^-11 moves by about n 2^-11 (0.005 at n = 10)
BOUND = {"fp16": 6e-3, "fp32": 2e-6, "fp64": 1e-7}


def plane_scene(lighting):
    return Scene(
        image=Image(width=16, height=16),
        camera=Camera(type="orthographic", eye=(0.0, 0.0, 5.0), height=1.0),
        ambient=(0.0, 0.0, 0.0),
        lights=[Light(type="directional", direction=(-1.0, 0.0, -1.0))],
        objects=[Object(primitive="plane", params={"size": 4.0},
                        material=Material(color=(0.5, 0.5, 0.5), ka=0.0, kd=0.4, ks=0.5, shininess=10.0))],
    ).replace(lighting=lighting)


def test_hand_values_of_the_two_models_differ():
    assert BLINN == pytest.approx(0.3679502, abs=1e-7) and PHONG == pytest.approx(0.1570464, abs=1e-7)


@pytest.mark.parametrize("backend", ["compute", "graphics"])
@pytest.mark.parametrize("precision", ["fp16", "fp32", "fp64"])
@pytest.mark.parametrize("mode", MODE_NAMES)
def test_plane_by_hand(renderer, mode, precision, backend):
    for lighting, want in (("blinn-phong", BLINN), ("phong", PHONG)):
        frame = renderer.render(plane_scene(lighting), mode=mode, precision=precision, backend=backend)
        assert (frame.visibility >= 0).all()
        assert np.abs(frame.color - want).max() <= BOUND[precision], (lighting, frame.color[8, 8])


def run_probe(renderer, points, precision=32):
    n = len(np.asarray(points, np.float32).reshape(-1, 4)) // 3
    out = probe_shader(renderer, "model_probe.comp", points, n, {"PRECISION": precision},
                       model=models.BLINN_PHONG.glsl)
    return out[:, :3]


# (N, L, V, shininess) -> specular term alone (kd = 0, ks = 1), by hand
EDGES = [
    ((0, 0, 1), (0.6, 0, 0.8), (-0.6, 0, -0.8), 0.0, 0.0),  # L + V = 0: no half vector, 0 even for n = 0
    ((0, 0, 1), (0.6, 0, 0.8), (-0.6, 0, -0.8), 10.0, 0.0),
    ((0, 0, 1), (0.6, 0, 0.8), (0, 0, 1), 0.0, 1.0),  # max(0, N.H)^0 = 1
    ((0, 0, 1), (0.99, 0, math.sqrt(1 - 0.99**2)), (-0.6, 0, -0.8), 0.0, 1.0),  # N.H < 0, n = 0: still 1
    ((0, 0, 1), (0.99, 0, math.sqrt(1 - 0.99**2)), (-0.6, 0, -0.8), 10.0, 0.0),  # N.H < 0: max(0, .) = 0
    ((0, 0, 1), (0.6, 0, -0.8), (0, 0, 1), 0.0, 0.0),  # N.L < 0: gated off, n = 0 included
    ((0, 0, 1), (0, 0, 1), (0, 0, 1), 1e6, 1.0),  # H = N: 1^n = 1 at any n
]


@pytest.mark.parametrize("precision", [16, 32, 64])
def test_edge_cases_on_the_gpu_and_in_the_twin(renderer, precision):
    pts = []
    for N, L, V, n, _ in EDGES:
        pts += [(*N, 1.0), (*L, 0.0), (*V, n)]  # ks = 1, kd = 0
    got = run_probe(renderer, pts, precision)[:, 0]
    want = np.array([e[4] for e in EDGES])
    assert np.array_equal(got, want.astype(np.float32)), got
    m = {"color": np.ones((len(EDGES), 3)), "specular_color": np.ones((len(EDGES), 3)), "ka": np.zeros(len(EDGES)),
         "kd": np.zeros(len(EDGES)), "ks": np.ones(len(EDGES)), "shininess": np.array([e[3] for e in EDGES])}
    arr = [np.array([e[k] for e in EDGES], np.float64) for k in range(3)]
    twin = models.BLINN_PHONG.twin.light(*arr, np.ones(3), m)[:, 0]
    assert np.array_equal(twin, want)


def test_random_points_against_the_twin(renderer):
    """2,000 random unit N, L, V and shininess 0..200: fp32 within 1e-4 of the float64 twin on the same inputs."""
    rng = np.random.default_rng(7)

    def unit(k):
        v = rng.normal(size=(k, 3))
        return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)

    k = 2000
    N, L, V = unit(k), unit(k), unit(k)
    n = rng.uniform(0, 200, k).astype(np.float32)
    kd = rng.uniform(0, 1, k).astype(np.float32)
    pts = np.stack([np.c_[N, np.ones(k, np.float32)], np.c_[L, kd], np.c_[V, n]], axis=1).reshape(-1, 4)
    got = run_probe(renderer, pts)
    m = {"color": np.ones((k, 3)), "specular_color": np.ones((k, 3)), "ka": np.zeros(k), "kd": kd.astype(np.float64),
         "ks": np.ones(k), "shininess": n.astype(np.float64)}
    twin = models.BLINN_PHONG.twin.light(N.astype(np.float64), L.astype(np.float64), V.astype(np.float64),
                                         np.ones(3), m)
    assert np.isfinite(got).all()
    assert np.abs(got - twin).max() <= 1e-4


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("precision, bound", [("fp16", 0.08), ("fp32", 1e-4), ("fp64", 1e-6)])
def test_sphere_against_the_reference(renderer, mode, precision, bound):
    """Bounds of docs/stability.md, on pixels drawn by the same triangle as the reference's."""
    scene = Scene(image=Image(width=64, height=64), lights=[SUN, LAMP],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2},
                                  material=Material(ks=0.7, shininess=40.0))])
    prep = prepare(scene.replace(lighting="blinn-phong", mode=mode, precision=precision))
    ref = reference.render(prep)
    frame = renderer.render(prep)
    same = frame.visibility == ref.triangle
    assert same.mean() > 0.999
    err = np.abs(frame.color.astype(np.float64) - ref.color).max(axis=-1)[same & (ref.triangle >= 0)]
    assert err.max() <= bound
    phong = reference.render(prepare(scene.replace(mode=mode, precision=precision)))
    assert np.abs(phong.color - ref.color).max() > 0.02  # the highlight is not Phong's


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("interpolation, raster, backend", [
    ("screen", "barycentric", "compute"), ("perspective", "scanline", "compute"),
    ("screen", "scanline", "compute"), ("screen", "barycentric", "graphics")])
def test_every_interpolation_raster_path_and_backend(renderer, mode, interpolation, raster, backend):
    """fp32 against the reference in the same interpolation; the scanline path within its own drift bound
    (1e-4, tests/test_scanline.py) and the graphics backend within 1/255 (float32 varyings)."""
    scene = Scene(image=Image(width=64, height=64), lights=[SUN, LAMP],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2},
                                  material=Material(ks=0.7, shininess=40.0))])
    prep = prepare(scene.replace(lighting="blinn-phong", mode=mode, interpolation=interpolation))
    ref = reference.render(prep)
    frame = renderer.render(prep, raster=raster, backend=backend)
    same = (frame.visibility == ref.triangle) & (ref.triangle >= 0)
    assert same.sum() > 0.99 * (ref.triangle >= 0).sum()
    err = np.abs(frame.color.astype(np.float64) - ref.color).max(axis=-1)[same]
    assert err.max() <= (1 / 255 if backend == "graphics" else 1e-4)


def test_auto_holds_the_model_to_its_own_fp64_image(renderer):
    """mode = "auto" with Blinn-Phong: the chosen image is within the tolerance of a separate Blinn-Phong
    Phong-shaded fp64 render at full size (not Phong's, which differs by more than the tolerance here)."""
    from polyshade.science import auto

    scene = Scene(image=Image(width=64, height=64), lights=[SUN, LAMP],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 3},
                                  material=Material(ks=0.7, shininess=40.0))]).replace(lighting="blinn-phong")
    tol = 4.0 / 255
    frame = auto.render(renderer, scene.replace(mode="auto", tolerance=tol))
    target = renderer.render(scene, mode="phong", precision="fp64")
    same = (frame.visibility == target.visibility) & (target.visibility >= 0)
    assert np.abs(frame.color - target.color)[same].max() <= tol + 1e-6
    phong = renderer.render(scene.replace(lighting="phong"), mode="phong", precision="fp64")
    assert np.abs(phong.color - target.color)[same].max() > tol

"""fp16 keeps its bits wherever a pixel sits: a 1000 x 1000 perspective floor
under a point light, fp16 Phong against an emulation of the lighting with
every operation in float16, and slivers whose face normal float16 edges
would lose.

The floor's truth is computed here from the camera alone (a ray per pixel
centre meets the plane y = 0; N = +y), and the lighting is written out here
twice, in float64 and with numpy float16 arithmetic (each operation rounds
to float16): neither shares code with the renderer.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from polyshade.science import extremes as X
from polyshade.science import reference
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.scene.prepare import prepare

W = H = 1000
EYE = np.array([0.0, 2.0, 6.0])
TARGET = np.array([0.0, 0.0, -4.0])
FOV = 50.0
LIGHT = np.array([0.5, 1.5, 2.0])
ATT = (1.0, 0.1, 0.02)
INTENSITY = np.array([1.0, 1.0, 1.0])
CD, CS = np.array([0.8, 0.6, 0.4]), np.array([1.0, 1.0, 1.0])
KA, KD, KS, SHININESS = 0.1, 0.7, 0.5, 32.0
HALF = 20.0  # the floor is 40 x 40: its corners lie far from the eye, its near pixels close to it


def floor_scene() -> Scene:
    return Scene(
        image=Image(width=W, height=H),
        camera=Camera(eye=tuple(EYE), target=tuple(TARGET), fov_y=FOV, near=0.1, far=100.0),
        ambient=(1.0, 1.0, 1.0),
        lights=[Light(type="point", position=tuple(LIGHT), intensity=tuple(INTENSITY), attenuation=ATT)],
        objects=[Object(primitive="plane", params={"size": 2 * HALF}, rotate=(-90.0, 0.0, 0.0),
                        material=Material(color=tuple(CD), specular_color=tuple(CS), ka=KA, kd=KD, ks=KS,
                                          shininess=SHININESS))])


def floor_points():
    """Eye-relative floor point of every pixel centre, and which pixels see the floor."""
    f = (TARGET - EYE) / np.linalg.norm(TARGET - EYE)
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = np.tan(np.radians(FOV) / 2)
    x = ((np.arange(W) + 0.5) / W * 2 - 1) * t * W / H
    y = (1 - (np.arange(H) + 0.5) / H * 2) * t
    X_, Y_ = np.meshgrid(x, y)
    d = f + X_[..., None] * r + Y_[..., None] * u
    down = d[..., 1] < -1e-9
    s = np.where(down, -EYE[1] / np.where(down, d[..., 1], -1.0), 0.0)
    P = s[..., None] * d  # eye-relative: world = EYE + P
    world = EYE + P
    hit = down & (np.abs(world[..., 0]) < HALF) & (np.abs(world[..., 2]) < HALF)
    return P[hit], hit


def phong(P_rel: np.ndarray, dt) -> np.ndarray:
    """The contract's Phong model at eye-relative points with N = +y, every operation in ``dt``."""
    c = lambda v: np.asarray(v, dt)  # noqa: E731
    P = P_rel.astype(dt)
    N = c([0.0, 1.0, 0.0])
    D = (LIGHT - EYE).astype(dt) - P
    d = np.sqrt((D[:, 0] * D[:, 0] + D[:, 1] * D[:, 1]) + D[:, 2] * D[:, 2])
    L = D / d[:, None]
    V = -P / np.sqrt((P[:, 0] * P[:, 0] + P[:, 1] * P[:, 1]) + P[:, 2] * P[:, 2])[:, None]
    ndl = (N[0] * L[:, 0] + N[1] * L[:, 1]) + N[2] * L[:, 2]
    R = c(2) * ndl[:, None] * N - L
    rdv = (R[:, 0] * V[:, 0] + R[:, 1] * V[:, 1]) + R[:, 2] * V[:, 2]
    spec = np.power(np.maximum(rdv, c(0)), c(SHININESS))
    att = c(ATT[0]) + d * (c(ATT[1]) + c(ATT[2]) * d)
    I = c(INTENSITY) / att[:, None]
    lit = I * (c(KD) * ndl[:, None] * c(CD) + c(KS) * spec[:, None] * c(CS))
    col = c(KA) * c(CD) + np.where((ndl > 0)[:, None], lit, c(0))
    return np.clip(col.astype(np.float64), 0.0, 1.0)


@pytest.fixture(scope="module")
def floor(renderer):
    prep = dataclasses.replace(prepare(floor_scene()), mode="phong")
    P, hit = floor_points()
    with np.errstate(over="ignore"):
        truth = phong(P, np.float64)
        emulated = phong(P, np.float16)
    frames = {p: renderer.render(prep, mode="phong", precision=p) for p in ("fp16", "fp32")}
    return hit, truth, emulated, frames


def test_the_floor_is_the_scene_the_test_computes(floor):
    hit, truth, _, frames = floor
    f = frames["fp32"]
    assert hit.sum() > 500_000
    assert np.array_equal(f.visibility >= 0, hit)
    # the test's own geometry and float64 lighting against the renderer's float32: same scene
    assert np.abs(f.color[hit].astype(np.float64) - truth).max() < 1e-4


def test_fp16_phong_within_twice_the_float16_lighting(floor):
    hit, truth, emulated, frames = floor
    floor16 = np.abs(emulated - truth).max()
    assert floor16 > 1e-3  # float16 lighting is measurably inexact here: the bound is not vacuous
    err = np.abs(frames["fp16"].color[hit].astype(np.float64) - truth).max(axis=-1)
    assert err.max() <= 2.0 * floor16, (err.max(), floor16)


def test_fp16_error_does_not_grow_towards_the_image_edge(floor):
    # the near rows (bottom of the image) sit far from the weights' origin and the
    # floor's corners; their error must be no worse than the lighting's own there
    hit, truth, emulated, frames = floor
    rows = np.nonzero(hit)[0]
    near = rows >= 900
    err = np.abs(frames["fp16"].color[hit].astype(np.float64) - truth).max(axis=-1)
    assert err[near].max() <= 2.0 * np.abs(emulated - truth)[near].max()


@pytest.mark.parametrize("size", [32, 48])
def test_fp16_flat_slivers_keep_their_face_normal(renderer, size):
    # 1/1000-px needles lit head-on: in float16 their edges' cross product is zero
    prep = dataclasses.replace(X.case("needles_slivers").make(size), mode="flat")
    ref = reference.render(prep)
    f = renderer.render(prep, mode="flat", precision="fp16")
    mx, _, nonfinite, mismatches = X.compare(f.color, f.visibility, ref)
    assert nonfinite == 0 and mismatches == 0
    assert mx <= 0.01, mx

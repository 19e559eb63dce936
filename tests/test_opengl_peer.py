"""The benchmark's OpenGL peer (polyshade.science.opengl) draws what polyshade draws.

Checked against the float64 reference, an independent implementation of the
contract: on interior pixels (3 x 3 of one triangle in the reference, so that
an edge pixel given to the neighbour by llvmpipe's float32 snapping does not
count) every channel within 1e-3, which is far above float32 rounding (~1e-5
here) and far below what a wrong formula, light or mode gives (the last test
shows such a difference being caught). The bench's own check compares the
peer with polyshade's float image in the same way.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from imagecheck import interior_mask
from palette import BLUE, GREEN, LAMP, MODES, RED, SUN
from polyshade.scene.format import Camera, Image, Light, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import opengl, reference

pytestmark = pytest.mark.skipif(opengl.available() is not None, reason=f"OpenGL peer: {opengl.available()}")
# a skip is not a pass: the bench's quick test (tests/test_bench.py) asserts the OpenGL columns exist


@pytest.fixture(scope="module")
def peer():
    with opengl.GLPeer(keep_scenes=1) as p:
        yield p


def torus(mode, interpolation="perspective"):
    """A coarse torus (192 faces): triangles large enough for interior pixels at 96 x 72."""
    ring = Object(primitive="torus", params={"minor": 0.4, "major_sections": 12, "minor_sections": 8},
                  material=RED, rotate=(30.0, 10.0, 0.0))
    return Scene(image=Image(width=96, height=72), camera=Camera(eye=(0.4, 1.2, 2.6), fov_y=40.0),
                 lights=[SUN, LAMP], objects=[ring]).replace(mode=mode, interpolation=interpolation)


def open_sheet(mode):
    """A two-sided square seen from behind (cull = "none"): its back lit with the negated normal."""
    return Scene(image=Image(width=64, height=64), camera=Camera(eye=(0.5, 0.3, -2.5), fov_y=45.0),
                 lights=[Light(type="point", position=(0.3, 0.5, -1.5), intensity=(1.0, 1.0, 1.0))],
                 objects=[Object(primitive="plane", params={"size": 1.6}, material=GREEN, cull="none",
                                 rotate=(10.0, 0.0, 0.0))]).replace(mode=mode)


def ortho(mode):
    return Scene(image=Image(width=64, height=48), camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.4),
                 lights=[SUN, LAMP, Light(type="point", position=(-1.0, 1.0, 1.0), intensity=(0.5, 0.5, 0.5))],
                 objects=[Object(primitive="icosphere", params={"subdivisions": 1}, material=BLUE)]).replace(mode=mode)


def unlit(mode):
    """No light at all: the ambient term only (the program reads no normal)."""
    return dataclasses.replace(torus(mode), lights=[])  # a Scene built in code: no headlight unless asked


def within(gl_color, ref, tol=1e-3):
    """(fraction of interior pixels within tol, worst interior difference, interior pixel count)."""
    ids = np.asarray(ref.triangle)
    inner = interior_mask(ids) & (ids >= 0)
    diff = np.abs(np.asarray(gl_color, np.float64) - np.asarray(ref.color, np.float64)).max(axis=2)
    return float((diff[inner] <= tol).mean()), float(diff[inner].max()), int(inner.sum())


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("make", [torus, open_sheet, ortho, unlit], ids=["torus", "two-sided", "orthographic", "unlit"])
def test_peer_matches_the_float64_reference(peer, make, mode):
    prep = prepare(make(mode))
    frac, worst, n = within(peer.render(prep).color, reference.render(prep))
    assert n > 200  # enough interior pixels to mean something
    assert frac == 1.0, f"{frac:.4f} of {n} interior pixels within 1e-3, worst {worst:.2e}"


def test_screen_interpolation_is_noperspective(peer):
    prep = prepare(torus("phong", "screen"))
    frac, worst, _ = within(peer.render(prep).color, reference.render(prep))
    assert frac == 1.0, worst


def test_background_where_nothing_is_drawn(peer):
    prep = prepare(torus("gouraud"))
    ref = reference.render(prep)
    empty = np.asarray(ref.triangle) < 0
    empty &= interior_mask(np.asarray(ref.triangle))
    assert empty.sum() > 100
    np.testing.assert_allclose(peer.render(prep).color[empty], np.broadcast_to(prep.background, (int(empty.sum()), 3)),
                               atol=1e-7)


def test_the_check_catches_a_different_mode(peer, renderer):
    """Gouraud's image against Phong's differs by far more than 1e-3 where the highlight lies:
    the bench's image check (opengl.compare) would fail such a peer."""
    prep = prepare(torus("phong"))
    wrong = peer.render(dataclasses.replace(prep, mode="gouraud")).color
    frac, worst, _ = within(wrong, reference.render(prep))
    assert frac < 0.99 and worst > 1e-2
    got = opengl.compare(wrong, renderer.render(prep))
    assert got["interior"] < 0.99
    same = opengl.compare(peer.render(prep).color, renderer.render(prep))
    assert same["interior"] == 1.0 and same["all"] > 0.98


def test_frame_fields(peer):
    f = peer.render(prepare(torus("flat")))
    assert f.color.shape == (72, 96, 3) and f.color.dtype == np.float32
    assert f.gpu_ms > 0 and f.wall_ms >= f.gpu_ms and set(f.timings) == {"draw", "read"}

"""Bit-for-bit determinism: repeated renders, and lavapipe with 1 or 2 threads."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene


def busy_scene():
    """Many triangles, overlapping objects, a floor through the near plane, two lights."""
    return Scene(
        image=Image(width=128, height=96, background=(0.05, 0.05, 0.1)),
        camera=Camera(eye=(0.3, 0.7, 3.0)),
        lights=[Light(type="directional", direction=(-1.0, -1.0, -0.5)),
                Light(type="point", position=(1.0, 1.5, 1.5), intensity=(0.8, 0.8, 0.8), attenuation=(1.0, 0.2, 0.1))],
        objects=[
            Object(primitive="icosphere", params={"subdivisions": 4, "radius": 0.7}, translate=(-0.3, 0.0, 0.0)),
            Object(primitive="torus", rotate=(70, 0, 20), translate=(0.4, 0.0, 0.2), material=Material(color=(0.2, 0.7, 0.4))),
            Object(primitive="plane", params={"size": 30.0}, rotate=(-90, 0, 0), translate=(0.0, -0.8, 0.0),
                   material=Material(color=(0.6, 0.6, 0.6), ks=0.1)),
        ],
    )


@pytest.mark.parametrize("mode,interpolation", [("flat", "perspective"), ("gouraud", "screen"), ("phong", "perspective"), ("phong", "screen")])
def test_two_renders_bit_identical(renderer, mode, interpolation):
    scene = busy_scene().replace(mode=mode, interpolation=interpolation)
    a = renderer.render(scene)
    b = renderer.render(scene)
    # a freshly prepared scene (new buffers and recordings, same shaders)
    c = renderer.render(busy_scene().replace(mode=mode, interpolation=interpolation, srgb=False))
    assert (a.visibility >= 0).sum() > 5000
    for other in (b, c):
        assert other.color.tobytes() == a.color.tobytes()
        np.testing.assert_array_equal(other.visibility, a.visibility)


SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    sys.path.insert(0, {tests!r})
    from test_determinism import busy_scene
    from polyshade.render.renderer import Renderer
    out = sys.argv[1]
    with Renderer(validation=True) as r:
        for mode, interpolation in [("flat", "perspective"), ("gouraud", "screen"), ("phong", "perspective"), ("phong", "screen")]:
            f = r.render(busy_scene().replace(mode=mode, interpolation=interpolation))
            np.save(f"{{out}}/{{mode}}_{{interpolation}}_color.npy", f.color)
            np.save(f"{{out}}/{{mode}}_{{interpolation}}_vis.npy", f.visibility)
    """
).format(tests=os.path.dirname(os.path.abspath(__file__)))


def test_identical_across_lavapipe_thread_counts(renderer, tmp_path):
    # LP_NUM_THREADS is read when lavapipe loads, so each count runs in its own process
    results = {}
    for threads in ("1", "2"):
        out = tmp_path / f"t{threads}"
        out.mkdir()
        env = dict(os.environ, LP_NUM_THREADS=threads)
        proc = subprocess.run([sys.executable, "-c", SCRIPT, str(out)], env=env, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        results[threads] = out
    for mode, interpolation in [("flat", "perspective"), ("gouraud", "screen"), ("phong", "perspective"), ("phong", "screen")]:
        stem = f"{mode}_{interpolation}"
        c1, c2 = (np.load(results[t] / f"{stem}_color.npy") for t in ("1", "2"))
        v1, v2 = (np.load(results[t] / f"{stem}_vis.npy") for t in ("1", "2"))
        assert (v1 >= 0).sum() > 5000
        np.testing.assert_array_equal(v1, v2)
        assert c1.tobytes() == c2.tobytes(), f"{stem}: colours differ between LP_NUM_THREADS=1 and 2"
        # and both equal this process's render (default thread count)
        here = renderer.render(busy_scene().replace(mode=mode, interpolation=interpolation))
        np.testing.assert_array_equal(here.visibility, v1)
        assert here.color.tobytes() == c1.tobytes()

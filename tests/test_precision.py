"""fp16 / fp32 / fp64 shading: errors within the documented bounds, the data
fp64 reads, missing device features, and bit-identical results across runs
and lavapipe thread counts in every precision."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from polyshade.science import extremes as X
from polyshade.science import reference
from polyshade.scene.demo import demo_scene
from polyshade.errors import DeviceError
from polyshade.scene.prepare import prepare
from polyshade.scene.format import Light, Material, Object, Scene, Image, Camera


def ordinary_scenes():
    """The scene set the precision bounds (extremes.BOUNDS, docs/stability.md) are measured on."""
    demo = prepare(demo_scene().replace(width=64, height=64))
    torus = prepare(Scene(
        image=Image(width=64, height=48), camera=Camera(eye=(0.0, 1.0, 3.0)), ambient=(0.6, 0.6, 0.7),
        lights=[Light(type="directional", direction=(-1.0, -1.0, -1.0), intensity=(0.9, 0.9, 0.9)),
                Light(type="point", position=(2.0, 1.5, 2.5), intensity=(1.2, 1.0, 0.9), attenuation=(1.0, 0.1, 0.05))],
        objects=[Object(primitive="torus", params={"major_sections": 24, "minor_sections": 12}, rotate=(60, 0, 20),
                        material=Material(color=(0.25, 0.35, 0.9), ks=0.4, shininess=80.0))]))
    return {"demo": demo, "torus": torus, "sphere": X.sphere_scene(48), "sphere_far": X.sphere_scene(48, 1.0, (3, 2, 1))}


SCENES = ordinary_scenes()
REFS: dict = {}


@pytest.mark.parametrize("precision", X.PRECISIONS)
@pytest.mark.parametrize("mode", X.MODES)
@pytest.mark.parametrize("name", sorted(SCENES))
def test_error_within_the_documented_bound(renderer, name, mode, precision):
    prep = dataclasses.replace(SCENES[name], mode=mode)
    if (name, mode) not in REFS:
        REFS[name, mode] = reference.render(prep)
    ref = REFS[name, mode]
    f = renderer.render(prep, mode=mode, precision=precision)
    mx, _p999, nonfinite, mismatches = X.compare(f.color, f.visibility, ref)
    assert nonfinite == 0 and mismatches == 0
    assert mx <= X.BOUNDS[precision], mx
    # Each precision computes in its own type, seen from the error's size. Colours
    # come back as float32, whose rounding of a value below 1 is at most 2^-25, so
    # fp64 shading must stay within 2^-24 (measured 3.0e-8 on every scene and mode);
    # fp32 arithmetic must leave more than that (measured 3.3e-7 .. 5.3e-6), and
    # fp16 more than the fp32 bound (measured 1.0e-3 .. 3.9e-2, against 1e-4).
    if precision == "fp64":
        assert mx <= 2.0**-24, mx
    elif precision == "fp32":
        assert mx > 2.0**-24, mx
    else:
        assert mx > X.BOUNDS["fp32"], mx


def test_fp16_is_less_accurate_than_fp32_which_is_less_than_fp64(renderer):
    prep = dataclasses.replace(SCENES["demo"], mode="phong")
    ref = reference.render(prep)
    err = {p: X.compare(*(lambda f: (f.color, f.visibility))(renderer.render(prep, mode="phong", precision=p)), ref)[0]
           for p in X.PRECISIONS}
    assert err["fp64"] < err["fp32"] < err["fp16"]




def test_fp64_reads_float64_positions_and_normals(renderer):
    prep = dataclasses.replace(X.sphere_scene(16, 1.0, (1e7 + 0.123456789, 0, 0)), mode="phong")
    renderer.render(prep, mode="phong", precision="fp64")
    gs = renderer.upload(prep, mode="phong", precision="fp64")
    nv, nf = len(prep.positions), len(prep.faces)
    # the device numbers the vertices in its own order: compared corner by corner, through its faces
    faces = gs.buffers["faces"].array(np.uint32, 4 * nf).reshape(nf, 4)[:, :3].astype(np.int64)
    pos = gs.buffers["shade_positions"].array(np.float64, 4 * nv).reshape(nv, 4)[:, :3]
    assert np.array_equal(pos[faces], (prep.positions - prep.eye)[prep.faces])  # not rounded to float32
    nrm = gs.buffers["normals"].array(np.float64, 4 * nv).reshape(nv, 4)[:, :3]
    assert np.array_equal(nrm[faces], prep.normals[prep.faces])


@pytest.mark.parametrize("precision,feature", [("fp64", "float64"), ("fp16", "float16")])
def test_device_without_the_feature_gives_a_clear_error(renderer, monkeypatch, precision, feature):
    monkeypatch.setattr(renderer.ctx, "info", dataclasses.replace(renderer.ctx.info, **{feature: False}))
    prep = X.sphere_scene(8)  # a new Prepared: no cached GpuScene can answer
    with pytest.raises(DeviceError, match="shaderFloat64" if feature == "float64" else "shaderFloat16"):
        renderer.render(prep, mode="phong", precision=precision)


DIGESTS = textwrap.dedent("""
    import hashlib, json
    from polyshade.render.renderer import Renderer
    from polyshade.science import extremes as X
    out = {}
    with Renderer() as r:
        for name in ("near_plane_crossing", "subpixel", "coincident", "light_inside"):
            prep = X.case(name).make(40)
            for mode in ("flat", "gouraud", "phong"):
                for precision in ("fp16", "fp32", "fp64"):
                    f = r.render(prep, mode=mode, precision=precision)
                    again = r.render(prep, mode=mode, precision=precision)
                    h = hashlib.sha256(f.color.tobytes() + f.visibility.tobytes()).hexdigest()
                    assert h == hashlib.sha256(again.color.tobytes() + again.visibility.tobytes()).hexdigest()
                    out[f"{name}/{mode}/{precision}"] = h
    print(json.dumps(out))
""")


def test_bit_identical_across_runs_and_thread_counts():
    digests = []
    for threads in ("1", "2", "3"):
        env = dict(os.environ, LP_NUM_THREADS=threads)
        proc = subprocess.run([sys.executable, "-c", DIGESTS], capture_output=True, text=True, env=env, timeout=600)
        assert proc.returncode == 0, proc.stderr[-2000:]
        digests.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    assert len(digests[0]) == 36
    assert digests[0] == digests[1] == digests[2]

"""Lighting models as data: the registry, users' own models, and check-model.

The example user model (examples/cel: a two-band cel model with smoothed band
edges) is rendered in every mode on both backends and held against its own
float64 twin through the reference renderer, which shares no code with the
GPU path. Its band edges are smoothsteps over 0.1 of N.L (slope at most
0.7 * 1.5 / 0.1 = 10.5), 0.05 of N.L at the terminator (0.3 * 1.5 / 0.05 =
9) and 0.05 of R.V (1.5 / 0.05 = 30), so a rounding error e in N.L or R.V
becomes at most 30 e in the colour: the fp32 bound here is 30 x the Phong
bound of docs/stability.md (1e-4), 3e-3.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from palette import LAMP, SUN
from polyshade.errors import InputError, ModelCompileError
from polyshade.render.plan import make_plan
from polyshade.scene.format import Image, Material, Object, Scene
from polyshade.scene.prepare import prepare
from polyshade.science import reference
from polyshade.shading import models
from polyshade.shading.modes import MODE_NAMES

ROOT = Path(__file__).resolve().parent.parent
CEL = ROOT / "examples" / "cel" / "cel.glsl"
FP32_CEL = 3e-3  # 30 x 1e-4: the cel model's steepest band edge times the Phong fp32 bound


def torus(**render):
    return Scene(image=Image(width=96, height=80), lights=[SUN, LAMP],
                 objects=[Object(primitive="torus", params={"minor": 0.35, "major_sections": 12, "minor_sections": 8},
                                 material=Material(color=(0.2, 0.45, 0.8), ka=0.25, kd=0.8, ks=0.6))]
                 ).replace(**render)


def interior(ref):
    """Pixels whose 3x3 neighbourhood shows one triangle (edge pixels may round to the other)."""
    t = np.pad(ref.triangle, 1, constant_values=-2)
    same = np.ones(ref.triangle.shape, bool)
    for dy in (0, 1, 2):
        for dx in (0, 1, 2):
            same &= t[dy:dy + ref.triangle.shape[0], dx:dx + ref.triangle.shape[1]] == ref.triangle
    return same & (ref.triangle >= 0)


def test_builtin_phong_is_registered_with_its_terms():
    m = models.registered()["phong"]
    assert m.glsl.name == "phong.glsl" and m.glsl.is_file()
    assert [t.name for t in m.terms] == ["ambient", "diffuse", "specular"]
    assert [t.name for t in m.terms if t.view] == ["specular"]


def test_a_user_model_is_found_beside_its_glsl_with_its_own_terms():
    m = models.resolve(str(CEL))
    assert m.name == "cel" and m.twin.__file__ == str(CEL.with_suffix(".py"))
    assert [(t.name, t.per_light, t.view) for t in m.terms] == [
        ("ambient", False, False), ("diffuse", True, False), ("highlight", True, True)]
    assert models.resolve(str(CEL)) is m  # imported once while the files are unchanged


@pytest.mark.parametrize("spec, words", [
    ("toon", "not a registered model"),
    ("nowhere/x.glsl", "file not found"),
    ("polyshade.errors:InputError", "not a LightingModel"),
])
def test_bad_model_names_say_what_is_wrong(spec, words):
    with pytest.raises(InputError, match=words):
        models.resolve(spec, base=ROOT)


def test_a_glsl_without_its_twin_is_refused(tmp_path):
    glsl = tmp_path / "lonely.glsl"
    shutil.copy(CEL, glsl)
    with pytest.raises(InputError, match="numpy twin .*lonely.py is missing"):
        models.resolve(str(glsl))


def test_a_twin_without_light_is_refused(tmp_path):
    shutil.copy(CEL, tmp_path / "half.glsl")
    (tmp_path / "half.py").write_text("def ambient(Ia, m):\n    return Ia\n")
    with pytest.raises(InputError, match=r"no function light\(\.\.\.\)"):
        models.resolve(str(tmp_path / "half.glsl"))


def test_the_plan_follows_the_model_terms():
    p = make_plan(prepare(torus(lighting=str(CEL))))
    assert p.lighting == "cel" and p.terms == {"ambient": True, "diffuse": True, "highlight": True}
    assert p.defines["DIFFUSE"] == 1 and p.defines["HIGHLIGHT"] == 1 and "SPECULAR" not in p.defines
    assert any(v.startswith("V:") for v in p.varies)  # the highlight reads V under a perspective camera
    dull = torus(lighting=str(CEL))
    dull.objects[0].material = Material(ks=0.0)
    q = make_plan(prepare(dull))
    assert q.terms["highlight"] is False and q.defines["HIGHLIGHT"] == 0
    assert not any(v.startswith("V:") for v in q.varies)


@pytest.mark.parametrize("mode", MODE_NAMES)
@pytest.mark.parametrize("precision, bound", [("fp32", FP32_CEL), ("fp64", 1e-6)])
def test_user_model_matches_its_twin(renderer, mode, precision, bound):
    prep = prepare(torus(lighting=str(CEL), mode=mode, precision=precision))
    ref = reference.render(prep)
    frame = renderer.render(prep)
    assert np.array_equal(frame.visibility, ref.triangle)
    inner = interior(ref)
    err = np.abs(frame.color.astype(np.float64) - ref.color).max(axis=-1)[inner]
    assert inner.sum() > 300 and err.max() <= bound
    # and it is not Phong: the same scene under Phong differs by far more than rounding
    phong = reference.render(dataclasses.replace(prep, lighting=models.PHONG))
    assert np.abs(phong.color - ref.color).max() > 0.05


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_user_model_on_the_graphics_backend(renderer, mode):
    """lavapipe's rasterizer interpolates in float32: colour within 1/255 of the compute backend on
    pixels both draw with the same triangle."""
    scene = torus(lighting=str(CEL), mode=mode)
    a, b = renderer.render(scene), renderer.render(scene, backend="graphics")
    same = (a.visibility == b.visibility) & (a.visibility >= 0)
    assert same.mean() > 0.3 and np.abs(a.color - b.color)[same].max() <= 1 / 255


def test_scene_file_names_the_model_relative_to_itself(tmp_path):
    scene = Scene.load(ROOT / "examples" / "cel" / "scene.toml")
    assert scene.render.lighting == str(CEL)
    bad = tmp_path / "s.toml"
    bad.write_text('[render]\nlighting = "missing.glsl"\n')
    with pytest.raises(InputError, match=r"render\.lighting: file not found: .*missing\.glsl"):
        Scene.load(bad)


def test_compile_error_names_the_users_file_and_line(tmp_path, renderer):
    glsl = tmp_path / "broken.glsl"
    glsl.write_text("real3 model_ambient(real3 Ia, Material m) { return m.ka * Ia * m.Cd; }\n"
                    "real3 model_light(real3 N, real3 L, real3 V, real3 I, Material m) {\n"
                    "    return I * no_such_name;\n"
                    "}\n")
    shutil.copy(CEL.with_suffix(".py"), tmp_path / "broken.py")
    with pytest.raises(ModelCompileError, match=rf"{glsl}:3: 'no_such_name' : undeclared identifier") as e:
        renderer.render(torus(lighting=str(glsl)))
    assert e.value.exit_status == 2


def _polyshade(*args, cwd=None):
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    return subprocess.run([sys.executable, "-m", "polyshade", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=900)


def test_render_command_takes_a_lighting_file(tmp_path):
    out = tmp_path / "cel.png"
    proc = _polyshade("render", str(ROOT / "scenes" / "demo.toml"), "--lighting", str(CEL), "-o", str(out),
                      "--width", "32", "--height", "32")
    assert proc.returncode == 0, proc.stderr
    proc = _polyshade("render", str(ROOT / "scenes" / "demo.toml"), "--lighting", "toon", "-o", str(out), "--force")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "not a registered lighting model" in proc.stderr


def test_check_model_passes_the_example_and_fails_a_wrong_twin(tmp_path):
    proc = _polyshade("check-model", str(CEL), "--quick", "--precision", "fp64", "--json")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    # a twin whose dark band is 0.35 instead of 0.3: off by 0.05 * kd * Cd wherever the dark band shows
    shutil.copy(CEL, tmp_path / "cel.glsl")
    twin = CEL.with_suffix(".py").read_text()
    (tmp_path / "cel.py").write_text(twin.replace("band = 0.3 * lit", "band = 0.35 * lit"))
    proc = _polyshade("check-model", str(tmp_path / "cel.glsl"), "--quick", "--precision", "fp64", "--mode", "phong",
                      "-o", str(tmp_path / "table.md"))
    assert proc.returncode == 1
    table = (tmp_path / "table.md").read_text()
    assert "| scene:demo | phong | fp64 |" in table and "**NO**" in table


def test_a_model_registered_in_python_is_used_by_name(renderer, tmp_path):
    """register() makes a model usable as lighting = NAME; here the cel files under another name."""
    shutil.copy(CEL, tmp_path / "toon.glsl")
    shutil.copy(CEL.with_suffix(".py"), tmp_path / "toon.py")
    model = models.from_files(tmp_path / "toon.glsl", name="toon-test")
    models.register(model)
    try:
        assert models.resolve("toon-test") is model
        a = renderer.render(torus(lighting="toon-test"))
        b = renderer.render(torus(lighting=str(CEL)))
        assert np.array_equal(a.color, b.color)  # the same GLSL: the same bits
    finally:
        models.unregister("toon-test")

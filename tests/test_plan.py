"""The scene plan: what it claims about a scene is what the renderer does.

Exactness claims are proven by rendering; buffer lists are checked against
the buffers the renderer really made; mode = "auto" is checked on scenes
whose right answer is known from the plan's reasoning, written down here.
"""

from __future__ import annotations

import dataclasses
import glob
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from polyshade import Camera, Image, Light, Material, Object, Scene
from polyshade.render.plan import make_plan
from polyshade.errors import InputError
from polyshade.science import auto
from polyshade.scene.prepare import prepare

SCENES = sorted(glob.glob(str(Path(__file__).resolve().parent.parent / "scenes" / "*.toml")))


def sphere(**kw):
    base = dict(
        image=Image(width=64, height=64),
        camera=Camera(type="orthographic", height=2.6),
        lights=[Light(type="directional", direction=(-1.0, -0.5, -1.0))],
        objects=[Object(primitive="icosphere", params={"subdivisions": 2}, normals="facet",
                        material=Material(ks=0.5, shininess=20.0))],
    )
    base.update(kw)
    return Scene(**base)


def plan_of(scene, mode="phong"):
    return make_plan(prepare(scene.replace(mode=mode)))


def render_modes(renderer, scene):
    return {m: renderer.render(scene, mode=m) for m in ("flat", "gouraud", "phong")}


# --- exactness ---------------------------------------------------------------

def test_ortho_directional_faceted_is_exact(renderer):
    scene = sphere()
    plan = plan_of(scene)
    assert plan.equal_modes("flat") == ["flat", "gouraud", "phong"]
    assert "orthographic" in plan.exact[0]["why"] and not plan.varies
    f = render_modes(renderer, scene)
    assert np.array_equal(f["flat"].visibility, f["phong"].visibility)
    covered = f["flat"].visibility >= 0
    assert covered.sum() > 1500
    # fp32: flat lights at the centroid with a normal from the GPU's cross
    # product, Phong with the host's normal renormalized per pixel; the two
    # differ only by float32 rounding (a few 1e-7), far below 1/255
    for m in ("gouraud", "phong"):
        assert np.abs(f[m].color - f["flat"].color).max() < 1e-5
        assert np.abs(f[m].image.astype(int) - f["flat"].image.astype(int)).max() <= 1


def test_ambient_only_is_exact_bit_for_bit(renderer):
    scene = sphere(lights=[], camera=Camera())
    plan = plan_of(scene)
    assert plan.terms == {"ambient": True, "diffuse": False, "specular": False}
    assert plan.equal_modes("gouraud") == ["flat", "gouraud", "phong"]
    f = render_modes(renderer, scene)
    # every pixel is ka * Ia * Cd = 0.1 * 1 * (0.8, 0.3, 0.2), the same
    # float32 products in every mode: identical bits
    assert np.array_equal(f["flat"].color, f["gouraud"].color)
    assert np.array_equal(f["flat"].color, f["phong"].color)
    inside = f["flat"].visibility >= 0
    assert np.allclose(f["flat"].color[inside], np.float32([0.08, 0.03, 0.02]), atol=1e-7)


def test_perspective_without_specular_is_exact(renderer):
    # V only enters the specular term; with ks = 0 a perspective camera is fine
    scene = sphere(camera=Camera(), objects=[dataclasses.replace(sphere().objects[0],
                                                                 material=Material(ks=0.0))])
    plan = plan_of(scene)
    assert plan.equal_modes("phong") == ["flat", "gouraud", "phong"]
    assert "no specular term" in plan.exact[0]["why"]
    f = render_modes(renderer, scene)
    assert np.abs(f["phong"].color - f["flat"].color).max() < 1e-5


@pytest.mark.parametrize("change, word", [
    (dict(lights=[Light(type="point", position=(1.5, 1.5, 2.0))]), "L:"),
    (dict(camera=Camera()), "V:"),
    (dict(objects=[Object(primitive="icosphere", params={"subdivisions": 2},
                          material=Material(ks=0.5, shininess=20.0))]), "N:"),
])
def test_not_exact_says_what_varies_and_it_does(renderer, change, word):
    scene = sphere(**change)
    plan = plan_of(scene)
    assert plan.exact == []
    assert any(v.startswith(word) for v in plan.varies), plan.varies
    f = render_modes(renderer, scene)
    # the claim "varies across a facet" is real: flat differs from phong
    # by more than rounding somewhere
    assert np.abs(f["phong"].color - f["flat"].color).max() > 1e-3


# --- buffers and variant -------------------------------------------------------

@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("lit", [True, False])
def test_plan_buffers_are_the_buffers_made(renderer, mode, lit):
    scene = sphere(lights=[Light(type="point")] if lit else [], camera=Camera())
    renderer.render(scene, mode=mode)
    gs = renderer.upload(scene, mode=mode)  # the scene just rendered, as kept
    plan = gs.plan
    made = dict(gs.buffer_sizes)  # a buffer bound under two names counts once, under the first
    if gs.image is not None:
        made["color_image"] = gs.image.byte_size
    assert set(made) == set(plan.buffers)
    for k, size in plan.buffers.items():
        assert made[k] == max(16, size), k
    # what the mode does not need is not there
    if mode == "flat":
        assert "normals" not in made and "tri_shade" not in made and "colors" not in made
    if not lit:
        assert "normals" not in made and "lights" not in made and "shade_positions" not in made
    if mode == "gouraud":
        assert "facet_colors" not in made


@pytest.mark.parametrize("mode", ["flat", "phong"])
def test_color_image_target_equals_buffer_target(renderer, mode):
    scene = sphere(camera=Camera(), lights=[Light(type="point", position=(1.0, 1.0, 2.0))])
    a = renderer.render(scene, mode=mode)
    b = renderer.render(scene, mode=mode, color_target="image")
    assert np.array_equal(a.color, b.color) and np.array_equal(a.visibility, b.visibility)
    assert "copy" in b.timings and "copy" not in a.timings


def test_upload_bytes_by_hand():
    # icosphere(2): 320 faces; normals = "facet" gives each face its own
    # three vertices: 960; flat, fp32, one point light
    plan = plan_of(sphere(lights=[Light(type="point")]), mode="flat")
    v, f = 960, 320
    expected = 256 + 16 * f + 32 * v + 16 * v + 12 * 4 * 1 + 12 * 4 * 1  # frame, faces, positions, shade, mats, lights
    assert plan.upload_bytes == expected
    plan = plan_of(sphere(lights=[Light(type="point")]), mode="phong")
    assert plan.upload_bytes == expected + 16 * v  # + normals


def test_outside_view_objects_listed():
    scene = sphere(objects=[sphere().objects[0], Object(primitive="box", translate=(50.0, 0.0, 0.0))])
    assert plan_of(scene).objects_outside_view == [1]


# --- auto --------------------------------------------------------------------------

def full_size_error(renderer, scene, frame):
    """Largest |auto image - Phong fp64 image| (linear, any pixel and channel), both at the scene's own size.

    The Phong fp64 image is rendered here with a Renderer call of its own, not
    taken from auto's probe, so an error auto mis-measures or mis-reports shows.
    """
    target = renderer.render(scene.replace(mode="phong", precision="fp64"))
    assert target.color.shape == frame.color.shape
    return float(np.abs(frame.color.astype(np.float64) - target.color.astype(np.float64)).max())


def test_auto_picks_flat_where_proven(renderer):
    frame = auto.render(renderer, sphere().replace(mode="auto", width=96, height=96))
    choice = frame.auto
    assert choice.proven and choice.mode == "flat" and choice.precision == "fp32"
    assert frame.width == 96
    # the full-size image auto rendered, against a Phong fp64 render made apart
    # from auto's own probe (auto's reported error is not what is checked)
    assert full_size_error(renderer, sphere().replace(width=96, height=96), frame) <= choice.tolerance


def test_auto_keeps_phong_for_a_highlight(renderer):
    # smooth sphere, point light, perspective: flat and Gouraud miss the
    # highlight by far more than 1/255, Phong fp32 is within ~1e-5 of fp64
    scene = Scene(image=Image(width=96, height=96), lights=[Light(type="point", position=(1.0, 1.0, 3.0))],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2},
                                  material=Material(ks=0.8, shininess=60.0))])
    frame = auto.render(renderer, scene.replace(mode="auto"))
    choice = frame.auto
    assert not choice.proven
    assert (choice.mode, choice.precision, choice.tessellation) == ("phong", "fp32", {})
    assert full_size_error(renderer, scene, frame) <= choice.tolerance
    # and the cheaper modes really are out of tolerance, measured apart from auto
    for mode in ("flat", "gouraud"):
        assert full_size_error(renderer, scene, renderer.render(scene.replace(mode=mode))) > 1 / 255


def test_auto_with_loose_tolerance_takes_the_coarsest(renderer):
    # a tolerance of 1.0 admits every candidate: the cheapest is flat, fp32,
    # and the coarsest icosphere tried (subdivisions 3 -> 0)
    scene = Scene(image=Image(width=64, height=64), lights=[Light(type="directional")],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 3})])
    choice = auto.render(renderer, scene.replace(mode="auto", tolerance=1.0)).auto
    assert (choice.mode, choice.precision) == ("flat", "fp32")
    assert choice.tessellation == {0: {"subdivisions": 0}}


# --- every scene in the repository -------------------------------------------------

@pytest.mark.parametrize("path", SCENES, ids=[Path(p).stem for p in SCENES])
def test_plan_and_auto_on_every_scene(renderer, path):
    assert len(SCENES) >= 5
    scene = Scene.load(path).replace(width=64, height=64)
    out = subprocess.run([sys.executable, "-m", "polyshade", "plan", path, "--json"], capture_output=True,
                         text=True, env=dict(os.environ, POLYSHADE_VALIDATION="1"), timeout=300)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["upload_bytes"] > 0 and data["buffers"]["frame"] == 256
    frame = auto.render(renderer, scene.replace(mode="auto"))
    assert frame.auto.mode in ("flat", "gouraud", "phong")
    # the scene is the probe's size (64 <= 128 px), so the whole-image error against
    # a separate Phong fp64 render must be within the tolerance auto was given
    assert full_size_error(renderer, scene, frame) <= frame.auto.tolerance


# --- specialized against general ----------------------------------------------------

@pytest.mark.parametrize("path", SCENES, ids=[Path(p).stem for p in SCENES])
@pytest.mark.parametrize("precision", ["fp32", "fp64"])
def test_specialized_equals_general_bit_for_bit(renderer, path, precision):
    scene = Scene.load(path).replace(width=48, height=48, precision=precision)
    for mode in ("flat", "gouraud", "phong"):
        special = renderer.render(scene, mode=mode)
        general = renderer.render(scene, mode=mode, specialize=False)
        assert np.array_equal(special.visibility, general.visibility)
        # dropping a term whose coefficients are all zero adds exactly 0 less
        assert np.array_equal(special.color, general.color), (mode, np.abs(special.color - general.color).max())


def test_general_plan_assumes_nothing():
    scene = Scene.load(SCENES[0] if "ambient" in SCENES[0] else [p for p in SCENES if "ambient" in p][0])
    general = make_plan(prepare(scene.replace(mode="phong")), specialize=False)
    special = make_plan(prepare(scene.replace(mode="phong")))
    assert general.defines["SPECULAR"] == 1 and general.defines["ORTHOGRAPHIC"] == -1 and general.spec == {}
    assert special.defines["LIT"] == 0 and "normals" not in special.buffers and "normals" in general.buffers
    assert special.upload_bytes < general.upload_bytes


def test_the_renderer_leaves_auto_to_its_chooser(renderer):
    with pytest.raises(InputError, match=r"mode auto: choose the mode with polyshade.science.auto.render"):
        renderer.render(sphere().replace(mode="auto"))


def test_the_clip_pass_only_where_a_triangle_may_need_it(renderer, monkeypatch):
    """A sphere well inside the view needs no clipping: the plan leaves the clip pass out (and its
    compilation). A plane through the near plane needs it. And where the plan wrongly left it out, the
    renderer notices the triangles listed for clipping, makes the pass and renders again: the image
    still matches the float64 reference."""
    from polyshade.render import plan as plan_module
    from polyshade.science import reference as ref_module

    inside = sphere()
    assert not make_plan(prepare(inside)).clip_pass
    assert "clip" not in renderer.upload(inside).passes
    crossing = Scene(image=Image(width=32, height=32), camera=Camera(eye=(0.0, 0.0, 1.0), near=0.5),
                     lights=[Light(type="directional")],
                     objects=[Object(primitive="plane", params={"size": 4.0}, rotate=(80.0, 0.0, 0.0))])
    assert make_plan(prepare(crossing)).clip_pass
    monkeypatch.setattr(plan_module, "clip_pass_needed", lambda p: False)
    frame = renderer.render(crossing, max_chunk_faces=1)  # a new scene (two chunks), made under the wrong plan
    assert "clip" in renderer.upload(crossing, max_chunk_faces=1).passes
    ref = ref_module.render(prepare(crossing))
    assert (ref.triangle >= 0).sum() > 200 and np.array_equal(frame.visibility, ref.triangle)

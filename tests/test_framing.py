"""Framing: a scene file whose camera names no eye frames what it draws.

The rule (docs/scene-format.md, "Framing"): the bounding sphere's centre is
the centre of the drawn vertices' box, its radius the farthest vertex; the
eye looks from +z (up_axis "y") or -y (up_axis "z"), or along the camera's
own eye - target where it names an eye and fit = true; the sphere grown by
5% touches the narrower field-of-view half-angle; near and far bound it.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from polyshade.scene.format import Camera, Image, Object, Scene
from polyshade.scene.prepare import prepare


def load(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return Scene.load(path)


BALL = '[[object]]\nprimitive = "icosphere"\nscale = 3.0\ntranslate = [0.0, 14.0, 0.0]\n'


def test_the_rule_by_hand(tmp_path):
    """An icosphere of radius 3 at (0, 14, 0): the box is symmetric, so the centre is (0, 14, 0) and the
    radius 3; grown by 5%: 3.15. 640x480 at fov_y 45: the vertical half-angle 22.5 deg is the narrower
    (the horizontal one is atan(tan 22.5 x 4/3) = 28.9 deg), so the eye is 3.15 / sin 22.5 = 8.2313
    along +z, near 8.2313 - 3.15 = 5.0813, far 11.3813."""
    prep = prepare(load(tmp_path, BALL))
    d = 3.15 / math.sin(math.radians(22.5))
    assert np.allclose(prep.eye, [0.0, 14.0, d], atol=1e-9)
    assert prep.notes[0].startswith("camera framed to the scene's bounding sphere")
    near, far = 5.0813, 11.3813
    # the projection's near and far, read back from its z row: z_ndc = A z + B
    A, B = prep.projection[2, 2], prep.projection[2, 3]
    assert (B / (A - 1)) == pytest.approx(near, abs=1e-4) and (B / (A + 1)) == pytest.approx(far, abs=1e-4)


def test_the_framed_ball_fills_the_height(tmp_path, renderer):
    """The ball's silhouette subtends asin(3 / 8.2313) = 21.38 deg of the 22.5 deg half-height: a disc of
    240 tan(21.38) / tan(22.5) = 226.8 px radius about the image centre (the icosphere's facets cut it
    by at most a few pixels)."""
    frame = renderer.render(load(tmp_path, BALL))
    rows = np.nonzero((frame.visibility >= 0).any(axis=1))[0]
    cols = np.nonzero((frame.visibility >= 0).any(axis=0))[0]
    assert 2 * 220 <= len(rows) <= 2 * 228 and 2 * 220 <= len(cols) <= 2 * 228
    assert abs((rows[0] + rows[-1] + 1) / 2 - 240) <= 1 and abs((cols[0] + cols[-1] + 1) / 2 - 320) <= 1


def test_orthographic_fit(tmp_path):
    """Orthographic, 200 x 400 (aspect 0.5 < 1): the height must hold 2 x 3.15 across the width, 12.6 tall."""
    s = load(tmp_path, '[image]\nwidth = 200\nheight = 400\n[camera]\ntype = "orthographic"\n' + BALL)
    prep = prepare(s)
    assert prep.projection[1, 1] == pytest.approx(2 / 12.6)
    assert np.allclose(prep.view_vector, [0, 0, 1])


def test_z_up_looks_from_minus_y_with_z_up(tmp_path, renderer):
    """A box 1 x 1 x 4 standing along z: framed z-up, it stands upright in the image (taller than wide)."""
    s = load(tmp_path, '[image]\nwidth = 64\nheight = 64\n[camera]\nup_axis = "z"\n'
                       '[[object]]\nprimitive = "box"\nextents = [1.0, 1.0, 4.0]\n')
    prep = prepare(s)
    assert np.allclose(prep.view_vector, [0, -1, 0])
    vis = renderer.render(s).visibility >= 0
    assert vis.any(axis=1).sum() > 2 * vis.any(axis=0).sum()


def test_an_explicit_eye_renders_as_given(tmp_path):
    s = load(tmp_path, '[camera]\neye = [1.0, 2.0, 9.0]\n' + BALL)
    assert not s.camera.fit
    prep = prepare(s)
    assert np.array_equal(prep.eye, [1.0, 2.0, 9.0]) and prep.notes[:1] != ["camera framed"]


def test_fit_true_keeps_the_eyes_direction(tmp_path):
    s = load(tmp_path, '[camera]\neye = [3.0, 0.0, 0.0]\nfit = true\n' + BALL)
    prep = prepare(s)
    assert np.allclose(prep.view_vector, [1.0, 0.0, 0.0])
    assert np.allclose(prep.eye, [3.15 / math.sin(math.radians(22.5)), 14.0, 0.0])


def test_code_built_scenes_keep_the_default_camera():
    s = Scene(image=Image(width=8, height=8), objects=[Object(primitive="icosphere")])
    assert s.camera == Camera() and not s.render.headlight
    assert np.array_equal(prepare(s).eye, [0.0, 0.0, 3.0])


def test_a_file_without_lights_gets_a_headlight_unless_it_says_no(tmp_path):
    lit = prepare(load(tmp_path, BALL))
    assert np.allclose(lit.dir_to_light, [[0, 0, 1]])  # towards the eye: the light travels along the view
    assert any("headlight" in n for n in lit.notes)
    dark = prepare(load(tmp_path, "[render]\nheadlight = false\n" + BALL))
    assert len(dark.dir_to_light) == 0 and not any("headlight" in n for n in dark.notes)
    own = prepare(load(tmp_path, '[[light]]\ntype = "point"\n' + BALL))
    assert len(own.dir_to_light) == 0 and len(own.point_position) == 1


def polyshade(*args, cwd):
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    return subprocess.run([sys.executable, "-m", "polyshade", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=300)


def test_the_command_line_says_what_it_decided_and_what_does_not_show(tmp_path):
    (tmp_path / "fit.toml").write_text(BALL)
    proc = polyshade("render", "fit.toml", "-o", "fit.png", cwd=tmp_path)
    assert proc.returncode == 0 and "note: camera framed" in proc.stderr and "note: no lights" in proc.stderr
    assert "warning" not in proc.stderr
    # an eye given, looking away from the ball: nothing shows
    (tmp_path / "away.toml").write_text('[camera]\neye = [0.0, 0.0, 3.0]\n' + BALL)
    proc = polyshade("render", "away.toml", "-o", "away.png", cwd=tmp_path)
    assert proc.returncode == 0 and "warning: nothing of the scene reaches the image" in proc.stderr
    proc = polyshade("render", "away.toml", "-o", "strict.png", "--strict", cwd=tmp_path)
    assert proc.returncode == 2 and not (tmp_path / "strict.png").exists()
    assert proc.stderr.strip().splitlines()[-1].startswith("polyshade: --strict: nothing of the scene")
    # two objects, one of them behind the eye: named
    (tmp_path / "two.toml").write_text('[camera]\neye = [0.0, 0.0, 3.0]\n[[object]]\nprimitive = "icosphere"\n'
                                       '[[object]]\nprimitive = "box"\ntranslate = [3.0, 0.0, 9.0]\n')
    proc = polyshade("render", "two.toml", "-o", "two.png", cwd=tmp_path)
    assert "warning: object[1] (box) draw(s) no pixel" in proc.stderr
    proc = polyshade("render", "two.toml", "-o", "two2.png", "--fit", cwd=tmp_path)
    assert "warning" not in proc.stderr


@pytest.mark.parametrize("flag, name, words", [("-o", "out.tif", "polyshade writes PNG or OpenEXR"),
                                                ("-o", "out", "polyshade writes PNG or OpenEXR"),
                                                ("--raw", "a.txt", "name the file .npy")])
def test_output_names_are_checked_before_any_work(tmp_path, flag, name, words):
    (tmp_path / "s.toml").write_text(BALL)
    args = ["render", "s.toml", flag, name] + (["-o", "ok.png"] if flag == "--raw" else [])
    proc = polyshade(*args, cwd=tmp_path)
    assert proc.returncode == 2 and words in proc.stderr and proc.stderr.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # nothing rendered, nothing written


def test_no_objects_is_said(tmp_path):
    (tmp_path / "empty.toml").write_text("[image]\nwidth = 8\nheight = 8\n")
    proc = polyshade("render", "empty.toml", "-o", "e.png", cwd=tmp_path)
    assert proc.returncode == 0 and "note: the scene has no objects" in proc.stderr

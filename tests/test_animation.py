"""Animation: [animation] validated like the rest of the format, keyframes interpolated as computed by hand,
the orbit turning the camera, frames and movies written by `polyshade render`."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from PIL import Image, ImageSequence

from polyshade.batch.animation import frame_scene, interpolate
from polyshade.batch.jobs import plan
from polyshade.cli.main import main
from polyshade.errors import InputError
from polyshade.scene.format import Scene

BASE = """
[image]
width = 36
height = 30
[camera]
eye = [0.0, 0.0, 3.0]
[[light]]
type = "point"
position = [-3.0, 1.0, 3.0]
[[object]]
primitive = "icosphere"
subdivisions = 1
[object.material]
ks = 0.7
shininess = 20.0
"""


def scene(animation: str) -> Scene:
    return Scene.from_dict(__import__("tomllib").loads(textwrap.dedent(BASE) + textwrap.dedent(animation)))


def test_linear_smooth_and_step_against_hand_values():
    two = [(0, 0.0), (4, 10.0)]
    assert interpolate(two, 1, "linear") == pytest.approx(2.5)
    # two keys, smooth: 10 u^2 (3 - 2u), u = 1/4 -> 10 * 0.0625 * 2.5
    assert interpolate(two, 1, "smooth") == pytest.approx(1.5625)
    assert interpolate(two, 2, "smooth") == pytest.approx(5.0)
    # three keys, smooth: tangent at the middle key (30 - 0) / (6 - 0) = 5 a frame, 0 at the ends;
    # Hermite at u = 1/2: (v0 + v1) / 2 + (f1 - f0) (m0 - m1) / 8
    three = [(0, 0.0), (2, 10.0), (6, 30.0)]
    assert interpolate(three, 1, "smooth") == pytest.approx(5.0 + 2 * (0 - 5) / 8)  # 3.75
    assert interpolate(three, 4, "smooth") == pytest.approx(20.0 + 4 * (5 - 0) / 8)  # 22.5
    assert interpolate(three, 2, "smooth") == pytest.approx(10.0)  # through every key
    assert interpolate(three, 9, "linear") == 30.0 and interpolate(three, -1, "smooth") == 0.0  # held at the ends
    assert interpolate([(0, 1.0), (4, 5.0)], 3, "step") == 1.0
    modes = [(0, "flat"), (2, "phong")]
    assert [interpolate(modes, i, "linear") for i in range(4)] == ["flat", "flat", "phong", "phong"]
    ints = [(0, 1), (4, 2)]  # 1.25 -> 1, 1.5 -> 2 (half up), 1.75 -> 2
    assert [interpolate(ints, i) for i in range(5)] == [1, 1, 2, 2, 2]
    vec = interpolate([(0, [-3.0, 1.0, 3.0]), (4, [3.0, 1.0, 1.0])], 1)
    assert vec == pytest.approx([-1.5, 1.0, 2.5])


def test_frames_of_a_scene_and_the_orbit():
    s = scene("""
        [animation]
        frames = 5
        orbit = 360.0
        [[animation.track]]
        key = "light[0].position"
        keys = [[0, [-3.0, 1.0, 3.0]], [4, [3.0, 1.0, 3.0]]]
        [[animation.track]]
        key = "object[0].material.shininess"
        keys = [[0, 20.0], [4, 60.0]]
        interpolation = "smooth"
        [[animation.track]]
        key = "object[0].subdivisions"
        keys = [[0, 1], [4, 3]]
        [[animation.track]]
        key = "render.mode"
        keys = [[0, "flat"], [3, "gouraud"]]
        """)
    f1 = frame_scene(s, 1)
    assert f1.animation is None
    assert f1.lights[0].position == pytest.approx((-1.5, 1.0, 3.0))
    assert f1.objects[0].material.shininess == pytest.approx(20.0 + 40.0 * 0.15625)
    assert f1.objects[0].params["subdivisions"] == 2  # 1.5 rounds half up
    assert f1.render.mode == "flat" and frame_scene(s, 3).render.mode == "gouraud"
    # a quarter of the turn at frame 1 (360 * 1 / 5 = 72 degrees), about +y through the target:
    # (0, 0, 3) -> (3 sin 72, 0, 3 cos 72)
    a = math.radians(72.0)
    assert frame_scene(s, 1).camera.eye == pytest.approx((3 * math.sin(a), 0.0, 3 * math.cos(a)), abs=1e-12)
    assert frame_scene(s, 0).camera.eye == pytest.approx((0.0, 0.0, 3.0))
    jobs = plan([s], None, names=["x"])
    assert [j.fields["frame"] for j in jobs] == [0, 1, 2, 3, 4] and jobs[0].fields["frames"] == 5


@pytest.mark.parametrize("animation, message", [
    ("frames = 0", r"animation.frames: must be in 1..100000"),
    ("frames = 4\nspeed = 2", r"animation.speed: unknown key"),
    ("frames = 4\n[[animation.track]]\nkey = \"light[3].position\"\nkeys = [[0, [0.0, 0.0, 1.0]]]",
     r"animation.track\[0\].key: 'light\[3\].position': the scene has no light\[3\]"),
    ("frames = 4\n[[animation.track]]\nkey = \"object[0].material.shine\"\nkeys = [[0, 1.0]]",
     r"no key 'shine'"),
    ("frames = 4\n[[animation.track]]\nkey = \"object[0].material.shininess\"\nkeys = [[0, [1.0, 2.0, 3.0]]]",
     r"animation.track\[0\].keys\[0\]\[1\]: must be a number"),
    ("frames = 4\n[[animation.track]]\nkey = \"object[0].material.shininess\"\nkeys = [[2, 1.0], [1, 2.0]]",
     r"keys\[1\]\[0\]: frames must increase"),
    ("frames = 4\n[[animation.track]]\nkey = \"object[0].material.shininess\"\nkeys = [[9, 1.0]]",
     r"keys\[0\]\[0\]: must be in 0..3"),
    ("frames = 4\n[[animation.track]]\nkey = \"object[0].material\"\nkeys = [[0, 1.0]]", r"is a table"),
    ("frames = 4\ninterpolation = \"cubic\"", r"animation.interpolation: must be one of linear, smooth, step"),
])
def test_bad_animation_tables_are_one_line(animation, message):
    with pytest.raises(InputError, match=message):
        scene("[animation]\n" + animation)


def test_a_value_out_of_range_at_a_frame_names_the_frame():
    s = scene("""
        [animation]
        frames = 3
        [[animation.track]]
        key = "object[0].material.shininess"
        keys = [[0, 10.0], [2, -10.0]]
        """)
    with pytest.raises(InputError, match=r"frame 2: object\[0\].material.shininess: must be >= 0"):
        plan([s], None, names=["x"])


def test_a_frame_renders_as_the_still_scene_it_stands_for(renderer, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("POLYSHADE_VALIDATION", "1")
    path = tmp_path / "sweep.toml"
    path.write_text(textwrap.dedent(BASE) + textwrap.dedent("""
        [animation]
        frames = 5
        fps = 10
        [[animation.track]]
        key = "light[0].position"
        keys = [[0, [-3.0, 1.0, 3.0]], [4, [3.0, 1.0, 3.0]]]
        """))
    out = tmp_path / "o"
    out.mkdir()
    assert main(["render", str(path), "--mode", "gouraud", "-o", str(out / "f{frame:02d}.png"),
                 "--movie", str(tmp_path / "sweep.gif")]) == 0
    assert sorted(p.name for p in out.glob("*.png")) == [f"f{i:02d}.png" for i in range(5)]
    # frame 2 is half way: the light at (0, 1, 3), written by hand as a still scene
    still = Scene.from_dict(__import__("tomllib").loads(textwrap.dedent(BASE).replace("[-3.0, 1.0, 3.0]",
                                                                                       "[0.0, 1.0, 3.0]")))
    want = renderer.render(still, mode="gouraud").image
    assert np.array_equal(np.asarray(Image.open(out / "f02.png").convert("RGB")), want)
    assert not np.array_equal(np.asarray(Image.open(out / "f00.png").convert("RGB")), want)
    gif = Image.open(tmp_path / "sweep.gif")
    frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(gif)]
    assert len(frames) == 5 and frames[0].shape == (30, 36, 3)
    assert gif.info["duration"] == 100 and gif.info["loop"] == 0
    # GIF's palette of 256 colours: each frame within a few steps of its PNG
    assert np.abs(frames[2].astype(int) - want).max() <= 8


def test_an_animation_to_mp4(tmp_path, monkeypatch):
    monkeypatch.setenv("POLYSHADE_VALIDATION", "1")
    path = tmp_path / "turn.toml"
    path.write_text(textwrap.dedent(BASE) + "[animation]\nframes = 4\norbit = 90.0\n")
    assert main(["render", str(path), "-o", str(tmp_path / "turn.mp4")]) == 0
    data = (tmp_path / "turn.mp4").read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 500


def test_compare_animate_sweeps_the_light_across_the_strip(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("POLYSHADE_VALIDATION", "1")
    path = tmp_path / "sphere.toml"
    path.write_text(textwrap.dedent(BASE).replace("[-3.0, 1.0, 3.0]", "[0.0, 1.0, 3.0]"))  # in front, above
    out = tmp_path / "cmp.gif"
    assert main(["compare", str(path), "--animate", "--frames", "3", "--quiet", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "phong: worst RMSE" in printed and "wrote" in printed
    frames = [np.asarray(f.convert("RGB")).astype(int) for f in ImageSequence.Iterator(Image.open(out))]
    assert len(frames) == 3
    assert frames[0].shape == (30 + 14, 4 * 36 + 3 * 2, 3)  # label rows; flat | Gouraud | Phong | truth
    truth = [f[14:, 3 * 38:] for f in frames]
    assert np.abs(truth[0] - truth[2]).max() > 20  # the light moved
    # the light straight in front turned -60 and +60 degrees about the camera's up axis: the first
    # and last truth frames mirror each other (up to the GIF's palette)
    assert np.abs(truth[0] - truth[2][:, ::-1]).mean() < 4

"""polyshade compare: the picture, its numbers, and the command's handling of bad input."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image as PILImage

from polyshade.cli import main as cli
from polyshade.cli.compare import compare_figure
from polyshade.scene.format import Image, Light, Object, Scene

SCENE = """
[image]
width = 96
height = 72
[[light]]
type = "directional"
direction = [-1.0, -1.0, -1.0]
[[object]]
primitive = "icosphere"
subdivisions = 2
"""


def test_compare_figure_with_truth(renderer, tmp_path):
    scene = Scene(image=Image(width=96, height=72), lights=[Light(type="directional")],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 2})])
    out = tmp_path / "c.png"
    numbers = compare_figure(renderer, scene, out)
    assert set(numbers) == {"flat", "gouraud", "phong"}
    assert all(n["against"] == "truth" for n in numbers.values())
    assert numbers["phong"]["rmse"] < numbers["gouraud"]["rmse"]
    assert numbers["phong"]["rmse"] < numbers["flat"]["rmse"]
    img = np.asarray(PILImage.open(out))
    assert img.shape[1] > img.shape[0] * 0.8 and out.stat().st_size < 300_000
    assert img.std() > 10  # not blank


def test_compare_without_analytic_surface_uses_phong(renderer, tmp_path):
    scene = Scene(image=Image(width=64, height=48), lights=[Light(type="directional")],
                  objects=[Object(primitive="box", rotate=(30.0, 40.0, 0.0))])
    numbers = compare_figure(renderer, scene, tmp_path / "b.png")
    assert set(numbers) == {"flat", "gouraud"} and numbers["flat"]["against"] == "phong"


def test_compare_command(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("POLYSHADE_VALIDATION", "1")
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    out = tmp_path / "s_compare.png"
    assert cli.main(["compare", str(path), "-o", str(out)]) == 0
    assert out.stat().st_size > 1000
    assert "phong: RMSE" in capsys.readouterr().out
    # an existing output is kept unless --force
    before = out.read_bytes()
    assert cli.main(["compare", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists" in err and err.count("\n") == 1
    assert out.read_bytes() == before


@pytest.mark.parametrize("text, arg, message", [
    (None, "missing.toml", "not found"),
    ("[image]\nwidth = 0\n", "bad.toml", "image.width"),
    ("[[object]]\nprimitive = \"icosphere\"\nsubdivisions = 99\n", "big.toml", "subdivisions"),
])
def test_compare_bad_input_is_one_line(tmp_path, capsys, text, arg, message):
    path = tmp_path / arg
    if text is not None:
        path.write_text(text)
    assert cli.main(["compare", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_compare_refuses_to_overwrite_the_scene(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    assert cli.main(["compare", str(path), "-o", str(path), "--force"]) == 2
    assert "input file" in capsys.readouterr().err

"""The TOML scene format: defaults, overrides and every bad-input rule of docs/scene-format.md."""

import math

import pytest

from polyshade.errors import InputError
from polyshade.scene.format import Camera, Light, Material, Object, Scene


def write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def load_error(tmp_path, text) -> str:
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        Scene.load(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path) + ": ")
    return message


OBJ = "[[object]]\nprimitive = 'icosphere'\n"


def test_defaults_match_the_contract(tmp_path):
    s = Scene.load(write(tmp_path, ""))
    assert (s.image.width, s.image.height, s.image.background, s.image.srgb) == (640, 480, (0, 0, 0), False)
    c = s.camera
    assert (c.type, c.eye, c.target, c.up, c.fov_y, c.height, c.near, c.far) == (
        "perspective", (0, 0, 3), (0, 0, 0), (0, 1, 0), 45.0, 2.0, 0.1, 100.0)
    assert s.ambient == (1, 1, 1)
    assert s.lights == [] and s.objects == []
    assert (s.render.mode, s.render.interpolation, s.render.precision) == ("phong", "perspective", "fp32")


def test_object_and_light_defaults(tmp_path):
    s = Scene.load(write(tmp_path, OBJ + "[[light]]\ntype = 'directional'\n[[light]]\ntype = 'point'\n"))
    o = s.objects[0]
    assert o.primitive == "icosphere" and o.params == {"subdivisions": 3, "radius": 1.0}
    assert (o.normals, o.translate, o.rotate, o.scale, o.cull) == ("average", (0, 0, 0), (0, 0, 0), 1.0, "back")
    m = o.material
    assert (m.color, m.specular_color, m.ka, m.kd, m.ks, m.shininess) == ((0.8, 0.3, 0.2), (1, 1, 1), 0.1, 0.7, 0.5, 32.0)
    d, p = s.lights
    assert (d.type, d.direction, d.intensity) == ("directional", (-1, -1, -1), (1, 1, 1))
    assert (p.type, p.position, p.intensity, p.attenuation) == ("point", (2, 2, 2), (1, 1, 1), (1, 0, 0))


def test_full_example_and_ints_as_floats(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    text = """
[image]
width = 64
height = 32
background = [0, 0, 1]
srgb = true
[camera]
type = "orthographic"
eye = [0, 0, 5]
height = 3
near = -1
far = 10
[ambient]
intensity = [0.5, 0.5, 0.5]
[[light]]
type = "point"
position = [1, 2, 3]
attenuation = [0, 0, 1]
[[object]]
mesh = "tri.obj"
normals = "file"
scale = [1, -2, 3]
rotate = [90, 0, 0]
cull = "none"
[object.material]
ks = 1
shininess = 0
[render]
mode = "gouraud"
interpolation = "screen"
precision = "fp16"
"""
    s = Scene.load(write(tmp_path, text))
    assert s.image.background == (0.0, 0.0, 1.0) and isinstance(s.image.background[2], float)
    assert s.camera.type == "orthographic" and s.camera.near == -1.0
    assert s.objects[0].mesh == str(tmp_path / "tri.obj")
    assert s.objects[0].scale == (1.0, -2.0, 3.0)
    assert s.objects[0].material.ks == 1.0 and isinstance(s.objects[0].material.ks, float)
    assert s.render.mode == "gouraud" and s.render.precision == "fp16"


def test_mesh_path_is_relative_to_the_scene_file(tmp_path, monkeypatch):
    sub = tmp_path / "scenes"
    sub.mkdir()
    (sub / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (sub / "scene.toml").write_text('[[object]]\nmesh = "m.obj"\n')
    monkeypatch.chdir(tmp_path)
    s = Scene.load("scenes/scene.toml")
    assert s.objects[0].mesh == str(sub / "m.obj")
    # validating again (as prepare does) keeps the absolute path
    assert s.validate().objects[0].mesh == str(sub / "m.obj")


def test_scene_built_in_code_validates():
    s = Scene(objects=[Object(primitive="icosphere")], lights=[Light(type="directional", direction=(0, 0, -1))])
    v = s.validate()
    assert v.objects[0].params == {"subdivisions": 3, "radius": 1.0}
    assert v.lights[0].direction == (0.0, 0.0, -1.0)
    bad = Scene(objects=[Object(primitive="box", material=Material(ks=-0.5))])
    with pytest.raises(InputError, match=r"^scene: object\[0\]\.material\.ks: must be >= 0, got -0.5$"):
        bad.validate()


def test_replace_overrides():
    s = Scene(objects=[Object(primitive="box")])
    r = s.replace(mode="flat", width=100, height=50, precision="fp64", interpolation="screen", srgb=None)
    assert (r.render.mode, r.image.width, r.image.height, r.render.precision, r.render.interpolation) == (
        "flat", 100, 50, "fp64", "screen")
    # the original is left alone
    assert (s.render.mode, s.image.width) == ("phong", 640)
    assert s.with_overrides(camera=Camera(eye=(0, 0, 9))).camera.eye == (0, 0, 9)


@pytest.mark.parametrize(
    "changes, key",
    [
        ({"mode": "wire"}, "--mode"),
        ({"width": 0}, "--width"),
        ({"height": 16385}, "--height"),
        ({"precision": "fp8"}, "--precision"),
        ({"interpolation": "linear"}, "--interpolation"),
        ({"colour": 1}, "--colour"),
    ],
)
def test_replace_rejects_bad_overrides(changes, key):
    with pytest.raises(InputError) as info:
        Scene().replace(**changes)
    assert str(info.value).startswith(key + ":")


def test_exact_message_format(tmp_path):
    text = OBJ * 2 + OBJ + "[object.material]\nks = -0.5\n"
    message = load_error(tmp_path, text)
    assert message.endswith(": object[2].material.ks: must be >= 0, got -0.5")


def test_toml_syntax_error_names_file_and_line(tmp_path):
    message = load_error(tmp_path, "[image]\nwidth = 64\nheight = = 3\n")
    assert "line 3" in message


def test_missing_scene_file(tmp_path):
    with pytest.raises(InputError, match="not found"):
        Scene.load(tmp_path / "nope.toml")


BAD = [
    # unknown keys
    ("colour = 1\n", "colour"),
    ("[image]\nwidht = 3\n", "image.widht"),
    ("[camera]\nfov = 3\n", "camera.fov"),
    ("[ambient]\ncolor = [1, 1, 1]\n", "ambient.color"),
    ("[render]\nshading = 'flat'\n", "render.shading"),
    ("[[light]]\ntype = 'directional'\nposition = [1, 2, 3]\n", "light[0].position"),
    ("[[light]]\ntype = 'directional'\nattenuation = [1, 0, 0]\n", "light[0].attenuation"),
    ("[[light]]\ntype = 'point'\ndirection = [1, 2, 3]\n", "light[0].direction"),
    (OBJ + "colour = [1, 0, 0]\n", "object[0].colour"),
    (OBJ + "[object.material]\nshine = 3\n", "object[0].material.shine"),
    (OBJ + "sections = 8\n", "object[0].sections"),
    ("[[object]]\nprimitive = 'box'\nradius = 1\n", "object[0].radius"),
    # missing or contradictory keys
    ("[[light]]\nintensity = [1, 1, 1]\n", "light[0].type"),
    ("[[object]]\nnormals = 'area'\n", "object[0]"),
    ("[[object]]\nprimitive = 'box'\nmesh = 'a.obj'\n", "object[0].primitive"),
    (OBJ + "normals = 'file'\n", "object[0].normals"),
    ("[[object]]\nmesh = 'missing.obj'\n", "object[0].mesh"),
    ("[[object]]\nmesh = 'model.xyz'\n", "object[0].mesh"),
    # wrong types
    ("[image]\nwidth = '640'\n", "image.width"),
    ("[image]\nwidth = 640.0\n", "image.width"),
    ("[image]\nsrgb = 1\n", "image.srgb"),
    ("[image]\nbackground = [0, 0]\n", "image.background"),
    ("[image]\nbackground = 0.5\n", "image.background"),
    ("[camera]\nfov_y = true\n", "camera.fov_y"),
    ("[camera]\neye = [0, 0, '3']\n", "camera.eye[2]"),
    (OBJ + "[object.material]\nks = true\n", "object[0].material.ks"),
    (OBJ + "scale = false\n", "object[0].scale"),
    (OBJ + "subdivisions = 2.0\n", "object[0].subdivisions"),
    ("light = 3\n", "light"),
    ("image = 3\n", "image"),
    ("[render]\nmode = 1\n", "render.mode"),
    # out of range
    ("[image]\nwidth = 0\n", "image.width"),
    ("[image]\nheight = 16385\n", "image.height"),
    ("[image]\nbackground = [0, -0.1, 0]\n", "image.background[1]"),
    ("[ambient]\nintensity = [-1, 0, 0]\n", "ambient.intensity[0]"),
    ("[[light]]\ntype = 'point'\nintensity = [1, 1, -1]\n", "light[0].intensity[2]"),
    ("[[light]]\ntype = 'point'\nattenuation = [0, 0, 0]\n", "light[0].attenuation"),
    ("[[light]]\ntype = 'point'\nattenuation = [1, -1, 0]\n", "light[0].attenuation[1]"),
    ("[[light]]\ntype = 'directional'\ndirection = [0, 0, 0]\n", "light[0].direction"),
    ("[[light]]\ntype = 'spot'\n", "light[0].type"),
    (OBJ + "[object.material]\ncolor = [-0.1, 0, 0]\n", "object[0].material.color[0]"),
    (OBJ + "[object.material]\nspecular_color = [0, 0, -2]\n", "object[0].material.specular_color[2]"),
    (OBJ + "[object.material]\nka = -1\n", "object[0].material.ka"),
    (OBJ + "[object.material]\nkd = -1\n", "object[0].material.kd"),
    (OBJ + "[object.material]\nks = -0.5\n", "object[0].material.ks"),
    (OBJ + "[object.material]\nshininess = -1\n", "object[0].material.shininess"),
    (OBJ + "scale = 0\n", "object[0].scale"),
    (OBJ + "scale = [1, 0, 1]\n", "object[0].scale"),
    (OBJ + "subdivisions = -1\n", "object[0].subdivisions"),
    (OBJ + "radius = 0\n", "object[0].radius"),
    ("[[object]]\nprimitive = 'box'\nextents = [1, 0, 1]\n", "object[0].extents"),
    ("[[object]]\nprimitive = 'teapot'\n", "object[0].primitive"),
    (OBJ + "normals = 'smooth'\n", "object[0].normals"),
    (OBJ + "cull = 'front'\n", "object[0].cull"),
    ("[camera]\nnear = 0\n", "camera.near"),
    ("[camera]\nnear = -1\n", "camera.near"),
    ("[camera]\nnear = 10\nfar = 10\n", "camera.far"),
    ("[camera]\ntype = 'orthographic'\nnear = 5\nfar = 1\n", "camera.far"),
    ("[camera]\nfov_y = 0\n", "camera.fov_y"),
    ("[camera]\nfov_y = 180\n", "camera.fov_y"),
    ("[camera]\ntype = 'orthographic'\nheight = 0\n", "camera.height"),
    ("[camera]\ntype = 'fisheye'\n", "camera.type"),
    ("[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\n", "camera.target"),
    ("[camera]\nup = [0, 0, -2]\n", "camera.up"),
    ("[camera]\nup = [0, 0, 0]\n", "camera.up"),
    ("[render]\nmode = 'wireframe'\n", "render.mode"),
    ("[render]\ninterpolation = 'linear'\n", "render.interpolation"),
    ("[render]\nprecision = 'fp8'\n", "render.precision"),
    # NaN and Inf anywhere
    (OBJ + "[object.material]\nks = nan\n", "object[0].material.ks"),
    (OBJ + "translate = [0, inf, 0]\n", "object[0].translate[1]"),
    (OBJ + "rotate = [-inf, 0, 0]\n", "object[0].rotate[0]"),
    (OBJ + "scale = nan\n", "object[0].scale"),
    ("[camera]\neye = [nan, 0, 3]\n", "camera.eye[0]"),
    ("[camera]\nfar = inf\n", "camera.far"),
    ("[[light]]\ntype = 'point'\nposition = [0, 0, nan]\n", "light[0].position[2]"),
    ("[image]\nbackground = [0, inf, 0]\n", "image.background[1]"),
]


@pytest.mark.parametrize("text, key", BAD, ids=[k + "-" + str(i) for i, (_, k) in enumerate(BAD)])
def test_bad_input_names_the_key(tmp_path, text, key):
    message = load_error(tmp_path, text)
    assert f": {key}: " in message or message.endswith(f": {key}")


def test_second_object_index_in_message(tmp_path):
    message = load_error(tmp_path, OBJ + OBJ + "cull = 'front'\n")
    assert ": object[1].cull: " in message


def test_huge_int_is_rejected_not_a_traceback(tmp_path):
    message = load_error(tmp_path, OBJ + "scale = 1e400\n".replace("1e400", str(10**400)))
    assert "object[0].scale" in message


def test_nan_check_covers_every_vector():
    # the parser's finiteness check, not TOML, is what rejects NaN in code-built scenes
    s = Scene(lights=[Light(type="point", intensity=(1.0, math.nan, 1.0))])
    with pytest.raises(InputError, match=r"light\[0\]\.intensity\[1\]"):
        s.validate()


def test_a_loaded_scene_is_validated_once(tmp_path):
    """Scene.load checks the file; prepare checks it again only if it was changed since."""
    path = tmp_path / "s.toml"
    path.write_text('[[object]]\nprimitive = "icosphere"\n')
    scene = Scene.load(path)
    assert scene.validate() is scene  # nothing to check again
    assert scene.replace(width=20).validate().image.width == 20  # a checked override keeps it checked
    scene.objects[0].material.ks = -1.0  # changed in code: checked again, and refused
    with pytest.raises(InputError, match=r"object\[0\]\.material\.ks"):
        scene.validate()

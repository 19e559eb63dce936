"""The scene format's three descriptions agree: the validator, `polyshade schema`, docs/scene-format.md.

Each key the schema names is given to the validator at the schema's
default, and must be accepted and read back as that value; the documented
example (the first TOML block of docs/scene-format.md) must name every key
of the schema, commented out or not, and where it sets one, set the default.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from polyshade.errors import InputError
from polyshade.scene.format import Scene
from polyshade.scene.meshes import PRIMITIVES
from polyshade.scene.schema import schema

DOC = Path(__file__).resolve().parent.parent / "docs" / "scene-format.md"
S = schema()["properties"]
# keys whose example value in the document is an example, not the default
EXAMPLES = {("object", "mesh"), ("render", "headlight"), ("light", "type")}


def doc_block() -> str:
    text = DOC.read_text()
    return re.search(r"```toml\n(.*?)```", text, re.S).group(1)


@pytest.mark.parametrize("section", ["image", "camera", "render"])
def test_every_table_key_is_accepted_at_its_default(section):
    for key, p in S[section]["properties"].items():
        if "default" not in p:
            continue
        scene = Scene.from_dict({section: {key: p["default"]}})
        got = getattr(getattr(scene, section), key)
        want = p["default"]
        assert (list(got) if isinstance(got, tuple) else got) == want, (section, key)


def test_every_object_key_is_accepted_at_its_default():
    props = S["object"]["items"]["properties"]
    for key, p in props.items():
        if key in ("mesh", "primitive", "material", "name", "crease_angle", "file_color"):  # no single default
            continue
        prim = next((name for name, spec in PRIMITIVES.items() if key in spec), "icosphere")
        scene = Scene.from_dict({"object": [{"primitive": prim, key: p["default"]}]})
        o = scene.objects[0]
        got = o.params[key] if key in o.params else getattr(o, key)
        assert (list(got) if isinstance(got, tuple) else got) == p["default"], key
    for key, p in props["material"]["properties"].items():
        m = Scene.from_dict({"object": [{"primitive": "box", "material": {key: p["default"]}}]}).objects[0].material
        got = getattr(m, key)
        assert (list(got) if isinstance(got, tuple) else got) == p["default"], key


def test_every_field_of_the_format_is_in_the_schema():
    import dataclasses

    from polyshade.scene import format as F

    for cls, section in ((F.Image, S["image"]), (F.Camera, S["camera"]), (F.RenderSettings, S["render"]),
                         (F.Material, S["object"]["items"]["properties"]["material"])):
        assert {f.name for f in dataclasses.fields(cls)} == set(section["properties"]), cls.__name__
    obj = {f.name for f in dataclasses.fields(F.Object)} - {"params"}
    assert obj <= set(S["object"]["items"]["properties"])


def test_an_unknown_key_is_refused_everywhere():
    for section in ("image", "camera", "render"):
        with pytest.raises(InputError, match="unknown key"):
            Scene.from_dict({section: {"no_such_key": 1}})
    with pytest.raises(InputError, match="unknown key"):
        Scene.from_dict({"object": [{"primitive": "box", "no_such_key": 1}]})


def test_the_document_names_every_key_with_its_default():
    block = doc_block()
    parsed = tomllib.loads(block)
    named = set(re.findall(r"^#?\s*([a-z_]+)\s*=", block, re.M))
    sections = {"image": S["image"]["properties"], "camera": S["camera"]["properties"],
                "render": S["render"]["properties"], "ambient": S["ambient"]["properties"],
                "object": S["object"]["items"]["properties"],
                "material": S["object"]["items"]["properties"]["material"]["properties"]}
    primitive_params = {k for k, p in sections["object"].items() if "only" in p.get("description", "")}
    for section, props in sections.items():
        for key in props:
            if key in primitive_params or key == "material":
                continue  # the primitives' parameters have a table of their own in the document
            assert key in named, f"docs/scene-format.md does not name {section}.{key}"
    for section in ("image", "camera", "render", "ambient"):
        for key, value in parsed.get(section, {}).items():
            if (section, key) in EXAMPLES or "default" not in sections[section].get(key, {}):
                continue
            assert value == sections[section][key]["default"], (section, key)
    obj = parsed["object"][0]
    for key, value in obj.items():
        if key in ("material",) or (("object", key) in EXAMPLES):
            continue
        assert value == sections["object"][key]["default"], ("object", key)
    for key, value in obj["material"].items():
        assert value == sections["material"][key]["default"], ("material", key)
    for lt in parsed["light"]:
        variant = next(v for v in S["light"]["items"]["oneOf"] if v["properties"]["type"]["const"] == lt["type"])
        for key, value in lt.items():
            if key != "type":
                assert value == variant["properties"][key]["default"], (lt["type"], key)


def test_schema_command_prints_json():
    proc = subprocess.run([sys.executable, "-m", "polyshade", "schema"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    out = json.loads(proc.stdout)
    assert out["properties"]["render"]["properties"]["lighting"]["default"] == "phong"


def test_the_documents_key_table_is_the_generated_one():
    from polyshade.scene.schema import markdown

    text = DOC.read_text()
    table = text.split("<!-- keys -->\n", 1)[1].split("\n<!-- /keys -->", 1)[0]
    assert table == markdown(), "docs/scene-format.md: rerun `polyshade schema --markdown` into its key table"


def test_every_worked_example_of_an_object_is_valid():
    text = DOC.read_text()
    examples = text.split("## Objects, by example", 1)[1].split("## Framing", 1)[0]
    blocks = re.findall(r"```toml\n(.*?)```", examples, re.S)
    primitives = tomllib.loads(blocks[1])["object"]
    assert sorted(o["primitive"] for o in primitives) == sorted(PRIMITIVES)
    for o in primitives:  # every parameter shown, at its default, and accepted
        params = Scene.from_dict({"object": [o]}).objects[0].params
        shown = {k: tuple(v) if isinstance(v, list) else v for k, v in o.items() if k != "primitive"}
        defaults = {k: spec[1] for k, spec in PRIMITIVES[o["primitive"]].items()}
        assert shown == defaults and all(params[k] == v or tuple(params[k]) == v for k, v in shown.items())
    mesh = tomllib.loads(blocks[0])["object"][0]
    assert set(mesh) <= set(S["object"]["items"]["properties"])

"""The scene format as a JSON Schema, made from the definitions the validator uses.

``polyshade schema`` prints it; an editor given it validates and completes
scene files (TOML editors that read JSON Schemas, e.g. through Taplo).
Defaults come from the dataclasses of polyshade.scene.format, vocabularies
from polyshade.shading.modes and the format module, primitive parameters
from polyshade.scene.meshes: a key added there appears here, and
tests/test_schema.py holds docs/scene-format.md to the same list.
"""

from __future__ import annotations

import dataclasses

from polyshade.scene import format as F
from polyshade.scene.limits import PHOTOMETRIC_MAX
from polyshade.scene.meshes import MESH_FORMATS, PRIMITIVES
from polyshade.shading import models

VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
COLOUR = {"type": "array", "items": {"type": "number", "minimum": 0}, "minItems": 3, "maxItems": 3}
# colours and intensities: at most limits.PHOTOMETRIC_MAX (their products must stay in float32 range)
PHOTO = {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": PHOTOMETRIC_MAX},
         "minItems": 3, "maxItems": 3}


def _default(cls, name):
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    if f.default is not dataclasses.MISSING:
        v = f.default
    elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        v = f.default_factory()  # type: ignore[misc]
    else:
        return None
    return list(v) if isinstance(v, tuple) else v


def _table(cls, props: dict, description: str) -> dict:
    for name, p in props.items():
        d = _default(cls, name) if name in {f.name for f in dataclasses.fields(cls)} else None
        if d is not None and "default" not in p:
            p["default"] = d
    return {"type": "object", "description": description, "properties": props, "additionalProperties": False}


def image() -> dict:
    size = {"type": "integer", "minimum": 1, "maximum": F.MAX_IMAGE_SIZE}
    return _table(F.Image, {"width": dict(size, description="pixels"), "height": dict(size, description="pixels"),
                            "background": dict(PHOTO, description="linear RGB"),
                            "srgb": {"type": "boolean", "description": "encode linear -> sRGB before quantizing"}},
                  "the image")


def camera() -> dict:
    return _table(F.Camera, {
        "type": {"enum": list(F.CAMERA_TYPES), "description": "the projection"},
        "eye": dict(VEC3, description="world; none given: the camera frames the scene"),
        "target": dict(VEC3, description="world"),
        "up": dict(VEC3, description="world direction; default from up_axis"),
        "fov_y": {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 180, "description": "degrees"},
        "height": {"type": "number", "exclusiveMinimum": 0, "description": "orthographic vertical extent"},
        "near": {"type": "number", "description": "eye-space distance of the near plane (> 0 in perspective)"},
        "far": {"type": "number", "description": "eye-space distance of the far plane, > near"},
        "fit": {"type": "boolean", "description": "frame the bounding sphere of what the scene draws"},
        "up_axis": {"enum": list(F.UP_AXES), "description": "the world's up: up's default and the framing view"},
        "from_file": {"type": "boolean", "description": "the first camera of the scene's glTF/GLB meshes "
                                                         "(also written camera = \"file\")"},
    }, "the camera (docs/scene-format.md, Geometry and camera; Framing)")


def light() -> dict:
    base = {"directional": {"direction": dict(VEC3, description="the way the light travels")},
            "point": {"position": dict(VEC3, description="world"),
                      "attenuation": dict(COLOUR, description="constant, linear, quadratic")}}
    variants = []
    for kind, extra in base.items():
        props = {"type": {"const": kind}, "intensity": dict(PHOTO, description="linear RGB"), **extra}
        for k, p in props.items():
            if k != "type":
                p["default"] = _default(F.Light, k)
        variants.append({"type": "object", "properties": props, "required": ["type"], "additionalProperties": False})
    return {"type": "array", "items": {"oneOf": variants}}


def material() -> dict:
    num = {"type": "number", "minimum": 0}
    photo = dict(num, maximum=PHOTOMETRIC_MAX)
    return _table(F.Material, {"color": dict(PHOTO, description="Cd"), "specular_color": dict(PHOTO, description="Cs"),
                               "ka": dict(photo), "kd": dict(photo), "ks": dict(photo),
                               "shininess": dict(num, description="n")}, "the object's material")


def obj() -> dict:
    props = {
        "mesh": {"type": "string", "description": "a file relative to the scene: " + ", ".join(MESH_FORMATS)},
        "primitive": {"enum": list(PRIMITIVES), "description": "a built-in shape instead of a mesh"},
        "normals": {"enum": list(F.NORMAL_METHODS), "default": "average", "description": "how vertex normals are made"},
        "crease_angle": {"type": "number", "exclusiveMinimum": 0, "maximum": 180, "description": "degrees"},
        "flip": {"type": "boolean", "default": False, "description": "reverse every face's winding"},
        "file_color": {"type": "boolean", "description": "glTF: the file's base colour as the material colour "
                                                          "(default: where the material gives no color)"},
        "translate": dict(VEC3, default=[0.0, 0.0, 0.0], description="world units"),
        "rotate": dict(VEC3, default=[0.0, 0.0, 0.0], description="Euler degrees, X then Y then Z"),
        "scale": {"oneOf": [{"type": "number"}, VEC3], "default": 1.0, "description": "applied first; never 0"},
        "cull": {"enum": list(F.CULLS), "default": "back", "description": "none: two-sided lighting"},
        "material": material(),
        "name": {"type": "string", "description": "in messages; default: the file's or primitive's name"},
    }
    for name, spec in PRIMITIVES.items():
        for param, (kind, default, lo, hi) in spec.items():
            p = {"int": {"type": "integer"}, "float": {"type": "number", "exclusiveMinimum": 0},
                 "vec3": dict(COLOUR)}[kind]
            p = dict(p, default=list(default) if isinstance(default, tuple) else default,
                     description=f"{name} only")
            if lo is not None:
                p["minimum"] = lo
            if hi is not None:
                p["maximum"] = hi
            props.setdefault(param, p)
    return {"type": "array", "items": {"type": "object", "properties": props, "additionalProperties": False,
                                       "oneOf": [{"required": ["mesh"]}, {"required": ["primitive"]}]}}


def render() -> dict:
    return _table(F.RenderSettings, {
        "mode": {"enum": list(F.MODES), "description": "where the lighting model runs; auto: the cheapest in tolerance"},
        "interpolation": {"enum": list(F.INTERPOLATIONS), "description": "of attributes across a triangle"},
        "precision": {"enum": list(F.PRECISIONS), "description": "of the shading arithmetic"},
        "arithmetic": {"enum": list(F.ARITHMETICS), "description": "exact, or fast: cheaper pow and normalization "
                                                                   "of bounded error"},
        "raster": {"enum": list(F.RASTERS), "description": "scanline: the classic incremental span form"},
        "rasterizer": {"enum": list(F.RASTERIZERS), "description": "visibility: atomic per pixel, or tiled "
                                                                   "(binned to tiles, written once)"},
        "interpolants": {"enum": list(F.INTERPOLANTS), "description": "weights, or planes: plane equations set "
                                                                       "up once a triangle (rounds differently)"},
        "backend": {"enum": list(F.BACKENDS), "description": "graphics: lavapipe's own vertex + fragment pipeline"},
        "lighting": {"type": "string", "description": "one of " + ", ".join(models.registered())
                     + ", a .glsl file relative to the scene, or module:name"},
        "lighting_twin": {"type": "string", "description": "the numpy twin of a .glsl model"},
        "tolerance": {"oneOf": [{"type": "number", "minimum": 0}, {"type": "string", "pattern": r"^\S+ steps?$"}],
                      "description": "mode auto: largest error, linear or \"N steps\" of 8 bits"},
        "headlight": {"type": "boolean", "description": "a directional light along the view (the default of a "
                                                        "file without lights)"},
        "samples": {"type": "integer", "minimum": 1, "maximum": F.MAX_SAMPLES,
                    "description": "k: k x k supersampling with a box filter"},
    }, "how the scene is rendered")


def animation() -> dict:
    track = {"type": "object", "additionalProperties": False, "required": ["key", "keys"], "properties": {
        "key": {"type": "string", "description": "the animated key's path: light[0].position, camera.eye, "
                                                 "object[0].material.shininess, object[0].subdivisions, render.mode"},
        "keys": {"type": "array", "items": {"type": "array", "minItems": 2, "maxItems": 2}, "minItems": 1,
                 "description": "[frame, value] keyframes, frames increasing"},
        "interpolation": {"enum": list(F.ANIMATION_INTERPOLATIONS),
                          "description": "between keyframes (default: animation.interpolation); text is held"},
    }}
    return _table(F.Animation, {
        "frames": {"type": "integer", "minimum": 1, "maximum": F.MAX_FRAMES, "description": "frames 0 .. frames-1"},
        "fps": {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 1000,
                "description": "frames a second of the GIF or MP4"},
        "orbit": {"type": "number", "description": "degrees the camera turns about its up axis through its target "
                                                   "over the animation (turntable)"},
        "interpolation": {"enum": list(F.ANIMATION_INTERPOLATIONS), "description": "the tracks' default: linear, "
                          "smooth (a cubic through the keys, easing at the ends) or step"},
        "track": {"type": "array", "items": track, "default": [], "description": "[[animation.track]]: keyed values"},
    }, "the scene as a sequence of frames (docs/animation.md)")


def schema() -> dict:
    """The JSON Schema (draft 2020-12) of a scene file."""
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "polyshade scene",
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "image": image(),
            "camera": camera(),
            "ambient": {"type": "object", "additionalProperties": False,
                        "properties": {"intensity": dict(PHOTO, default=[1.0, 1.0, 1.0],
                                                         description="I_ambient, linear RGB")}},
            "light": light(),
            "object": obj(),
            "render": render(),
            "animation": animation(),
        },
    }


def _kind(p: dict) -> str:
    if "enum" in p:
        return " \\| ".join(f"`{json_value(v)}`" for v in p["enum"])
    if "oneOf" in p:
        return " or ".join(_kind(q) for q in p["oneOf"])
    t = p.get("type")
    if t == "array":
        return f"[{p['items'].get('type', '')} x {p.get('minItems', '')}]"
    return t or ""


def _range(p: dict) -> str:
    parts = []
    for k, sym in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<")):
        if k in p:
            parts.append(f"{sym} {p[k]:g}" if isinstance(p[k], float) else f"{sym} {p[k]}")
    if p.get("type") == "array" and "minimum" in p.get("items", {}):
        parts.append(f"each >= {p['items']['minimum']}")
    if p.get("type") == "array" and "maximum" in p.get("items", {}):
        parts.append(f"each <= {p['items']['maximum']:g}")
    return ", ".join(parts)


def json_value(v) -> str:
    import json

    return json.dumps(v)


def markdown() -> str:
    """Every key of the format as a Markdown table: section, key, type, default, range, meaning."""
    s = schema()["properties"]
    rows = []

    def add(section, props):
        for key, p in props.items():
            if key == "material" and section == "[[object]]":
                continue
            default = json_value(p["default"]) if "default" in p else ""
            meaning = p.get("description", "").replace("|", "\\|")
            rows.append(f"| `{section}` | `{key}` | {_kind(p)} | {f'`{default}`' if default else ''} | {_range(p)} | "
                        f"{meaning} |")

    add("[image]", s["image"]["properties"])
    add("[camera]", s["camera"]["properties"])
    add("[ambient]", s["ambient"]["properties"])
    for variant in s["light"]["items"]["oneOf"]:
        kind = variant["properties"]["type"]["const"]
        add(f"[[light]] {kind}", {k: v for k, v in variant["properties"].items() if k != "type"})
    add("[[object]]", s["object"]["items"]["properties"])
    add("[object.material]", s["object"]["items"]["properties"]["material"]["properties"])
    add("[render]", s["render"]["properties"])
    add("[animation]", {k: v for k, v in s["animation"]["properties"].items() if k != "track"})
    add("[[animation.track]]", s["animation"]["properties"]["track"]["items"]["properties"])
    head = ["| section | key | type | default | range | meaning |", "|---|---|---|---|---|---|"]
    return "\n".join(head + rows)

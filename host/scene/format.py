"""The TOML scene format (docs/scene-format.md): dataclasses, loading, validation.

A scene is read with ``Scene.load(path)`` or built in code from the
dataclasses below, whose defaults are the contract's. Every value is checked
by the same code path (``Scene.from_dict``): a code-built scene is checked by
``scene.validate()``, which ``prepare`` calls. Any fault raises
``InputError`` with one line of the form ``<source>: <key path>: <problem>``,
e.g. ``scene.toml: object[2].material.ks: must be >= 0, got -0.5``. Array
entries are numbered from 0 in file order.

Positions and directions are world-space tuples of three floats; colours and
intensities are linear RGB tuples; angles are degrees.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from polyshade.errors import InputError
import polyshade.scene.limits as limits
from polyshade.scene.meshes import MESH_FORMATS, PRIMITIVES
from polyshade.shading import models
from polyshade.shading.modes import (ARITHMETICS, AUTO, BACKENDS, INTERPOLANTS, INTERPOLATIONS, MODE_NAMES, PRECISIONS,
                                     RASTERIZERS, RASTERS)

Vec3 = tuple[float, float, float]

MODES = (*MODE_NAMES, AUTO)  # auto: the cheapest that meets render.tolerance
NORMAL_METHODS = ("average", "area", "angle", "file", "facet")  # facet: an extension, one normal per face
CULLS = ("back", "none")
CAMERA_TYPES = ("perspective", "orthographic")
UP_AXES = {"y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
# the eye where none is given: 3 units in front of the origin, as seen with that up axis
DEFAULT_EYES = {"y": (0.0, 0.0, 3.0), "z": (0.0, -3.0, 0.0)}
LIGHT_TYPES = ("directional", "point")
MAX_IMAGE_SIZE = 16384
MAX_SAMPLES = 16  # supersampling factor per axis


@dataclass
class Image:
    width: int = 640  # pixels
    height: int = 480  # pixels
    background: Vec3 = (0.0, 0.0, 0.0)  # linear RGB
    srgb: bool = False  # encode linear -> sRGB before quantizing


@dataclass
class Camera:
    type: str = "perspective"  # "perspective" | "orthographic"
    eye: Vec3 = (0.0, 0.0, 3.0)  # world
    target: Vec3 = (0.0, 0.0, 0.0)  # world
    up: Vec3 = (0.0, 1.0, 0.0)  # world direction
    fov_y: float = 45.0  # degrees, perspective only
    height: float = 2.0  # world units of the vertical extent, orthographic only
    near: float = 0.1  # eye-space distance
    far: float = 100.0
    # fit: frame the bounding sphere of what the scene draws (eye distance, near, far, target
    # chosen by prepare; docs/scene-format.md, "Framing"); a scene file's camera without `eye` fits
    fit: bool = False
    up_axis: str = "y"  # "y" | "z": the world's up for `up`'s default and the framing direction
    from_file: bool = False  # camera = "file": the first camera of the scene's glTF/GLB meshes


@dataclass
class Light:
    type: str  # "directional" | "point"
    direction: Vec3 = (-1.0, -1.0, -1.0)  # world; the way the light travels (directional)
    position: Vec3 = (2.0, 2.0, 2.0)  # world (point)
    intensity: Vec3 = (1.0, 1.0, 1.0)  # linear RGB
    attenuation: Vec3 = (1.0, 0.0, 0.0)  # constant, linear, quadratic (point)


LIGHT_KEYS = {
    "directional": ("type", "direction", "intensity"),
    "point": ("type", "position", "intensity", "attenuation"),
}


@dataclass
class Material:
    color: Vec3 = (0.8, 0.3, 0.2)  # Cd, diffuse and ambient colour
    specular_color: Vec3 = (1.0, 1.0, 1.0)  # Cs
    ka: float = 0.1
    kd: float = 0.7
    ks: float = 0.5
    shininess: float = 32.0  # n_shiny


@dataclass
class Object:
    """One mesh: a file (``mesh``, absolute once validated) or a ``primitive``.

    ``params`` holds the primitive's parameters (see ``meshes.PRIMITIVES``);
    after validation every parameter is present. ``name`` is only used in
    messages; it defaults to the file name or the primitive name.
    """

    mesh: str | None = None
    primitive: str | None = None
    params: dict = field(default_factory=dict)
    normals: str = "average"  # average | area | angle | file | facet (each face its own normal)
    translate: Vec3 = (0.0, 0.0, 0.0)  # world units
    rotate: Vec3 = (0.0, 0.0, 0.0)  # Euler degrees, applied X then Y then Z
    scale: float | Vec3 = 1.0
    cull: str = "back"  # back | none
    # computed normals split at edges sharper than this (degrees); None: smooth everywhere
    crease_angle: float | None = None
    flip: bool = False  # reverse every face's winding (a mesh whose faces wind clockwise seen from outside)
    # a glTF mesh whose material gives no color: its file's base colour (factor x texture mean) is used
    file_color: bool = False
    material: Material = field(default_factory=Material)
    name: str | None = None


@dataclass
class RenderSettings:
    mode: str = "phong"
    interpolation: str = "perspective"
    precision: str = "fp32"
    # exact | fast: the lighting's pow and normalizations swapped for cheaper forms of bounded
    # error (docs/lighting-models.md, "Fast arithmetic")
    arithmetic: str = "exact"
    raster: str = "barycentric"  # barycentric | scanline (the classic incremental span form)
    rasterizer: str = "atomic"  # atomic | tiled: how visibility is found (docs/rasterization.md)
    # weights | planes: how the shade pass evaluates what it interpolates (planes: plane equations
    # set up once a triangle; rounds differently, an option: docs/rasterization.md)
    interpolants: str = "weights"
    tolerance: float = 1.0 / 255.0  # mode = "auto": largest error allowed, linear intensity
    backend: str = "compute"  # compute | graphics (lavapipe's own vertex + fragment pipeline)
    # a directional light along the view direction, for scenes with no lights of their own
    # (a scene file with no [[light]] gets it unless it says headlight = false)
    headlight: bool = False
    samples: int = 1  # k: k x k supersampling, box filter (anti-aliasing); 1..16
    # the lighting model: a registered name, a user's GLSL file (absolute once loaded) or module:name
    lighting: str = "phong"
    lighting_twin: str | None = None  # the model's numpy twin, where it is not the .py beside the .glsl


ANIMATION_INTERPOLATIONS = ("linear", "smooth", "step")
MAX_FRAMES = 100_000


@dataclass
class Track:
    """One animated key: ``key`` is its path in the scene file ("light[0].position",
    "object[0].material.shininess", "object[0].subdivisions", "camera.eye", "render.mode"),
    ``keys`` its (frame, value) keyframes in frame order; between them the value is interpolated
    (linear, smooth: a cubic through every key that eases in and out at the ends, step: held).
    Text and true/false values are always held; integers are interpolated, then rounded."""

    key: str
    keys: list = field(default_factory=list)  # [(frame, value), ...]
    interpolation: str = "linear"


@dataclass
class Animation:
    """``[animation]``: frames 0 .. frames-1; the camera turns ``orbit`` degrees about its up axis
    through its target over the whole animation (a turntable: frame i at orbit * i / frames);
    ``track`` lists the keyed values (polyshade.batch.animation evaluates them)."""

    frames: int = 1
    fps: float = 12.0  # frames a second of the GIF or MP4
    orbit: float = 0.0  # degrees over the animation; 360: a full turn that loops
    interpolation: str = "linear"  # the tracks' default
    track: list = field(default_factory=list)  # [Track, ...]


@dataclass
class Scene:
    image: Image = field(default_factory=Image)
    camera: Camera = field(default_factory=Camera)
    ambient: Vec3 = (1.0, 1.0, 1.0)  # I_ambient, linear RGB
    lights: list[Light] = field(default_factory=list)
    objects: list[Object] = field(default_factory=list)
    render: RenderSettings = field(default_factory=RenderSettings)
    animation: Animation | None = None  # [animation]: the scene as a sequence of frames
    source: str = "scene"  # what error messages start with (the file name)
    base_dir: str = "."  # relative mesh paths are relative to this
    # repr of the scene as last validated: a scene read by Scene.load (or made by replace from
    # one) is not checked again by prepare unless it was changed since
    _checked: str | None = field(default=None, init=False, repr=False, compare=False)

    # -- reading -------------------------------------------------------------

    @classmethod
    def load(cls, path: str | os.PathLike) -> Scene:
        """Read and validate a TOML scene file; mesh paths are relative to it."""
        source = os.fspath(path)
        # a regular file of at most limits.MAX_SCENE_BYTES (a device such as /dev/zero is refused at once)
        raw = limits.read_limited(path, source, limits.MAX_SCENE_BYTES, "scene file")
        if raw.startswith(b"\xef\xbb\xbf"):
            raw = raw[3:]  # a UTF-8 byte-order mark, as some editors write
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise InputError(f"{source}: not UTF-8 text: {e}") from None
        depth, line = limits.toml_depth(text)
        if depth:
            raise InputError(f"{source}: line {line}: arrays or inline tables nested more than "
                             f"{limits.MAX_TOML_DEPTH} deep")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            # the message already says "(at line L, column C)"
            raise InputError(f"{source}: TOML syntax error: {e}") from None
        except RecursionError:  # the scan above should have refused it first
            raise InputError(f"{source}: arrays or inline tables nested too deeply") from None
        return cls.from_dict(data, Path(path).resolve().parent, source=source)

    @classmethod
    def from_dict(cls, d: dict, base_dir: str | os.PathLike = ".", source: str = "scene") -> Scene:
        """Validate a TOML-shaped dict (as ``tomllib`` returns) into a Scene."""
        return _Parser(source, base_dir).scene(d)

    def to_dict(self) -> dict:
        """The TOML-shaped dict of this scene (the inverse of ``from_dict``)."""
        objects = []
        for o in self.objects:
            d = {k: v for k, v in dataclasses.asdict(o).items() if k not in ("params", "material")}
            d = {k: v for k, v in d.items() if v is not None}
            d.update(o.params if isinstance(o.params, dict) else {})
            d["material"] = dataclasses.asdict(o.material) if dataclasses.is_dataclass(o.material) else o.material
            objects.append(d)
        lights = []
        for light in self.lights:
            keys = LIGHT_KEYS.get(light.type, ("type",))
            lights.append({k: getattr(light, k) for k in keys})
        d = {
            "image": dataclasses.asdict(self.image),
            "camera": dataclasses.asdict(self.camera),
            "ambient": {"intensity": self.ambient},
            "light": lights,
            "object": objects,
            "render": dataclasses.asdict(self.render),
        }
        if self.animation is not None:
            a = self.animation
            d["animation"] = {"frames": a.frames, "fps": a.fps, "orbit": a.orbit, "interpolation": a.interpolation,
                              "track": [{"key": t.key, "keys": [list(k) for k in t.keys],
                                         "interpolation": t.interpolation} for t in a.track]}
        return d

    def validate(self) -> Scene:
        """This scene checked (raises InputError naming the key): itself if it was checked as it is."""
        if self._checked is not None and self._checked == repr(self):
            return self
        return Scene.from_dict(self.to_dict(), self.base_dir, source=self.source)

    # -- overriding ----------------------------------------------------------

    def replace(self, **changes: Any) -> Scene:
        """A copy with some settings changed; ``None`` values are ignored.

        Besides the dataclass fields (``image=``, ``camera=``, ...), the
        command-line overrides ``mode``, ``interpolation``, ``precision``, ``arithmetic``,
        ``width``, ``height``, ``srgb`` and ``background`` are accepted; they
        are checked and a bad one is reported as ``--width: ...`` etc.
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        p = _Parser("command line", self.base_dir)
        render, image, camera, top = {}, {}, {}, {}
        for key, value in changes.items():
            opt = "--" + key.replace("_", "-")
            if key == "mode":
                render[key] = p.choice(value, opt, MODES)
            elif key == "interpolation":
                render[key] = p.choice(value, opt, INTERPOLATIONS)
            elif key == "precision":
                render[key] = p.choice(value, opt, PRECISIONS)
            elif key == "arithmetic":
                render[key] = p.choice(value, opt, ARITHMETICS)
            elif key == "raster":
                render[key] = p.choice(value, opt, RASTERS)
            elif key == "rasterizer":
                render[key] = p.choice(value, opt, RASTERIZERS)
            elif key == "interpolants":
                render[key] = p.choice(value, opt, INTERPOLANTS)
            elif key == "tolerance":
                render[key] = p.tolerance(value, opt)
            elif key == "backend":
                render[key] = p.choice(value, opt, BACKENDS)
            elif key in ("lighting", "lighting_twin"):
                # paths given on the command line are the user's, relative to where they are
                here = _Parser("command line", ".")
                render[key] = here.lighting(value, opt) if key == "lighting" else here.path(value, opt)
            elif key in ("width", "height"):
                image[key] = p.integer(value, opt, 1, MAX_IMAGE_SIZE)
            elif key == "srgb":
                image[key] = p.boolean(value, opt)
            elif key == "fit":
                camera[key] = p.boolean(value, opt)
            elif key == "samples":
                render[key] = p.integer(value, opt, 1, MAX_SAMPLES)
            elif key == "background":
                image[key] = p.vec3(value, opt, minimum=0.0, photometric=True)
            elif key in {f.name for f in dataclasses.fields(self)}:
                top[key] = value
            else:
                raise InputError(f"{opt}: unknown setting")
        new = dataclasses.replace(self, **top)
        if render:
            new.render = dataclasses.replace(new.render, **render)
        if image:
            new.image = dataclasses.replace(new.image, **image)
        if camera:
            new.camera = dataclasses.replace(new.camera, **camera)
        if not top and self._checked is not None and self._checked == repr(self):
            new._checked = repr(new)  # only checked settings changed
        return new

    with_overrides = replace


def _fmt(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a table"
    return repr(value)


class _Parser:
    """Checks one TOML-shaped value at a time; ``key`` is its dotted path."""

    def __init__(self, source: str, base_dir: str | os.PathLike):
        self.source = source
        self.base_dir = os.path.abspath(os.fspath(base_dir))

    def fail(self, key: str, problem: str):
        raise InputError(f"{self.source}: {key}: {problem}" if self.source != "command line" else f"{key}: {problem}")

    # -- scalars ---------------------------------------------------------------

    def number(self, v, key, minimum=None, above=None, below=None, photometric=False) -> float:
        """A finite float (ints accepted, bools not) within the given bounds and limits.number_problem's range
        (``photometric``: a colour, intensity or coefficient)."""
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(key, f"must be a number, got {_fmt(v)}")
        if isinstance(v, int):
            try:
                x = float(v)
            except OverflowError:
                self.fail(key, f"must be a finite number, got {v}")
        else:
            x = v
        if not math.isfinite(x):
            self.fail(key, f"must be a finite number, got {v!r}")
        problem = limits.number_problem(x, photometric)
        if problem:
            self.fail(key, problem)
        if minimum is not None and x < minimum:
            self.fail(key, f"must be >= {minimum:g}, got {v!r}")
        if above is not None and x <= above:
            self.fail(key, f"must be > {above:g}, got {v!r}")
        if below is not None and x >= below:
            self.fail(key, f"must be < {below:g}, got {v!r}")
        return x

    def integer(self, v, key, lo, hi) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(key, f"must be an integer, got {_fmt(v)}")
        if not lo <= v <= hi:
            self.fail(key, f"must be in {lo}..{hi}, got {v}")
        return int(v)

    def boolean(self, v, key) -> bool:
        if not isinstance(v, bool):
            self.fail(key, f"must be true or false, got {_fmt(v)}")
        return v

    def tolerance(self, v, key) -> float:
        """Linear intensity (a number), or 8-bit steps as a string such as "2 steps"."""
        if isinstance(v, str):
            words = v.split()
            if len(words) == 2 and words[1] in ("step", "steps"):
                try:
                    return self.number(float(words[0]), key, minimum=0.0) / 255.0
                except ValueError:
                    pass
            self.fail(key, f"must be a number (linear intensity) or \"N steps\" (8-bit steps), got {v!r}")
        return self.number(v, key, minimum=0.0)

    def choice(self, v, key, choices) -> str:
        if not isinstance(v, str):
            self.fail(key, f"must be a string, one of {', '.join(choices)}; got {_fmt(v)}")
        if v not in choices:
            self.fail(key, f"must be one of {', '.join(choices)}; got {v!r}")
        return v

    def vec3(self, v, key, minimum=None, nonzero=False, photometric=False) -> Vec3:
        if not isinstance(v, (list, tuple)) or len(v) != 3:
            self.fail(key, f"must be a list of 3 numbers, got {_fmt(v)}")
        out = tuple(self.number(x, f"{key}[{i}]", minimum=minimum, photometric=photometric) for i, x in enumerate(v))
        if nonzero and not any(out):
            self.fail(key, f"must not be all zero, got {list(v)!r}")
        return out

    def table(self, d, key, allowed) -> dict:
        if not isinstance(d, dict):
            self.fail(key, f"must be a table, got {_fmt(d)}")
        for k in d:
            if k not in allowed:
                where = f"{key}.{k}" if key else k
                self.fail(where, f"unknown key (expected one of: {', '.join(allowed)})")
        return d

    def array_of_tables(self, v, key) -> list:
        if isinstance(v, dict):
            v = [v]
        if not isinstance(v, (list, tuple)):
            self.fail(key, f"must be an array of tables ([[{key}]]), got {_fmt(v)}")
        return list(v)

    # -- sections --------------------------------------------------------------

    def scene(self, d) -> Scene:
        self.table(d, "", ("image", "camera", "ambient", "light", "object", "render", "animation"))
        ambient = self.table(d.get("ambient", {}), "ambient", ("intensity",))
        lights = self.array_of_tables(d.get("light", []), "light")
        objects = self.array_of_tables(d.get("object", []), "object")
        render = self.render(d.get("render", {}))
        if "headlight" not in d.get("render", {}) and not lights:
            render.headlight = True  # a file with no lights is lit from the eye unless it says otherwise
        from_file = d.get("camera") == "file"  # camera = "file": the glTF file's own camera
        camera = self.camera({} if from_file else d.get("camera", {}))
        if from_file:
            camera = dataclasses.replace(camera, fit=False, from_file=True)
        scene = Scene(
            image=self.image(d.get("image", {})),
            camera=camera,
            ambient=self.vec3(ambient.get("intensity", Scene.ambient), "ambient.intensity", minimum=0.0,
                              photometric=True),
            lights=[self.light(x, f"light[{i}]") for i, x in enumerate(lights)],
            objects=[self.object(x, f"object[{i}]") for i, x in enumerate(objects)],
            render=render,
            source=self.source,
            base_dir=self.base_dir,
        )
        if "animation" in d:
            scene.animation = self.animation(d["animation"], scene)
        scene._checked = repr(scene)
        return scene

    def animation(self, d, scene: Scene) -> Animation:
        keys = [f.name for f in dataclasses.fields(Animation)]
        d = {**dataclasses.asdict(Animation()), **self.table(d, "animation", keys)}
        frames = self.integer(d["frames"], "animation.frames", 1, MAX_FRAMES)
        default = self.choice(d["interpolation"], "animation.interpolation", ANIMATION_INTERPOLATIONS)
        tracks = []
        shape = scene.to_dict()
        for i, t in enumerate(self.array_of_tables(d["track"], "animation.track")):
            where = f"animation.track[{i}]"
            t = self.table(t, where, [f.name for f in dataclasses.fields(Track)])
            if "key" not in t or not isinstance(t["key"], str):
                self.fail(f"{where}.key", "missing: the animated key's path, e.g. \"light[0].position\"")
            current = self.key_value(shape, t["key"], f"{where}.key")
            how = self.choice(t.get("interpolation", default), f"{where}.interpolation", ANIMATION_INTERPOLATIONS)
            raw = t.get("keys")
            if not isinstance(raw, list) or not raw:
                self.fail(f"{where}.keys", "must be a list of [frame, value] pairs, at least one")
            pairs, last = [], -1
            for j, pair in enumerate(raw):
                at = f"{where}.keys[{j}]"
                if not isinstance(pair, list) or len(pair) != 2:
                    self.fail(at, f"must be a [frame, value] pair, got {_fmt(pair)}")
                frame = self.integer(pair[0], f"{at}[0]", 0, frames - 1)
                if frame <= last:
                    self.fail(f"{at}[0]", f"frames must increase from key to key, got {frame} after {last}")
                last = frame
                pairs.append((frame, self.like(pair[1], current, f"{at}[1]")))
            tracks.append(Track(key=t["key"], keys=pairs, interpolation=how))
        return Animation(frames=frames, fps=self.number(d["fps"], "animation.fps", above=0.0, below=1000.0),
                         orbit=self.number(d["orbit"], "animation.orbit"), interpolation=default, track=tracks)

    def key_value(self, shape: dict, path: str, key: str):
        """The value at a scene file's key path ("light[0].position") in ``shape`` (Scene.to_dict())."""
        node = shape
        for part in path.split("."):
            name, _, index = part.partition("[")
            if not isinstance(node, dict) or name not in node:
                self.fail(key, f"{path!r}: the scene has no key {name!r} there")
            node = node[name]
            if index:
                if not index.endswith("]") or not index[:-1].isdigit():
                    self.fail(key, f"{path!r}: {part!r} is not name[index]")
                n = int(index[:-1])
                if not isinstance(node, list) or n >= len(node):
                    self.fail(key, f"{path!r}: the scene has no {name}[{n}]")
                node = node[n]
        if isinstance(node, (dict, list)) and not (isinstance(node, (list, tuple)) and len(node) == 3):
            self.fail(key, f"{path!r}: is a table, not a value")
        return node

    def like(self, v, current, key):
        """A keyframe's value, of the animated key's kind (three numbers, a number, text, true/false)."""
        if isinstance(current, bool):
            return self.boolean(v, key)
        if isinstance(current, str):
            if not isinstance(v, str):
                self.fail(key, f"must be text, got {_fmt(v)}")
            return v
        if isinstance(current, (tuple, list)):
            return self.vec3(v, key)
        if isinstance(current, int):
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(key, f"must be an integer, got {_fmt(v)}")
            return v
        return self.number(v, key)

    def image(self, d) -> Image:
        keys = [f.name for f in dataclasses.fields(Image)]
        d = {**dataclasses.asdict(Image()), **self.table(d, "image", keys)}
        return Image(
            width=self.integer(d["width"], "image.width", 1, MAX_IMAGE_SIZE),
            height=self.integer(d["height"], "image.height", 1, MAX_IMAGE_SIZE),
            background=self.vec3(d["background"], "image.background", minimum=0.0, photometric=True),
            srgb=self.boolean(d["srgb"], "image.srgb"),
        )

    def camera(self, d) -> Camera:
        # fov_y and height are both accepted whatever the type: the contract's
        # own defaults block lists both, and the unused one is ignored.
        keys = [f.name for f in dataclasses.fields(Camera)]
        given = self.table(d, "camera", keys)
        up_axis = self.choice(given.get("up_axis", "y"), "camera.up_axis", tuple(UP_AXES))
        # no eye: the camera frames the scene; `up` defaults to the up axis
        d = {**dataclasses.asdict(Camera()), "fit": "eye" not in given, "up": UP_AXES[up_axis],
             "eye": DEFAULT_EYES[up_axis], **given}
        kind = self.choice(d["type"], "camera.type", CAMERA_TYPES)
        perspective = kind == "perspective"
        near = self.number(d["near"], "camera.near", above=0.0 if perspective else None)
        far = self.number(d["far"], "camera.far")
        if not near < far:
            self.fail("camera.far", f"must be > camera.near ({near:g}), got {d['far']!r}")
        eye = self.vec3(d["eye"], "camera.eye")
        target = self.vec3(d["target"], "camera.target")
        up = self.vec3(d["up"], "camera.up", nonzero=True)
        if eye == target:
            self.fail("camera.target", f"must differ from camera.eye, got {list(target)!r}")
        forward = [t - e for t, e in zip(target, eye)]
        cross = [
            forward[1] * up[2] - forward[2] * up[1],
            forward[2] * up[0] - forward[0] * up[2],
            forward[0] * up[1] - forward[1] * up[0],
        ]
        if max(abs(c) for c in cross) <= 1e-12 * math.hypot(*forward) * math.hypot(*up):
            self.fail("camera.up", f"must not be parallel to the view direction (target - eye), got {list(up)!r}")
        return Camera(
            type=kind,
            eye=eye,
            target=target,
            up=up,
            fov_y=self.number(d["fov_y"], "camera.fov_y", above=0.0, below=180.0),
            height=self.number(d["height"], "camera.height", above=0.0),
            near=near,
            far=far,
            fit=self.boolean(d["fit"], "camera.fit"),
            up_axis=up_axis,
            from_file=self.boolean(d["from_file"], "camera.from_file"),
        )

    def light(self, d, key) -> Light:
        if not isinstance(d, dict):
            self.fail(key, f"must be a table, got {_fmt(d)}")
        if "type" not in d:
            self.fail(f"{key}.type", f"missing (one of: {', '.join(LIGHT_TYPES)})")
        kind = self.choice(d["type"], f"{key}.type", LIGHT_TYPES)
        for k in d:
            if k not in LIGHT_KEYS[kind]:
                self.fail(f"{key}.{k}", f"unknown key for a {kind} light (expected one of: {', '.join(LIGHT_KEYS[kind])})")
        base = Light(type=kind)
        if kind == "directional":
            return Light(
                type=kind,
                direction=self.vec3(d.get("direction", base.direction), f"{key}.direction", nonzero=True),
                intensity=self.vec3(d.get("intensity", base.intensity), f"{key}.intensity", minimum=0.0, photometric=True),
            )
        return Light(
            type=kind,
            position=self.vec3(d.get("position", base.position), f"{key}.position"),
            intensity=self.vec3(d.get("intensity", base.intensity), f"{key}.intensity", minimum=0.0, photometric=True),
            attenuation=self.vec3(d.get("attenuation", base.attenuation), f"{key}.attenuation", minimum=0.0, nonzero=True),
        )

    def material(self, d, key) -> Material:
        keys = [f.name for f in dataclasses.fields(Material)]
        d = {**dataclasses.asdict(Material()), **self.table(d, key, keys)}
        return Material(
            color=self.vec3(d["color"], f"{key}.color", minimum=0.0, photometric=True),
            specular_color=self.vec3(d["specular_color"], f"{key}.specular_color", minimum=0.0, photometric=True),
            ka=self.number(d["ka"], f"{key}.ka", minimum=0.0, photometric=True),
            kd=self.number(d["kd"], f"{key}.kd", minimum=0.0, photometric=True),
            ks=self.number(d["ks"], f"{key}.ks", minimum=0.0, photometric=True),
            shininess=self.number(d["shininess"], f"{key}.shininess", minimum=0.0),
        )

    def object(self, d, key) -> Object:
        if not isinstance(d, dict):
            self.fail(key, f"must be a table, got {_fmt(d)}")
        common = ("mesh", "primitive", "normals", "crease_angle", "flip", "file_color", "translate", "rotate", "scale",
                  "cull", "material", "name")
        has_mesh, has_prim = "mesh" in d, "primitive" in d
        if has_mesh and has_prim:
            self.fail(f"{key}.primitive", "an object has a mesh or a primitive, not both")
        if not (has_mesh or has_prim):
            # a misspelt key is the likely cause: name it, with the key it resembles
            every = set(common) | {p for spec in PRIMITIVES.values() for p in spec}
            for k in d:
                if k not in every:
                    near = difflib.get_close_matches(k, ["mesh", "primitive", *sorted(every)], n=1)
                    hint = f"; did you mean {near[0]!r}?" if near else ""
                    self.fail(f"{key}.{k}", f"unknown key{hint} (an object needs a mesh or a primitive)")
            self.fail(key, "needs a mesh (a file) or a primitive")

        params: dict = {}
        mesh = primitive = None
        if has_prim:
            primitive = self.choice(d["primitive"], f"{key}.primitive", tuple(PRIMITIVES))
            spec = PRIMITIVES[primitive]
            self.table(d, key, common + tuple(spec))
            for name, (kind, default, lo, hi) in spec.items():
                v = d.get(name, default)
                pkey = f"{key}.{name}"
                if kind == "int":
                    params[name] = self.integer(v, pkey, lo, hi)
                elif kind == "vec3":
                    params[name] = self.vec3(v, pkey, minimum=0.0)
                    if min(params[name]) <= 0:
                        self.fail(pkey, f"every component must be > 0, got {list(v)!r}")
                else:
                    params[name] = self.number(v, pkey, above=0.0)
        else:
            self.table(d, key, common)
            if not isinstance(d["mesh"], str) or not d["mesh"]:
                self.fail(f"{key}.mesh", f"must be a file name, got {_fmt(d['mesh'])}")
            mesh = os.path.join(self.base_dir, os.path.expanduser(d["mesh"]))
            ext = _mesh_extension(mesh)
            if ext not in MESH_FORMATS:
                self.fail(f"{key}.mesh", f"unsupported format {ext or '(none)'!r} (one of: {', '.join(MESH_FORMATS)})")
            if os.path.isdir(mesh):
                self.fail(f"{key}.mesh", f"is a directory, not a mesh file: {d['mesh']}")
            if not os.path.exists(mesh):
                self.fail(f"{key}.mesh", f"file not found: {d['mesh']}")
            if not os.path.isfile(mesh):
                self.fail(f"{key}.mesh", f"not a regular file (a device or pipe): {d['mesh']}")

        normals = self.choice(d.get("normals", "average"), f"{key}.normals", NORMAL_METHODS)
        if normals == "file" and primitive is not None:
            self.fail(f"{key}.normals", "'file' needs a mesh file; a primitive has no stored normals")
        crease = d.get("crease_angle")
        if crease is not None:
            crease = self.number(crease, f"{key}.crease_angle", above=0.0)
            if crease > 180.0:
                self.fail(f"{key}.crease_angle", f"degrees in (0, 180], got {crease!r}")
            if normals in ("file", "facet"):
                self.fail(f"{key}.crease_angle", f"splits computed normals; normals = {normals!r} computes none")
        scale = d.get("scale", 1.0)
        if isinstance(scale, (list, tuple)):
            scale = self.vec3(scale, f"{key}.scale")
            bad = [s for s in scale if s == 0]
        else:
            scale = self.number(scale, f"{key}.scale")
            bad = [scale] if scale == 0 else []
        if bad:
            self.fail(f"{key}.scale", f"must not be zero, got {d['scale']!r}")
        name = d.get("name")
        if name is not None and not isinstance(name, str):
            self.fail(f"{key}.name", f"must be a string, got {_fmt(name)}")
        return Object(
            mesh=mesh,
            primitive=primitive,
            params=params,
            normals=normals,
            translate=self.vec3(d.get("translate", (0.0, 0.0, 0.0)), f"{key}.translate"),
            rotate=self.vec3(d.get("rotate", (0.0, 0.0, 0.0)), f"{key}.rotate"),
            scale=scale,
            cull=self.choice(d.get("cull", "back"), f"{key}.cull", CULLS),
            crease_angle=crease,
            flip=self.boolean(d.get("flip", False), f"{key}.flip"),
            file_color=bool(d.get("file_color", mesh is not None and _mesh_extension(mesh) in ("glb", "gltf")
                                  and "color" not in (d.get("material") or {}))),
            material=self.material(d.get("material", {}), f"{key}.material"),
            name=name,
        )

    def render(self, d) -> RenderSettings:
        keys = [f.name for f in dataclasses.fields(RenderSettings)]
        d = {**dataclasses.asdict(RenderSettings()), **self.table(d, "render", keys)}
        return RenderSettings(
            mode=self.choice(d["mode"], "render.mode", MODES),
            interpolation=self.choice(d["interpolation"], "render.interpolation", INTERPOLATIONS),
            precision=self.choice(d["precision"], "render.precision", PRECISIONS),
            arithmetic=self.choice(d["arithmetic"], "render.arithmetic", ARITHMETICS),
            raster=self.choice(d["raster"], "render.raster", RASTERS),
            rasterizer=self.choice(d["rasterizer"], "render.rasterizer", RASTERIZERS),
            interpolants=self.choice(d["interpolants"], "render.interpolants", INTERPOLANTS),
            tolerance=self.tolerance(d["tolerance"], "render.tolerance"),
            backend=self.choice(d["backend"], "render.backend", BACKENDS),
            lighting=self.lighting(d["lighting"], "render.lighting"),
            headlight=self.boolean(d["headlight"], "render.headlight"),
            samples=self.integer(d["samples"], "render.samples", 1, MAX_SAMPLES),
            lighting_twin=None if d["lighting_twin"] is None else self.path(d["lighting_twin"], "render.lighting_twin"),
        )

    def lighting(self, value, key) -> str:
        """A lighting model's name, GLSL path (made absolute, relative to the scene) or module:name."""
        if not isinstance(value, str) or not value:
            self.fail(key, f"expected a model name, a .glsl file or module:name, got {value!r}")
        if value in models.registered() or (":" in value and "/" not in value):
            return value
        if value.endswith(".glsl"):
            return self.path(value, key)
        self.fail(key, f"{value!r} is not a registered lighting model ({', '.join(models.registered())}), "
                       f"a .glsl file or module:name")

    def path(self, value, key) -> str:
        """An existing file, absolute; a relative path is taken from the scene file's folder."""
        if not isinstance(value, str) or not value:
            self.fail(key, f"expected a file path, got {value!r}")
        path = Path(value)
        if not path.is_absolute() and self.base_dir is not None:
            path = Path(self.base_dir) / path
        if path.is_dir():
            self.fail(key, f"is a directory, not a file: {path}")
        if not path.is_file():
            self.fail(key, f"file not found: {path}" if not path.exists() else f"not a regular file: {path}")
        return str(path.resolve())


def _mesh_extension(path: str) -> str:
    """The lower-case format name trimesh would use ("obj", "ply", ...)."""
    return Path(path).suffix.lower().lstrip(".")

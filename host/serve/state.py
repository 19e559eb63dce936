"""What a page asks for: its settings checked, bounded and turned into a Scene.

A state is a flat mapping of short keys to values, the same in the page's
URL (query string), in a websocket message (JSON) and in an HTTP request::

    scene=lecture&size=256&mode=gouraud&light=directional&lu=0.3&lv=0.2&level=2&ks=0.5

Every key is optional; ``parse`` checks each one and raises ``InputError``
with one line naming the key (``size: must be in 32..1024, got 5000``).

The light: ``light`` is ``scene`` (the scene's own lights), ``directional``
or ``point``, or ``auto`` (the default: ``directional`` for the lecture
scene, ``scene`` for a scene file). ``directional`` and ``point`` replace
the scene's lights (and its headlight) by one light placed from a point
(``lu``, ``lv``) of the picture, both -1..1 across it (x right, y up): the
camera's ray through it meets the sphere around the objects (centred on
their bounding box, radius their farthest vertex) at a point n, and the
light lies along the view's mirror direction there, so the mirror highlight
of a sphere falls under the pointer. A ray that misses the sphere takes its
rim point nearest to the ray (grazing light). A directional light shines
along minus that direction; a point light sits ``ld`` radii from n along it.

``level`` re-tessellates every primitive (icosphere subdivisions = level,
uv_sphere 4 * 2^level rings, torus 8 * 2^level by 4 * 2^level sections,
cylinder 8 * 2^level sections); meshes read from files keep theirs.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from polyshade.errors import InputError
from polyshade.scene.format import Camera, Image, Light, Material, Object, RenderSettings, Scene
from polyshade.shading import models
from polyshade.shading.modes import BACKENDS, INTERPOLATIONS, MODE_NAMES, PRECISIONS, RASTERS

LECTURE = "lecture"  # the built-in scene: one icosphere, as in the lecture's figures
MIN_SIZE, MAX_SIZE = 32, 1024  # pixels, the picture's longer side
MAX_SAMPLES = 4  # supersampling per axis
MAX_SAMPLED = 2048  # size x samples: the largest image drawn
MAX_LEVEL = {"icosphere": 7, "uv_sphere": 6, "torus": 6, "cylinder": 8}
LIGHTS = ("auto", "scene", "directional", "point")
AGAINST = ("auto", "truth", "reference")
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*\.toml$")


@dataclass(frozen=True)
class State:
    scene: str = LECTURE
    size: int = 256
    mode: str = "gouraud"  # the mode whose error map is shown
    model: str | None = None  # lighting model (a registered name); None: the scene's own
    precision: str = "fp32"
    interp: str = "perspective"
    raster: str = "barycentric"
    backend: str = "compute"
    samples: int = 1
    light: str = "auto"  # the lecture: directional from (lu, lv); a scene file: its own lights
    lu: float = 0.3
    lv: float = 0.3
    ld: float = 3.0  # point light: distance from the surface point, in radii of the objects' sphere
    level: int | None = None  # tessellation of primitives; None: the scene's own
    ka: float | None = None  # material overrides for every object; None: the scene's own
    kd: float | None = None
    ks: float | None = None
    shin: float | None = None
    against: str = "auto"  # auto: the truth where the scene has an analytic surface, else the reference
    srgb: bool = True  # the 8-bit images sRGB-encoded, as a screen shows them
    edges: bool = False  # the page draws the triangles' edges over the pictures (the page's own business)

    def to_dict(self) -> dict:
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


FIELDS = {f.name: f for f in dataclasses.fields(State)}
_FLOATS = {"lu": (-1.5, 1.5), "lv": (-1.5, 1.5), "ld": (0.05, 100.0), "ka": (0.0, 10.0), "kd": (0.0, 10.0),
           "ks": (0.0, 10.0), "shin": (0.0, 1e4)}
_CHOICES = {"mode": MODE_NAMES, "precision": PRECISIONS, "interp": INTERPOLATIONS, "raster": RASTERS,
            "backend": BACKENDS, "light": LIGHTS, "against": AGAINST}


def _number(key, v) -> float:
    if isinstance(v, bool):
        raise InputError(f"{key}: must be a number, got {v!r}")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{key}: must be a number, got {str(v)[:40]!r}") from None
    lo, hi = _FLOATS[key]
    if not math.isfinite(x) or not lo <= x <= hi:
        raise InputError(f"{key}: must be in {lo:g}..{hi:g}, got {str(v)[:40]}")
    return x


def _integer(key, v, lo, hi) -> int:
    if isinstance(v, bool) or (isinstance(v, float) and not v.is_integer()):
        raise InputError(f"{key}: must be an integer, got {v!r}")
    try:
        n = int(v)
    except (TypeError, ValueError):
        raise InputError(f"{key}: must be an integer, got {str(v)[:40]!r}") from None
    if not lo <= n <= hi:
        raise InputError(f"{key}: must be in {lo}..{hi}, got {n}")
    return n


def _boolean(key, v) -> bool:
    if isinstance(v, bool):
        return v
    if str(v).lower() in ("1", "true", "on", "yes"):
        return True
    if str(v).lower() in ("0", "false", "off", "no", ""):
        return False
    raise InputError(f"{key}: must be 0 or 1, got {str(v)[:40]!r}")


def parse(values: dict) -> State:
    """A State from a page's settings (strings from a query string, or JSON values); InputError names a bad key."""
    if not isinstance(values, dict):
        raise InputError("state: must be an object of settings")
    out = {}
    for key, v in values.items():
        if key not in FIELDS:
            raise InputError(f"{str(key)[:40]}: unknown setting (one of {', '.join(FIELDS)})")
        if v is None or (isinstance(v, str) and v == "" and key in ("level", "ka", "kd", "ks", "shin", "model")):
            continue  # the scene's own
        if key in _FLOATS:
            out[key] = _number(key, v)
        elif key in _CHOICES:
            if v not in _CHOICES[key]:
                raise InputError(f"{key}: must be one of {', '.join(_CHOICES[key])}, got {str(v)[:40]!r}")
            out[key] = v
        elif key == "size":
            out[key] = _integer(key, v, MIN_SIZE, MAX_SIZE)
        elif key == "samples":
            out[key] = _integer(key, v, 1, MAX_SAMPLES)
        elif key == "level":
            out[key] = _integer(key, v, 0, max(MAX_LEVEL.values()))
        elif key in ("srgb", "edges"):
            out[key] = _boolean(key, v)
        elif key == "model":
            if not isinstance(v, str) or v not in models.registered():
                raise InputError(f"model: not a registered lighting model ({', '.join(models.registered())}), "
                                 f"got {str(v)[:40]!r}")
            out[key] = v
        elif key == "scene":
            if not isinstance(v, str) or not (v == LECTURE or _NAME.match(v)):
                raise InputError(f"scene: must be {LECTURE!r} or the name of a .toml file of the scene folder, "
                                 f"got {str(v)[:60]!r}")
            out[key] = v
    s = State(**out)
    if s.size * s.samples > MAX_SAMPLED:
        raise InputError(f"samples: size x samples must be at most {MAX_SAMPLED}, got {s.size} x {s.samples}")
    return s


# ---------------------------------------------------------------------------
# scenes
# ---------------------------------------------------------------------------


def lecture_scene() -> Scene:
    """The lecture's figure: a unit icosphere facing the camera from 3.2 away, a plastic material."""
    return Scene(
        image=Image(width=256, height=256, background=(0.03, 0.03, 0.05)),
        camera=Camera(eye=(0.0, 0.0, 3.2), fov_y=45.0),
        lights=[Light(type="directional", direction=(-1.0, -1.0, -1.0))],
        objects=[Object(primitive="icosphere", params={"subdivisions": 2, "radius": 1.0},
                        material=Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=32.0))],
        render=RenderSettings(mode="phong"),
        source="lecture scene",
    )


def tessellate(obj: Object, level: int) -> Object:
    """``obj`` with its primitive re-tessellated at ``level`` (module docstring); a mesh file is kept."""
    p = dict(obj.params)
    top = MAX_LEVEL.get(obj.primitive)
    if top is None:
        return obj
    level = min(level, top)
    if obj.primitive == "icosphere":
        p["subdivisions"] = level
    elif obj.primitive == "uv_sphere":
        p["rings"], p["segments"] = 4 << level, 8 << level
    elif obj.primitive == "torus":
        p["major_sections"], p["minor_sections"] = 8 << level, 4 << level
    elif obj.primitive == "cylinder":
        p["sections"] = 8 << level
    return dataclasses.replace(obj, params=p)


class SceneFolder:
    """The scene files a server may read: the ``*.toml`` files directly in one folder, and the lecture scene."""

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder).resolve()
        if not self.folder.is_dir():
            raise InputError(f"{folder}: not a folder")
        self._scenes: dict = {}

    def names(self) -> list[str]:
        return [LECTURE] + sorted(p.name for p in self.folder.glob("*.toml")
                                  if p.is_file() and _NAME.match(p.name) and p.resolve().parent == self.folder)

    def load(self, name: str) -> Scene:
        if name == LECTURE:
            return lecture_scene()
        path = (self.folder / name).resolve()
        if not _NAME.match(name) or path.parent != self.folder or not path.is_file():
            raise InputError(f"scene: no scene file {name!r} in the scene folder")
        stamp = path.stat().st_mtime_ns
        hit = self._scenes.get(name)
        if hit is None or hit[0] != stamp:
            hit = (stamp, Scene.load(path))
            self._scenes[name] = hit
        scene = hit[1]
        # messages name the file, never the folder it lies in
        return dataclasses.replace(scene, source=name)


def geometry(prep) -> tuple[np.ndarray, float]:
    """(centre, radius) of the sphere the light is placed on: the objects' bounding box centre, farthest vertex."""
    P = np.asarray(prep.positions, np.float64)
    if len(P) == 0:
        return np.zeros(3), 1.0
    c = 0.5 * (P.min(axis=0) + P.max(axis=0))
    r = float(np.sqrt(((P - c) ** 2).sum(axis=1).max()))
    return c, (r if r > 0 else 1.0)


def _unproject(prep, x: float, y: float, z: float) -> np.ndarray:
    """The world point at normalized device coordinates (x, y, z) of ``prep``'s camera (z -1 near, 1 far)."""
    M = np.asarray(prep.projection, np.float64) @ np.asarray(prep.view, np.float64)
    q = np.linalg.solve(M, np.array([x, y, z, 1.0]))
    return q[:3] / q[3]


def picture_point(prep, p) -> tuple[float, float]:
    """(lu, lv) of the world point ``p``: where the camera of ``prep`` shows it, -1..1 across the picture."""
    q = np.asarray(prep.projection, np.float64) @ np.asarray(prep.view, np.float64) @ np.append(p, 1.0)
    return float(q[0] / q[3]), float(q[1] / q[3])


def place_light(state: State, prep, centre: np.ndarray, radius: float) -> Light:
    """The light of ``state`` (directional or point), placed from (lu, lv) as the module docstring says.

    The ray of the camera through (lu, lv) meets the sphere (centre, radius) at p, its normal there n; a
    ray that misses it takes the sphere's rim point nearest to it (n across the ray: grazing).
    """
    A = _unproject(prep, state.lu, state.lv, -1.0)
    d = _unproject(prep, state.lu, state.lv, 1.0) - A
    d /= np.linalg.norm(d)
    oc = A - centre
    b = float(oc @ d)
    disc = b * b - (float(oc @ oc) - radius * radius)
    if disc >= 0.0:
        n = (A + (-b - math.sqrt(disc)) * d - centre) / radius
    else:
        n = oc - b * d  # from the centre to the ray's nearest point
    n /= np.linalg.norm(n)
    p = centre + radius * n
    if prep.orthographic:
        V = np.asarray(prep.view_vector, np.float64)
    else:
        V = np.asarray(prep.eye, np.float64) - p
        V /= np.linalg.norm(V)
    L = 2.0 * float(n @ V) * n - V
    L /= np.linalg.norm(L)
    if state.light == "directional":
        return Light(type="directional", direction=tuple(float(x) for x in -L))
    pos = p + state.ld * radius * L
    return Light(type="point", position=tuple(float(x) for x in pos))


def build(state: State, folder: SceneFolder, prepare_geometry) -> Scene:
    """The Scene ``state`` asks for (checked); ``prepare_geometry(scene)`` gives (prep, centre, radius) of a scene."""
    scene = folder.load(state.scene)
    objects = []
    for obj in scene.objects:
        if state.level is not None:
            obj = tessellate(obj, state.level)
        mat = obj.material
        changes = {k: v for k, v in (("ka", state.ka), ("kd", state.kd), ("ks", state.ks),
                                     ("shininess", state.shin)) if v is not None}
        if changes:
            obj = dataclasses.replace(obj, material=dataclasses.replace(mat, **changes))
        objects.append(obj)
    W, H = scene.image.width, scene.image.height
    scale = state.size / max(W, H)
    w, h = max(1, round(W * scale)), max(1, round(H * scale))
    scene = dataclasses.replace(scene, objects=objects)
    scene = scene.replace(width=w, height=h, srgb=state.srgb, precision=state.precision,
                          interpolation=state.interp, raster=state.raster, backend=state.backend,
                          lighting=state.model, samples=state.samples, mode="phong")  # None: the scene's own
    light = state.light
    if light == "auto":
        light = "directional" if state.scene == LECTURE else "scene"
    if light != "scene":
        prep, centre, radius = prepare_geometry(scene)
        # the placed light replaces the scene's lights, a headlight prepare would add too
        scene = dataclasses.replace(scene, lights=[place_light(dataclasses.replace(state, light=light), prep,
                                                                centre, radius)],
                                    render=dataclasses.replace(scene.render, headlight=False))
    return scene.validate()


# ---------------------------------------------------------------------------
# the lecture's points, as states
# ---------------------------------------------------------------------------


def _icosahedron_points() -> tuple[np.ndarray, np.ndarray]:
    """(vertex, face centre) of the level-0 icosphere facing the lecture camera, off its axis."""
    from polyshade.scene.meshes import primitive_mesh

    v, f, _ = primitive_mesh("icosphere", {"subdivisions": 0})
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    c = v[f].mean(axis=1)
    c /= np.linalg.norm(c, axis=1, keepdims=True)

    def pick(points):
        score = points[:, 2]  # towards the camera at +z
        ok = (score > 0.5) & (score < 0.97)
        return points[np.nonzero(ok)[0][np.argmax(score[ok])]]

    return pick(v), pick(c)


def presets() -> list[dict]:
    """The lecture's points as named states: each reproduces one figure."""
    from polyshade.scene.prepare import prepare

    prep = prepare(lecture_scene())
    vertex, centre = _icosahedron_points()
    # a vertex and a face centre of level 0 stay a vertex and a face centre at every subdivision; the
    # pointer goes where the camera sees them on the unit sphere
    at = {name: tuple(round(x, 6) for x in picture_point(prep, n)) for name, n in
          (("vertex", vertex), ("centre", centre))}
    # grazing: the normal 40 degrees off the view, so the mirror direction is 80 degrees off it
    a = math.radians(40.0)
    eye = np.asarray(prep.eye)
    n = np.array([math.sin(a), 0.0, math.cos(a)])
    for _ in range(50):  # the angle to the eye's direction from the point itself, not from the centre
        V = (eye - n) / np.linalg.norm(eye - n)
        err = math.acos(float(np.clip(n @ V, -1, 1))) - a
        t = math.atan2(n[0], n[2]) - err
        n = np.array([math.sin(t), 0.0, math.cos(t)])
    at["grazing"] = tuple(round(x, 6) for x in picture_point(prep, n))
    base = {"scene": LECTURE, "light": "directional", "ka": 0.1, "kd": 0.7, "ks": 0.5, "shin": 32.0, "samples": 1,
            "model": "phong", "precision": "fp32", "interp": "perspective", "raster": "barycentric",
            "backend": "compute", "against": "auto", "edges": False}
    return [
        {"name": "highlight between vertices", "why": "Gouraud loses the highlight: no vertex sees it",
         "state": {**base, "mode": "gouraud", "level": 2, "lu": at["centre"][0], "lv": at["centre"][1]}},
        {"name": "highlight on a vertex", "why": "Gouraud smears the vertex's highlight over its triangles",
         "state": {**base, "mode": "gouraud", "level": 2, "lu": at["vertex"][0], "lv": at["vertex"][1]}},
        {"name": "grazing light", "why": "the light 80 degrees off the view: the terminator across the sphere",
         "state": {**base, "mode": "flat", "level": 2, "lu": at["grazing"][0], "lv": at["grazing"][1]}},
        {"name": "Mach bands on a coarse sphere", "why": "diffuse only: Gouraud's slope jumps at every edge",
         "state": {**base, "mode": "gouraud", "level": 1, "ks": 0.0, "lu": 0.25, "lv": 0.2, "edges": True}},
        {"name": "polygonal silhouettes", "why": "Phong shades per pixel, yet the outline stays a polygon",
         "state": {**base, "mode": "phong", "level": 0, "lu": 0.2, "lv": 0.2, "edges": True}},
    ]

"""The catalogue of extreme cases, shared by ``polyshade stability`` and the tests.

Each ``Case`` builds a ``Prepared`` scene at a given image size (world
space, float64, see ``polyshade.scene.prepared``) and states, per precision, the
bound on the linear-colour error against the float64 reference
(``polyshade.science.reference``) on every pixel whose visible triangle agrees with
the reference's. Coverage (the visible triangle id per pixel) must agree on
every pixel in every precision: both renderers use the same exact integer
edge tests (docs/rasterization.md).

``measure(renderer, case, mode, precision)`` renders one case and returns a
``Result``: max and 99.9th-percentile error, NaN/Inf count, coverage
mismatches, time, and whether the bound held. The bounds are measured
worst cases rounded up (docs/stability.md lists the measurements); where a
case is beyond what a precision can represent (fp16 coordinates beyond
65504, a 1e-20 object in fp16) the bound says so and the note explains.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from polyshade.science import reference
from polyshade.shading.modes import MODE_NAMES, PRECISIONS
from polyshade.scene.camera import orthographic, perspective, view_matrix
from polyshade.scene.normals import unit_rows, vertex_normals
from polyshade.scene.prepared import Prepared

MODES = MODE_NAMES
EPS = 2.0**-12  # the "epsilon" of grazing angles: a normal number in fp16 too

# Colour error bounds (linear RGB, absolute) on ordinary scenes, per precision.
# fp64: the output image is rgba32f, so ~1 float32 ulp of a value <= 1.
# fp32: float32 lighting (~1e-6 measured) with headroom for pow() near 1.
# fp16: 11-bit significands; pow(x, n) amplifies the error of x by n.
BOUNDS = {"fp64": 1e-6, "fp32": 1e-4, "fp16": 0.08}


@dataclass(frozen=True)
class Case:
    """One extreme case: ``make(size)`` gives the Prepared scene to render."""

    name: str
    group: str
    make: Callable[[int], Prepared]
    note: str
    modes: tuple = MODES
    precisions: tuple = PRECISIONS
    bounds: dict = field(default_factory=dict)  # precision -> bound, overriding BOUNDS

    def bound(self, precision: str) -> float:
        return self.bounds.get(precision, BOUNDS[precision])


@dataclass
class Result:
    case: str
    mode: str
    precision: str
    max_error: float
    p999_error: float
    nonfinite: int
    coverage_mismatches: int
    ms: float
    bound: float
    error: str = ""  # an exception's one-line message; empty when it rendered
    rms_error: float = float("nan")  # over the pixels whose visible triangle is the reference's

    @property
    def ok(self) -> bool:
        return (not self.error and self.nonfinite == 0 and self.coverage_mismatches == 0
                and self.max_error <= self.bound)


# ---------------------------------------------------------------------------
# building scenes
# ---------------------------------------------------------------------------


def build(vertices, faces, *, size=(32, 32), eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
          ortho_height=None, fov_y=45.0, near=0.1, far=100.0, normals=None, face_object=None,
          materials=None, directional=(((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0)),), points=(), ambient=(1.0, 1.0, 1.0),
          two_sided=False, background=(0.0, 0.0, 0.0)) -> Prepared:
    """A Prepared scene straight from world-space arrays (no file, no transform).

    vertices (V, 3) world; faces (F, 3) int; normals (V, 3) unit or zero rows
    (default: docs/scene-format.md "average" normals); face_object (F,) object of each
    face (default all 0; vertices take the object of a face using them);
    materials: list of dicts with color, specular_color, ka, kd, ks,
    shininess; directional: ((direction the light travels, intensity), ...);
    points: ((position, intensity, attenuation), ...). ortho_height set =
    orthographic camera with that vertical extent.
    """
    v = np.asarray(vertices, np.float64).reshape(-1, 3)
    f = np.asarray(faces, np.int64).reshape(-1, 3)
    W, H = size
    fo = np.zeros(len(f), np.int32) if face_object is None else np.asarray(face_object, np.int32)
    vo = np.zeros(len(v), np.int32)
    vo[f.reshape(-1)] = np.repeat(fo, 3)
    mats = materials or [{}]
    m = [dict(dict(color=(0.8, 0.3, 0.2), specular_color=(1.0, 1.0, 1.0), ka=0.1, kd=0.7, ks=0.5, shininess=32.0), **x)
         for x in mats]
    if normals is None:
        with np.errstate(all="ignore"):
            normals = vertex_normals(v, f, "average") if len(f) else np.zeros_like(v)
    eye = np.asarray(eye, np.float64)
    aspect = W / H
    proj = orthographic(ortho_height, aspect, near, far) if ortho_height else perspective(fov_y, aspect, near, far)
    d = np.array([x[0] for x in directional], np.float64).reshape(-1, 3)
    return Prepared(
        width=W, height=H, background=np.asarray(background, np.float64), srgb=False,
        mode="phong", interpolation="perspective", precision="fp32",
        orthographic=bool(ortho_height), eye=eye, view=view_matrix(eye, target, up),
        projection=proj, view_vector=unit_rows((eye - np.asarray(target, np.float64))[None])[0],
        positions=v, normals=np.asarray(normals, np.float64).reshape(-1, 3), faces=f,
        face_ids=np.arange(len(f), dtype=np.int64), face_object=fo, vertex_object=vo, total_faces=len(f),
        color=np.array([x["color"] for x in m], np.float64).reshape(-1, 3),
        specular_color=np.array([x["specular_color"] for x in m], np.float64).reshape(-1, 3),
        ka=np.array([x["ka"] for x in m], np.float64), kd=np.array([x["kd"] for x in m], np.float64),
        ks=np.array([x["ks"] for x in m], np.float64), shininess=np.array([x["shininess"] for x in m], np.float64),
        two_sided=np.full(len(m), bool(two_sided)),
        ambient=np.asarray(ambient, np.float64),
        dir_to_light=unit_rows(-d) if len(d) else np.zeros((0, 3)),
        dir_intensity=np.array([x[1] for x in directional], np.float64).reshape(-1, 3),
        point_position=np.array([x[0] for x in points], np.float64).reshape(-1, 3),
        point_intensity=np.array([x[1] for x in points], np.float64).reshape(-1, 3),
        point_attenuation=np.array([x[2] for x in points], np.float64).reshape(-1, 3),
        object_names=[f"object{i}" for i in range(len(m))],
    )


def icosphere(subdivisions=2, radius=1.0, center=(0.0, 0.0, 0.0)):
    """(vertices, faces) of trimesh's icosphere, scaled and moved (float64)."""
    import trimesh

    s = trimesh.creation.icosphere(subdivisions=subdivisions, radius=1.0)
    return np.asarray(s.vertices) * radius + np.asarray(center, np.float64), np.asarray(s.faces, np.int64)


def pixel_camera(n, z=10.0):
    """Orthographic camera over an n x n image: world x, y = pixels, y up."""
    return dict(size=(n, n), eye=(n / 2, n / 2, z), target=(n / 2, n / 2, 0.0), ortho_height=float(n),
                near=1.0, far=2 * z)


def _px(tris_xy, n, z=0.0):
    """Screen-pixel triangles (x right, y down) -> world vertices and faces under pixel_camera(n)."""
    t = np.asarray(tris_xy, np.float64).reshape(-1, 3, 2)
    v = np.stack([t[..., 0], n - t[..., 1], np.full(t.shape[:2], z)], axis=-1).reshape(-1, 3)
    return v, np.arange(len(v)).reshape(-1, 3)


def sphere_scene(n, scale=1.0, offset=(0.0, 0.0, 0.0), **kw):
    """An icosphere of radius ``scale`` at ``offset``, seen from 3 scale away, two lights."""
    o = np.asarray(offset, np.float64)
    v, f = icosphere(2, scale, o)
    args = dict(size=(n, n), eye=o + (0.3 * scale, 0.4 * scale, 3.0 * scale), target=o, near=0.1 * scale,
                far=100.0 * scale, points=((o + (2 * scale, 2 * scale, 2 * scale), (0.8, 0.8, 0.8), (1.0, 0.0, 0.0)),))
    args.update(kw)
    return build(v, f, **args)


def ring_of_lights_scene(n_lights, size=24):
    """``sphere_scene(size)`` lit by ``n_lights`` dim point lights (0.6 / n of white each, no
    attenuation) on a ring around it: a scene with as many light rows as one likes (3 a light),
    for the fallback from uniform to storage buffers where the rows pass the device's range."""
    k = np.arange(n_lights)
    ring = np.stack([3.0 * np.cos(2 * np.pi * k / n_lights), 1.5 * np.sin(7 * np.pi * k / n_lights),
                     3.0 * np.sin(2 * np.pi * k / n_lights)], axis=1)
    points = tuple((tuple(p), (0.6 / n_lights,) * 3, (1.0, 0.0, 0.0)) for p in ring)
    return sphere_scene(size, points=points)


# ---------------------------------------------------------------------------
# the cases
# ---------------------------------------------------------------------------


def _zero_area(n):
    # a repeated vertex, three collinear points (on screen and in space), and
    # one ordinary triangle so that the image is not empty
    v, f = _px([[(2, 2), (2, 2), (20, 5)],            # repeated vertex
                [(3, 25), (10, 20), (17, 15)],         # collinear
                [(4, 4), (10, 22), (22, 6)]], n)
    return build(v, f, normals=np.tile([0.0, 0.0, 1.0], (len(v), 1)), **pixel_camera(n))


def _needles(n):
    # long triangles from 1/1000 px to 1/2 px wide, and slivers with one tiny angle
    rng = np.random.default_rng(3)
    tris = []
    for k in range(12):
        y = 1.3 + 2.5 * k
        w = 10.0 ** -(3 - k / 4)
        tris.append([(0.5, y), (n - 0.7, y + 0.37), (0.5, y + w)])
    for _ in range(12):
        a = rng.uniform(0, n, 2)
        b = rng.uniform(0, n, 2)
        c = a + (b - a) * rng.uniform(0.2, 0.8) + rng.normal(0, 0.05, 2)
        tris.append([tuple(a), tuple(b), tuple(c)])
    v, f = _px(tris, n)
    return build(v, f, normals=np.tile([0.0, 0.0, 1.0], (len(v), 1)), two_sided=True, **pixel_camera(n))


def _subpixel(n):
    rng = np.random.default_rng(5)
    c = rng.uniform(1, n - 1, (300, 1, 2))
    tris = c + rng.uniform(-0.6, 0.6, (300, 3, 2))
    z = rng.uniform(-1, 1, (300, 1)).repeat(3, axis=1).reshape(-1)
    v, f = _px(tris, n)
    v[:, 2] = z
    return build(v, f, normals=np.tile([0.0, 0.0, 1.0], (len(v), 1)), two_sided=True, **pixel_camera(n))


def _huge(scale):
    def make(n):
        # one triangle ~1000x wider than the view, seen from scale/1000 away;
        # a point light half-way between eye and plane
        X = scale
        v = [(-X, -X, 0.0), (X, -X, 0.0), (0.0, X, 0.0)]
        d = X / 1000.0
        return build(v, [(0, 1, 2)], size=(n, n), eye=(0.1 * d, 0.2 * d, d), target=(0.1 * d, 0.2 * d, 0.0),
                     near=d / 100, far=d * 10,
                     points=(((0.3 * d, 0.0, 0.5 * d), (0.7, 0.7, 0.7), (1.0, 0.0, 0.0)),))
    return make


def _huge_offset(offset):
    return lambda n: sphere_scene(n, 1.0, (offset, -offset / 3, offset / 7))


def _near_crossing(n):
    # a floor from behind the eye to far ahead: clipped at the near plane
    v = [(-50, -1, 50), (50, -1, 50), (50, -1, -50), (-50, -1, -50)]
    return build(v, [(0, 1, 2), (0, 2, 3)], size=(n, n), eye=(0, 0, 0), target=(0, -0.3, -1), near=0.05,
                 far=200.0, points=(((0.0, 0.0, -2.0), (1, 1, 1), (1.0, 0.1, 0.05)),))


def _behind_eye(n):
    # one triangle wholly behind the eye (would wrap around without clipping),
    # one in front
    v = [(-1, -1, 2), (1, -1, 2), (0, 1, 2), (-1, -1, -2), (1, -1, -2), (0, 1, -2)]
    return build(v, [(0, 1, 2), (3, 4, 5)], size=(n, n), eye=(0, 0, 0), target=(0, 0, -1), two_sided=True)


def _w_near_zero(n):
    # a vertex 1e-12 in front of the eye plane (w ~ 1e-12): clipped by the near plane
    v = [(0.0, 0.0, -1e-12), (1, -1, -3), (-1, -1, -3), (0.2, 1, -2)]
    return build(v, [(0, 1, 3), (0, 3, 2)], size=(n, n), eye=(0, 0, 0), target=(0, 0, -1), two_sided=True)


def _inside(two_sided):
    def make(n):
        v, f = icosphere(2, 1.0)
        return build(v, f, size=(n, n), eye=(0.1, 0.2, 0.0), target=(0.0, 0.0, -1.0), near=0.01,
                     two_sided=two_sided, points=(((0.0, 0.3, 0.0), (1, 1, 1), (1.0, 0.0, 0.0)),))
    return make


def _depth_ratio(n):
    # near/far = 1e-6, two parallel quads 1e-3 apart (relative) at distance 1;
    # the nearer one second in file order, so a tie would show the farther
    q = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    v = [(x, y, -1.001) for x, y in q] + [(x * 0.5, y * 0.5, -1.0) for x, y in q]
    return build(v, [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)], size=(n, n), eye=(0, 0, 0), target=(0, 0, -1),
                 near=1e-3, far=1e3, face_object=[0, 0, 1, 1], materials=[{}, {"color": (0.2, 0.7, 0.3)}])


def _coincident(n):
    # the same quad twice, two objects: the lower index wins every pixel
    q = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    return build(q + q, [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)], size=(n, n), face_object=[0, 0, 1, 1],
                 materials=[{}, {"color": (0.2, 0.7, 0.3)}])


def grazing_geometry(ndl: float, rdv: float):
    """(N, L) for an orthographic view V = +z with N.L = ndl and R.V = rdv, N.V > 0; None if no visible N exists.

    R.V = 2 (N.L)(N.V) - L.V. N = (sin p, 0, cos p) and L is solved in the
    basis N, V, N x V; the first N.V (from 1 down) that admits a unit L is used.
    """
    V = np.array([0.0, 0.0, 1.0])
    for c in np.linspace(1.0, 0.05, 96):
        N = np.array([np.sqrt(max(0.0, 1 - c * c)), 0.0, c])
        e = 2 * ndl * c - rdv  # L.V
        if c > 1 - 1e-12:
            if abs(e - ndl) > 1e-12:
                continue
            L = np.array([np.sqrt(max(0.0, 1 - ndl * ndl)), 0.0, ndl])
            return N, L
        a = (ndl - e * c) / (1 - c * c)
        b = (e - ndl * c) / (1 - c * c)
        g2 = 1 - (a * a + b * b + 2 * a * b * c)
        if g2 < 0:
            continue
        L = a * N + b * V + np.sqrt(g2) * np.cross(N, V) / np.linalg.norm(np.cross(N, V))
        return N, L
    return None


SHININESS = (0.0, 1e-6, 1.0, 128.0, 1e4, 1e6)
# the squares' material: the specular jump at a discontinuity is ks * Cs * I = 0.8
_KS = 0.8


def _grazing_bounds(ndl, rdv):
    """The model is discontinuous at N.L = 0 (the [N.L > 0] gate) and, for
    n -> 0, at R.V = 0 (0^n = 0, eps^n ~ 1): there any rounding may land on
    either side, so the bound is the jump, ks Cs I. fp16 rounds N.L = +-eps
    and R.V = +-eps (2.4e-4, about half an fp16 ulp of 1) to either side too."""
    if ndl == 0.0 or rdv == 0.0:
        return {p: _KS + BOUNDS[p] for p in PRECISIONS}
    if EPS in (abs(ndl), abs(rdv)):
        return {"fp16": _KS + BOUNDS["fp16"]}
    return {}
GRAZING = (-1.0, -EPS, 0.0, EPS, 1.0)


def _shininess(ndl, rdv):
    def make(n):
        # one flat-faced square per shininess, side by side, orthographic
        N, L = grazing_geometry(ndl, rdv)
        t = np.cross(N, [0.0, 1.0, 0.0])
        t /= np.linalg.norm(t)
        b = np.cross(N, t)
        verts, faces = [], []
        k = len(SHININESS)
        for i in range(k):
            c = np.array([(i + 0.5) / k * 2 - 1, 0.0, 0.0])
            s = 0.9 / k / max(abs(t[0]), 1e-3)
            corners = [c + s * (-t - b), c + s * (t - b), c + s * (t + b), c + s * (-t + b)]
            base = len(verts)
            verts += corners
            faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        mats = [{"shininess": s, "ks": _KS, "kd": 0.5, "specular_color": (1.0, 0.5, 0.0)} for s in SHININESS]
        return build(verts, faces, size=(n * 2, n // 2), eye=(0, 0, 5), ortho_height=0.5, near=1, far=10,
                     normals=np.tile(N, (len(verts), 1)), face_object=np.repeat(np.arange(k), 2), materials=mats,
                     directional=((tuple(-L), (1.0, 1.0, 1.0)),))
    return make


def _cancelling(n):
    # two vertex normals opposite: the interpolated normal passes through 0
    v = [(-1, -1, 0), (1, -1, 0), (0, 1, 0)]
    nrm = [(0.6, 0, 0.8), (-0.6, 0, -0.8), (0, 0, 1)]
    return build(v, [(0, 1, 2)], size=(n, n), normals=nrm, ortho_height=2.4, directional=(((0.3, -0.2, -1.0), (1, 1, 1)),))


def _degenerate_vertex(n):
    # vertex 3 belongs only to a zero-area facet: it has no normal (ambient only)
    v = [(-1, -1, 0), (1, -1, 0), (0, 1, 0), (0.5, 0.5, 0)]
    nrm = [(0, 0, 1), (0, 0, 1), (0, 0, 1), (0, 0, 0)]
    return build(v, [(0, 1, 2), (3, 3, 1), (1, 3, 2)], size=(n, n), normals=nrm)


def _light_on_surface(n):
    # a point light exactly at a vertex (distance 0 there), c = 0: 1/d^2
    v, f = icosphere(1, 1.0)
    return build(v, f, size=(n, n), points=((tuple(v[0]), (1, 1, 1), (0.0, 0.0, 1.0)),),
                 materials=[{"color": (1.0, 0.0, 0.5)}], directional=())


def _light_inside(n):
    v, f = icosphere(2, 1.0)
    return build(v, f, size=(n, n), points=(((0.1, 0.0, 0.2), (1, 1, 1), (1.0, 0.0, 0.0)),))


def _intensity(value):
    def make(n):
        return sphere_scene(n, directional=(((-1, -1, -1), (value,) * 3),),
                            points=(((2, 2, 2), (value, 0.0, value), (1.0, 0.0, 0.0)),),
                            materials=[{"color": (1.0, 0.0, 0.3)}])
    return make


def _attenuation_overflow(n):
    # c = l = 0 and a tiny q: 1/(q d^2) overflows every precision
    # (ks = 0: a highlight of 1e-60 times 1e300 is beyond what fp32 can carry)
    return sphere_scene(n, points=(((1.5, 1.5, 1.5), (1.0, 1.0, 1.0), (0.0, 0.0, 1e-300)),),
                        materials=[{"color": (1.0, 0.0, 0.5), "ks": 0.0}])


def _far_light(n):
    # fp16: the light is 300 away, d^2 = 9e4 > 65504; q d^2 = 0.9
    return sphere_scene(n, points=(((0.0, 300.0, 0.0), (2.0, 2.0, 2.0), (0.1, 0.0, 1e-5)),), directional=())


def _fp16_far(n):
    # eye-relative coordinates beyond 65504 (the sphere is 1e5 from the eye)
    v, f = icosphere(2, 2e4)
    return build(v, f, size=(n, n), eye=(0.0, 0.0, 1e5), fov_y=30.0, near=1e3, far=1e6,
                 points=(((3e4, 3e4, 6e4), (1, 1, 1), (1.0, 0.0, 0.0)),))


def _high_shininess(n):
    return sphere_scene(n, materials=[{"shininess": 5000.0, "ks": 1.0}])


CASES: list[Case] = [
    Case("zero_area", "coverage", _zero_area, "repeated vertex and collinear triangles draw nothing"),
    Case("needles_slivers", "coverage", _needles, "1/1000 to 1/2 px wide triangles and slivers"),
    Case("subpixel", "coverage", _subpixel, "300 triangles smaller than a pixel, overlapping in depth"),
    Case("huge_1e5", "magnitude", _huge(1e5), "a triangle with vertices at +-1e5, ~1000x the view "
         "(fp16: beyond 65504, saturated)", bounds={"fp32": 1e-3, "fp16": 1.0}),
    Case("huge_1e7", "magnitude", _huge(1e7), "a triangle with vertices at +-1e7, ~1000x the view",
         bounds={"fp32": 1e-3, "fp16": 1.0}),
    Case("huge_3e38", "magnitude", _huge(3e38), "vertices at +-3e38 (float32 max 3.4e38)",
         bounds={"fp32": 1e-3, "fp16": 1.0}),
    Case("offset_1e5", "magnitude", _huge_offset(1e5), "a unit sphere 1e5 from the origin",
         bounds={"fp32": 5e-3}),
    Case("offset_1e7", "magnitude", _huge_offset(1e7), "a unit sphere 1e7 from the origin",
         bounds={"fp32": 5e-3}),
    Case("tiny_1e-20", "magnitude", lambda n: sphere_scene(n, 1e-20, (3e-20, 1e-20, 0)),
         "a sphere of radius 1e-20 and a camera to match; fp16 cannot represent 1e-20 (flushes to 0)",
         bounds={"fp16": 1.0}),
    Case("near_plane_crossing", "clipping", _near_crossing, "a floor through the near plane"),
    Case("behind_eye", "clipping", _behind_eye, "a triangle wholly behind the eye draws nothing"),
    Case("w_near_zero", "clipping", _w_near_zero, "a vertex 1e-12 in front of the eye plane"),
    Case("inside_mesh_two_sided", "clipping", _inside(True), "camera inside a closed sphere, cull none"),
    Case("inside_mesh_culled", "clipping", _inside(False), "camera inside a closed sphere, cull back: nothing"),
    Case("depth_ratio_1e6", "depth", _depth_ratio, "near/far 1e-6, parallel quads 1e-3 apart"),
    Case("coincident", "depth", _coincident, "two coincident quads: the lower index wins"),
    Case("cancelling_normals", "normals", _cancelling, "opposite vertex normals: face normal where |N| < 1e-6"),
    Case("degenerate_vertex", "normals", _degenerate_vertex, "a vertex with only zero-area facets"),
    Case("light_on_surface", "lights", _light_on_surface, "point light at a vertex, attenuation 1/d^2"),
    Case("light_inside", "lights", _light_inside, "point light inside the object"),
    Case("intensity_0", "lights", _intensity(0.0), "all light intensities 0"),
    Case("intensity_1e6", "lights", _intensity(1e6),
         "light intensities 1e6: rounding of N.L, R.V is amplified 1e6 times near the terminator "
         "(fp32 bound 1e6 * 2^-24); fp16 saturates I at 65504 and flushes highlights below 2^-24",
         bounds={"fp32": 0.06, "fp16": 1.0}),
    Case("attenuation_overflow", "lights", _attenuation_overflow, "1/(q d^2) with q = 1e-300 overflows"),
    Case("fp16_squared_distance", "fp16", _far_light, "light 300 away: d^2 overflows fp16"),
    Case("fp16_beyond_65504", "fp16", _fp16_far,
         "eye-relative coordinates 1e5: fp16 saturates them at 65504, directions are approximate",
         bounds={"fp16": 1.0}),
    Case("fp16_shininess_5000", "fp16", _high_shininess,
         "shininess 5000: in fp16 (1 - 2^-11)^n underflows, the highlight is exact-hit only",
         bounds={"fp16": 1.0}),
]
for _a in GRAZING:
    for _b in GRAZING:
        if grazing_geometry(_a, _b) is not None:
            CASES.append(Case(f"shininess_NL{_a:+.3g}_RV{_b:+.3g}", "shininess", _shininess(_a, _b),
                              f"shininess {', '.join(f'{s:g}' for s in SHININESS)} at N.L = {_a:g}, R.V = {_b:g}",
                              bounds=_grazing_bounds(_a, _b)))

CASE_NAMES = [c.name for c in CASES]


def case(name: str) -> Case:
    for c in CASES:
        if c.name == name:
            return c
    raise KeyError(name)


# ---------------------------------------------------------------------------
# measuring
# ---------------------------------------------------------------------------


def compare(gpu_color, gpu_ids, ref) -> tuple[float, float, int, int]:
    """(max error, 99.9th percentile, NaN/Inf count, coverage mismatches) of a GPU image against a reference."""
    color = np.asarray(gpu_color, np.float64)
    nonfinite = int((~np.isfinite(color)).any(axis=-1).sum())
    same = np.asarray(gpu_ids) == ref.triangle
    err = np.abs(np.nan_to_num(color, nan=np.inf) - ref.color).max(axis=-1)[same]
    if not len(err):
        return 0.0, 0.0, nonfinite, int((~same).sum())
    return float(err.max()), float(np.percentile(err, 99.9)), nonfinite, int((~same).sum())


def measure(renderer, c: Case, mode: str, precision: str, size: int = 32, refs: dict | None = None,
            lighting=None, reference_lighting=None, arithmetic: str = "exact") -> Result:
    """Render case ``c`` in one mode and precision and hold it against the float64 reference.

    ``lighting``: the lighting model to render with (default the case's,
    Phong); ``reference_lighting`` the model whose twin the reference uses
    (default the same). ``arithmetic="fast"`` renders with the cheaper
    operations of ``[render] arithmetic`` (the reference is float64 either way).
    """
    refs = {} if refs is None else refs
    try:
        key = (c.name, mode, size, getattr(lighting, "name", None))
        if key not in refs:
            prep = dataclasses.replace(c.make(size), mode=mode)
            if lighting is not None:
                prep = dataclasses.replace(prep, lighting=lighting)
            ref_prep = prep if reference_lighting is None else dataclasses.replace(prep, lighting=reference_lighting)
            refs[key] = (prep, reference.render(ref_prep))
        prep, ref = refs[key]
        t0 = time.perf_counter()
        extra = {} if arithmetic == "exact" else {"arithmetic": arithmetic}
        frame = renderer.render(prep, mode=mode, precision=precision, **extra)
        ms = 1e3 * (time.perf_counter() - t0)
        mx, p999, nonfinite, mismatches = compare(frame.color, frame.visibility, ref)
        same = frame.visibility == ref.triangle
        d = np.nan_to_num(frame.color.astype(np.float64), nan=np.inf)[same] - ref.color[same]
        rms = float(np.sqrt(np.mean(d * d))) if d.size else 0.0
        return Result(c.name, mode, precision, mx, p999, nonfinite, mismatches, ms, c.bound(precision), rms_error=rms)
    except Exception as exc:  # a crash is a result: the table shows it and the command fails
        msg = f"{type(exc).__name__}: {exc}".splitlines()[0][:200]
        return Result(c.name, mode, precision, float("nan"), float("nan"), 0, 0, 0.0, c.bound(precision), msg)


def depth_separation(renderer, near: float, far: float, precision: str = "fp32", size: int = 32, pairs: int = 8):
    """The smallest relative separation s (a power of 2) that orders two parallel surfaces.

    ``pairs`` pairs of quads parallel to the image plane, pair k at depth
    z_k = 1 + k / pairs in its own vertical strip of the image, the farther
    quad first in file order (so a depth tie shows the farther one, and a
    lucky rounding of one pair cannot pass for all). Returns (s, analytic):
    s the smallest 2^-k for which the nearer quad wins every pixel of every
    pair, analytic = one float32 ulp of depth near 1 (2^-24) over the depth
    slope n f / ((f - n) z^2), relative to z, at z = 1.
    """
    t = np.tan(np.radians(22.5))
    found = None
    for k in range(1, 40):
        s = 2.0**-k
        v, f, fo = [], [], []
        for p in range(pairs):
            x0, x1 = -1 + 2 * p / pairs, -1 + 2 * (p + 1) / pairs
            for j, z in enumerate((1 + p / pairs, (1 + p / pairs) * (1 - s))):
                h = t * z * 1.2
                base = len(v)
                v += [(x0 * t * z, -h, -z), (x1 * t * z, -h, -z), (x1 * t * z, h, -z), (x0 * t * z, h, -z)]
                f += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
                fo += [j, j]
        prep = build(v, f, size=(size, size), eye=(0, 0, 0), target=(0, 0, -1), near=near, far=far,
                     face_object=fo, materials=[{}, {}])
        frame = renderer.render(prep, mode="flat", precision=precision)
        ids = frame.visibility
        if not ((ids >= 0) & (((ids // 2) % 2) == 1)).all():
            break
        found = s
    analytic = 2.0**-24 * (far - near) / (near * far)
    return found, analytic

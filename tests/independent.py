"""A second road from a scene file to the float64 reference's input, sharing nothing with polyshade.scene.

``prepared(path)`` reads a scene TOML with ``tomllib`` and builds the
``Prepared`` arrays (world-space triangles, vertex normals, camera matrices,
lights, materials) written anew from the rendering contract:

- meshes are loaded with trimesh (``trimesh.load(..., process=False)``), not
  polyshade's own OBJ/PLY/OFF readers; primitives are trimesh's
  ``trimesh.creation`` shapes with the contract's defaults (the plane is the
  contract's two-triangle square);
- the object transform is scale, then rotate X, then Y, then Z, then
  translate; normals go to world space by ``inv(M).T`` (computed with
  ``numpy.linalg.inv``, not from R and 1/s); a negative determinant swaps two
  corners of every face;
- vertex normals are computed in object space over welded positions
  (``average``: unit facet normals summed; ``area``: raw cross products;
  ``angle``: unit facet normals times the corner angle from ``arccos``),
  zero sums falling back to the lowest-index non-degenerate facet; with
  ``crease_angle`` every corner sums only the facets within the angle of its
  own (each corner its own vertex);
- the view is gluLookAt's, the projection gluPerspective's or glOrtho's.

The image tests render a scene with polyshade (whose ``prepare`` does all of
this its own way) and compare the GPU image with
``polyshade.science.reference.render(prepared(path))``: the reference's
rasterizer and shading are float64 code apart from the GPU's, and everything
before them now comes from here, so a bug in mesh loading, normals,
transforms, mirror winding or the camera of ``polyshade.scene`` fails an
image test. Only what the test scenes use is supported: an explicit camera
``eye`` (no framing), listed lights (no headlight), the Phong lighting model,
no ``normals = "file"``, ``flip`` or glTF files; anything else raises
NotImplementedError rather than guessing.
"""

from __future__ import annotations

import math
import os
import tomllib

import numpy as np
import trimesh

from polyshade.scene.prepared import Prepared
from polyshade.shading import models

MATERIAL = dict(color=(0.8, 0.3, 0.2), specular_color=(1.0, 1.0, 1.0), ka=0.1, kd=0.7, ks=0.5, shininess=32.0)
CAMERA = dict(type="perspective", target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=45.0, height=2.0,
              near=0.1, far=100.0)
PRIMITIVE_DEFAULTS = {
    "icosphere": dict(subdivisions=3, radius=1.0),
    "uv_sphere": dict(rings=16, segments=32, radius=1.0),
    "box": dict(extents=(1.0, 1.0, 1.0)),
    "cylinder": dict(radius=1.0, height=2.0, sections=32),
    "torus": dict(major=1.0, minor=0.25, major_sections=32, minor_sections=16),
    "plane": dict(size=2.0),
}
OBJECT_KEYS = {"mesh", "primitive", "normals", "crease_angle", "translate", "rotate", "scale", "cull", "material", "name"}


# --- meshes ------------------------------------------------------------------------------------------

def primitive(name: str, params: dict) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (V, 3), faces (F, 3)) of a built-in primitive in object space."""
    p = dict(PRIMITIVE_DEFAULTS[name], **params)
    c = trimesh.creation
    if name == "plane":
        h = p["size"] / 2
        return (np.array([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]]),
                np.array([[0, 1, 2], [0, 2, 3]]))
    m = {"icosphere": lambda: c.icosphere(subdivisions=p["subdivisions"], radius=p["radius"]),
         "uv_sphere": lambda: c.uv_sphere(radius=p["radius"], count=[p["rings"], p["segments"]]),
         "box": lambda: c.box(extents=p["extents"]),
         "cylinder": lambda: c.cylinder(radius=p["radius"], height=p["height"], sections=p["sections"]),
         "torus": lambda: c.torus(major_radius=p["major"], minor_radius=p["minor"],
                                  major_sections=p["major_sections"], minor_sections=p["minor_sections"]),
         }[name]()
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


def mesh_file(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a mesh file as trimesh reads it, in file order (no merging, no reordering)."""
    m = trimesh.load(path, process=False, maintain_order=True, force="mesh")
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


# --- normals -----------------------------------------------------------------------------------------

def vertex_normals(v: np.ndarray, f: np.ndarray, method: str) -> np.ndarray:
    """(V, 3) unit object-space vertex normals by the contract's rule; zero rows where a vertex has none."""
    _, weld = np.unique(v + 0.0, axis=0, return_inverse=True)  # +0.0: -0.0 and 0.0 are one position
    weld = weld.reshape(-1)
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    good = np.any(cross != 0.0, axis=1)
    unit = np.zeros_like(cross)
    unit[good] = cross[good] / np.linalg.norm(cross[good], axis=1, keepdims=True)
    n_weld = int(weld.max()) + 1
    total = np.zeros((n_weld, 3))
    for k in range(3):  # corner k of every face
        if method == "average":
            w = unit
        elif method == "area":
            w = cross  # |cross| = twice the area
        elif method == "angle":
            a = v[f[:, (k + 1) % 3]] - v[f[:, k]]
            b = v[f[:, (k + 2) % 3]] - v[f[:, k]]
            with np.errstate(invalid="ignore", divide="ignore"):
                cos = np.einsum("fc,fc->f", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
            w = unit * np.arccos(np.clip(np.nan_to_num(cos), -1.0, 1.0))[:, None]
        else:
            raise NotImplementedError(f"normals = {method!r}")
        np.add.at(total, weld[f[good, k]], w[good])
    length = np.linalg.norm(total, axis=1)
    out = np.zeros((n_weld, 3))
    ok = length > 0
    out[ok] = total[ok] / length[ok, None]
    # a zero sum: the normal of the lowest-index non-degenerate facet at the vertex
    for w_id in np.nonzero(~ok)[0]:
        rows = np.nonzero(good & np.any(weld[f] == w_id, axis=1))[0]
        if len(rows):
            out[w_id] = unit[rows[0]]
    return out[weld]


def crease_corners(v: np.ndarray, f: np.ndarray, method: str, crease_deg: float):
    """Normals kept sharp at creases, as (vertices (3F, 3), faces (F, 3), normals (3F, 3)): one vertex per corner.

    Corner c of face g takes the weighted sum (by ``method``, as in vertex_normals)
    over the faces h at the same welded vertex whose unit normal is within
    ``crease_deg`` of g's (unit_g . unit_h >= cos(crease)), normalized; a zero
    sum takes g's own unit normal. Giving every corner its own vertex draws the
    same triangles as polyshade's split-vertex layout (faces keep their order).
    A loop over corners: for the small meshes of the tests only.
    """
    _, weld = np.unique(v + 0.0, axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    good = np.any(cross != 0.0, axis=1)
    unit = np.zeros_like(cross)
    unit[good] = cross[good] / np.linalg.norm(cross[good], axis=1, keepdims=True)
    cos_limit = math.cos(math.radians(crease_deg)) - 1e-12

    def weight(h, k):  # face h's contribution at its corner k
        if method == "average":
            return unit[h]
        if method == "area":
            return cross[h]
        a, b = v[f[h, (k + 1) % 3]] - v[f[h, k]], v[f[h, (k + 2) % 3]] - v[f[h, k]]
        return unit[h] * math.acos(max(-1.0, min(1.0, (a @ b) / (np.linalg.norm(a) * np.linalg.norm(b)))))

    at = {}
    for h in np.nonzero(good)[0]:
        for k in range(3):
            at.setdefault(weld[f[h, k]], []).append((h, k))
    normals = np.zeros((3 * len(f), 3))
    for g in np.nonzero(good)[0]:
        for k in range(3):
            total = sum((weight(h, kh) for h, kh in at[weld[f[g, k]]] if unit[g] @ unit[h] >= cos_limit),
                        np.zeros(3))
            n = np.linalg.norm(total)
            normals[3 * g + k] = total / n if n > 0 else unit[g]
    return v[f].reshape(-1, 3), np.arange(3 * len(f)).reshape(-1, 3), normals


# --- transform and camera ----------------------------------------------------------------------------

def transform(obj: dict) -> tuple[np.ndarray, np.ndarray]:
    """(M (3, 3), t (3,)): world = M p + t; M = Rz Ry Rx S (scale first, then X, Y, Z)."""
    ax, ay, az = (math.radians(a) for a in obj.get("rotate", (0.0, 0.0, 0.0)))
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    rz = np.array([[math.cos(az), -math.sin(az), 0], [math.sin(az), math.cos(az), 0], [0, 0, 1]])
    s = obj.get("scale", 1.0)
    S = np.diag(np.broadcast_to(np.asarray(s, np.float64), (3,)))
    return rz @ (ry @ (rx @ S)), np.asarray(obj.get("translate", (0.0, 0.0, 0.0)), np.float64)


def look_at(eye, target, up) -> np.ndarray:
    """(4, 4) world -> eye space, as gluLookAt."""
    eye, target, up = (np.asarray(x, np.float64) for x in (eye, target, up))
    fwd = (target - eye) / np.linalg.norm(target - eye)
    side = np.cross(fwd, up)
    side /= np.linalg.norm(side)
    true_up = np.cross(side, fwd)
    m = np.identity(4)
    m[:3, :3] = np.stack([side, true_up, -fwd])
    m[:3, 3] = -(m[:3, :3] @ eye)
    return m


def projection(cam: dict, aspect: float) -> np.ndarray:
    """(4, 4) eye -> clip: gluPerspective (fov_y in degrees) or glOrtho with vertical extent ``height``."""
    n, f = cam["near"], cam["far"]
    m = np.zeros((4, 4))
    if cam["type"] == "perspective":
        cot = 1.0 / math.tan(math.radians(cam["fov_y"]) * 0.5)
        m[0, 0], m[1, 1] = cot / aspect, cot
        m[2, 2], m[2, 3] = (f + n) / (n - f), 2 * f * n / (n - f)
        m[3, 2] = -1.0
    else:
        top = cam["height"] / 2
        m[0, 0], m[1, 1] = 1.0 / (top * aspect), 1.0 / top
        m[2, 2], m[2, 3] = -2.0 / (f - n), -(f + n) / (f - n)
        m[3, 3] = 1.0
    return m


# --- the whole scene ---------------------------------------------------------------------------------

def prepared(path: str | os.PathLike) -> Prepared:
    """The scene file at ``path`` as a Prepared, built without polyshade.scene's code (see the module)."""
    path = os.fspath(path)
    with open(path, "rb") as fh:
        doc = tomllib.load(fh)
    base = os.path.dirname(os.path.abspath(path))
    img = doc.get("image", {})
    W, H = img.get("width", 640), img.get("height", 480)
    cam = dict(CAMERA, **doc.get("camera", {}))
    if "eye" not in cam or cam.get("fit"):
        raise NotImplementedError("framing: give the camera an eye")
    render = doc.get("render", {})
    if render.get("lighting", "phong") != "phong":
        raise NotImplementedError("lighting models other than phong")
    if not doc.get("light"):
        raise NotImplementedError("the headlight: list the lights")

    positions, normals, faces, face_ids, face_obj, vert_obj, mats, two_sided = [], [], [], [], [], [], [], []
    nv = nf = 0
    for i, obj in enumerate(doc.get("object", [])):
        params = {k: v for k, v in obj.items() if k not in OBJECT_KEYS}
        if "mesh" in obj:
            if params:
                raise NotImplementedError(f"object keys {sorted(params)}")
            v, f = mesh_file(os.path.join(base, obj["mesh"]))
        else:
            if set(params) - set(PRIMITIVE_DEFAULTS[obj["primitive"]]):
                raise NotImplementedError(f"object keys {sorted(params)}")
            v, f = primitive(obj["primitive"], params)
        if "crease_angle" in obj:
            v, f, n = crease_corners(v, f, obj.get("normals", "average"), obj["crease_angle"])
        else:
            n = vertex_normals(v, f, obj.get("normals", "average"))
        M, t = transform(obj)
        world = v @ M.T + t
        wn = n @ np.linalg.inv(M)  # rows: (inv(M).T n)^T = n^T inv(M)
        length = np.linalg.norm(wn, axis=1, keepdims=True)
        wn = np.where(length > 0, wn / np.where(length > 0, length, 1.0), 0.0)
        keep = np.nonzero(np.any(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]) != 0.0, axis=1))[0]
        kf = f[keep]
        if np.linalg.det(M) < 0:  # a mirror: clockwise becomes counter-clockwise again
            kf = kf[:, [0, 2, 1]]
        positions.append(world)
        normals.append(wn)
        faces.append(kf + nv)
        face_ids.append(keep + nf)
        face_obj.append(np.full(len(kf), i, np.int32))
        vert_obj.append(np.full(len(v), i, np.int32))
        mats.append(dict(MATERIAL, **obj.get("material", {})))
        two_sided.append(obj.get("cull", "back") == "none")
        nv += len(v)
        nf += len(f)

    eye = np.asarray(cam["eye"], np.float64)
    target = np.asarray(cam["target"], np.float64)
    lights = doc.get("light", [])
    dirs = [lt for lt in lights if lt["type"] == "directional"]
    points = [lt for lt in lights if lt["type"] == "point"]
    d = np.array([-np.asarray(lt.get("direction", (-1.0, -1.0, -1.0)), np.float64) for lt in dirs]).reshape(-1, 3)

    def table(key, width=3):
        a = np.array([m[key] for m in mats], np.float64)
        return a.reshape(-1, width) if width else a

    return Prepared(
        width=W, height=H, background=np.asarray(img.get("background", (0.0, 0.0, 0.0)), np.float64),
        srgb=img.get("srgb", False), mode=render.get("mode", "phong"),
        interpolation=render.get("interpolation", "perspective"), precision=render.get("precision", "fp32"),
        orthographic=cam["type"] == "orthographic", eye=eye, view=look_at(eye, target, cam["up"]),
        projection=projection(cam, W / H), view_vector=(eye - target) / np.linalg.norm(eye - target),
        positions=np.concatenate(positions), normals=np.concatenate(normals), faces=np.concatenate(faces),
        face_ids=np.concatenate(face_ids), face_object=np.concatenate(face_obj),
        vertex_object=np.concatenate(vert_obj), total_faces=nf,
        color=table("color"), specular_color=table("specular_color"), ka=table("ka", 0), kd=table("kd", 0),
        ks=table("ks", 0), shininess=table("shininess", 0), two_sided=np.array(two_sided, bool),
        ambient=np.asarray(doc.get("ambient", {}).get("intensity", (1.0, 1.0, 1.0)), np.float64),
        dir_to_light=d / np.linalg.norm(d, axis=1, keepdims=True) if len(d) else np.zeros((0, 3)),
        dir_intensity=np.array([lt.get("intensity", (1.0, 1.0, 1.0)) for lt in dirs], np.float64).reshape(-1, 3),
        point_position=np.array([lt.get("position", (2.0, 2.0, 2.0)) for lt in points], np.float64).reshape(-1, 3),
        point_intensity=np.array([lt.get("intensity", (1.0, 1.0, 1.0)) for lt in points], np.float64).reshape(-1, 3),
        point_attenuation=np.array([lt.get("attenuation", (1.0, 0.0, 0.0)) for lt in points],
                                   np.float64).reshape(-1, 3),
        lighting=models.PHONG,
    )

"""Mesh files and built-in primitives, as triangle arrays in object space.

Every loader returns ``(vertices, faces, file_normals)``: vertices (V, 3)
float64 object-space positions in file order, faces (F, 3) int64 vertex
indices in file order (polygons split into fans), file_normals (V, 3)
float64 unit normals read from the file, or None when the file has none.
Errors are ``InputError`` messages that start with the ``where`` string the
caller passes (e.g. ``"scene.toml: object[2]"``).
"""

from __future__ import annotations

import contextlib
import os
from unittest import mock

import numpy as np
import trimesh
import trimesh.exchange.off
import trimesh.exchange.ply

from polyshade.errors import InputError
from polyshade.scene.normals import unit_rows

# file extensions accepted for `mesh = "..."`
MESH_FORMATS = ("obj", "ply", "stl", "off", "glb", "gltf")

# primitive -> parameter -> (kind, default, lowest, highest); kind is "int",
# "float" (> 0) or "vec3" (every component > 0). The bounds on counts keep a
# typo from asking for billions of triangles.
PRIMITIVES = {
    "icosphere": {"subdivisions": ("int", 3, 0, 8), "radius": ("float", 1.0, None, None)},
    "uv_sphere": {
        "rings": ("int", 16, 2, 4096),
        "segments": ("int", 32, 3, 4096),
        "radius": ("float", 1.0, None, None),
    },
    "box": {"extents": ("vec3", (1.0, 1.0, 1.0), None, None)},
    "cylinder": {
        "radius": ("float", 1.0, None, None),
        "height": ("float", 2.0, None, None),
        "sections": ("int", 32, 3, 65536),
    },
    "torus": {
        "major": ("float", 1.0, None, None),
        "minor": ("float", 0.25, None, None),
        "major_sections": ("int", 32, 3, 65536),
        "minor_sections": ("int", 16, 3, 65536),
    },
    "plane": {"size": ("float", 2.0, None, None)},
}

Mesh = tuple[np.ndarray, np.ndarray, "np.ndarray | None"]


def fan_triangulate(polygons, dtype=np.int64, use_fan=True) -> np.ndarray:
    """Split polygons (a (P, n) array or a ragged sequence) into fans, in order.

    Polygon ``(a, b, c, d, ...)`` becomes ``(a, b, c), (a, c, d), ...`` and
    the triangles of polygon p come before those of polygon p + 1. Returns
    (T, 3) vertex indices. (trimesh's own ``triangulate_quads`` groups
    triangles by polygon size, which reorders faces.)
    """
    if isinstance(polygons, np.ndarray) and polygons.ndim == 2:
        lengths = np.full(len(polygons), polygons.shape[1], dtype=np.int64)
        flat = polygons.reshape(-1)
    else:
        lengths = np.array([len(p) for p in polygons], dtype=np.int64)
        flat = np.concatenate([np.asarray(p).reshape(-1) for p in polygons]) if len(polygons) else np.zeros(0)
    flat = flat.astype(np.int64)
    starts = np.cumsum(lengths) - lengths
    n_tri = np.maximum(lengths - 2, 0)
    poly = np.repeat(np.arange(len(lengths)), n_tri)
    k = np.arange(n_tri.sum()) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    first = starts[poly]
    tris = np.stack([flat[first], flat[first + k + 1], flat[first + k + 2]], axis=1)
    return tris.astype(dtype)


@contextlib.contextmanager
def _fan_order():
    """Make trimesh's PLY and OFF readers triangulate polygons as in-order fans."""
    with (
        mock.patch.object(trimesh.geometry, "triangulate_quads", fan_triangulate),
        mock.patch.object(trimesh.exchange.ply, "triangulate_quads", fan_triangulate),
        mock.patch.object(trimesh.exchange.off, "triangulate_quads", fan_triangulate),
    ):
        yield


def _stored_normals(mesh: trimesh.Trimesh) -> np.ndarray | None:
    # With process=False trimesh keeps the file's normals in its cache and
    # computes them only on request; asking `mesh.vertex_normals` would
    # invent normals for a file that has none, so look in the cache.
    if "vertex_normals" in mesh._cache:
        n = np.asarray(mesh._cache["vertex_normals"], dtype=np.float64)
        if n.shape == mesh.vertices.shape:
            return n
    return None


def load_mesh(path: str | os.PathLike, where: str = "object") -> Mesh:
    """Read a mesh file; a scene of several geometries is concatenated.

    Node transforms of a scene (GLB/glTF) are applied, to the normals by the
    inverse transpose. Returns (vertices, faces, file_normals) as described
    in the module docstring; file_normals is None unless every geometry
    stores normals.
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    if ext not in MESH_FORMATS:
        raise InputError(f"{where}.mesh: unsupported format {ext or '(none)'!r} (one of: {', '.join(MESH_FORMATS)})")
    if not os.path.isfile(path):
        raise InputError(f"{where}.mesh: file not found: {path}")
    try:
        with _fan_order():
            loaded = trimesh.load(path, file_type=ext, process=False, maintain_order=True)
    except Exception as e:  # trimesh raises anything from KeyError to IndexError on bad files
        raise InputError(f"{where}.mesh: cannot read {path}: {type(e).__name__}: {e}".replace("\n", " ")) from None

    parts = []  # (vertices, faces, normals or None) in world-of-the-file coordinates
    if isinstance(loaded, trimesh.Trimesh):
        parts.append((loaded.vertices, loaded.faces, _stored_normals(loaded)))
    elif isinstance(loaded, trimesh.Scene):
        for node in loaded.graph.nodes_geometry:
            transform, geom_name = loaded.graph[node]
            geom = loaded.geometry[geom_name]
            if not isinstance(geom, trimesh.Trimesh):
                continue  # paths and point clouds draw nothing
            m = np.asarray(transform, dtype=np.float64)
            v = np.asarray(geom.vertices, dtype=np.float64) @ m[:3, :3].T + m[:3, 3]
            n = _stored_normals(geom)
            if n is not None:
                n = unit_rows(n @ np.linalg.inv(m[:3, :3]))
            parts.append((v, geom.faces, n))
    vertices, faces, normals = _concatenate(parts)
    return _checked(vertices, faces, normals, where)


def _concatenate(parts) -> Mesh:
    if not parts:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), None
    offsets = np.cumsum([0] + [len(v) for v, _, _ in parts[:-1]])
    vertices = np.concatenate([np.asarray(v, dtype=np.float64).reshape(-1, 3) for v, _, _ in parts])
    faces = np.concatenate([np.asarray(f, dtype=np.int64).reshape(-1, 3) + o for (_, f, _), o in zip(parts, offsets)])
    has_normals = all(n is not None for _, _, n in parts)
    normals = np.concatenate([n for _, _, n in parts]) if has_normals else None
    return vertices, faces, normals


def _checked(vertices, faces, normals, where) -> Mesh:
    vertices = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        raise InputError(f"{where}.mesh: the mesh has no faces")
    bad = np.nonzero(~np.isfinite(vertices).all(axis=1))[0]
    if len(bad):
        raise InputError(f"{where}.mesh: vertex {bad[0]} is not finite: {vertices[bad[0]].tolist()}")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise InputError(f"{where}.mesh: a face refers to a vertex that does not exist")
    if normals is not None:
        normals = np.ascontiguousarray(normals, dtype=np.float64).reshape(-1, 3)
        bad = np.nonzero(~np.isfinite(normals).all(axis=1))[0]
        if len(bad):
            raise InputError(f"{where}.mesh: the normal of vertex {bad[0]} is not finite")
    return vertices, faces, normals


def plane(size: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The square of side ``size`` in z = 0, facing +z: (4, 3) float64, (2, 3) int64."""
    h = size / 2.0
    vertices = np.array([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    return vertices, faces


def primitive_mesh(name: str, params: dict | None = None, where: str = "object") -> Mesh:
    """A built-in primitive in object space, file_normals None.

    ``params`` may leave parameters out (the contract's defaults apply); an
    unknown parameter is an InputError naming ``<where>.<parameter>``.
    """
    if name not in PRIMITIVES:
        raise InputError(f"{where}.primitive: unknown primitive {name!r} (one of: {', '.join(PRIMITIVES)})")
    spec = PRIMITIVES[name]
    params = dict(params or {})
    for key in params:
        if key not in spec:
            raise InputError(f"{where}.{key}: not a parameter of {name} (expected one of: {', '.join(spec)})")
    p = {key: params.get(key, default) for key, (_, default, _, _) in spec.items()}
    c = trimesh.creation
    if name == "icosphere":
        m = c.icosphere(subdivisions=int(p["subdivisions"]), radius=float(p["radius"]))
    elif name == "uv_sphere":
        m = c.uv_sphere(radius=float(p["radius"]), count=[int(p["rings"]), int(p["segments"])])
    elif name == "box":
        m = c.box(extents=np.asarray(p["extents"], dtype=np.float64))
    elif name == "cylinder":
        m = c.cylinder(radius=float(p["radius"]), height=float(p["height"]), sections=int(p["sections"]))
    elif name == "torus":
        m = c.torus(
            major_radius=float(p["major"]),
            minor_radius=float(p["minor"]),
            major_sections=int(p["major_sections"]),
            minor_sections=int(p["minor_sections"]),
        )
    else:
        v, f = plane(float(p["size"]))
        return _checked(v, f, None, where)
    return _checked(m.vertices, m.faces, None, where)

"""Mesh files and built-in primitives, as triangle arrays in object space.

Every loader returns ``(vertices, faces, file_normals)``: vertices (V, 3)
float64 object-space positions in file order, faces (F, 3) int64 vertex
indices in file order (polygons split into in-order fans), file_normals
(V, 3) float64 the normals stored in the file (``prepare`` scales them to
unit length), or None when the file has none. Errors are ``InputError``
messages that start with the ``where`` string the caller passes (e.g.
``"scene.toml: object[2]"``).

OBJ, PLY and OFF are read by polyshade's own readers
(``polyshade.scene.mesh_files``, where their rules are written down); STL,
GLB and glTF by trimesh, without processing (no merging, no reordering).
"""

from __future__ import annotations

import io
import json
import os
import struct

import numpy as np
import trimesh
import trimesh.exchange.gltf
import trimesh.resolvers
import trimesh.scene.transforms

from polyshade.errors import InputError
import polyshade.scene.limits as limits
from polyshade.scene.mesh_files import READERS, MeshFileError, fan_triangulate
from polyshade.scene.normals import unit_rows

__all__ = ["MESH_FORMATS", "PRIMITIVES", "fan_triangulate", "load_mesh", "plane", "primitive_mesh"]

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
    if os.path.isdir(path):
        raise InputError(f"{where}.mesh: is a directory, not a mesh file: {path}")
    if not os.path.isfile(path):
        raise InputError(f"{where}.mesh: file not found: {path}" if not os.path.exists(path)
                         else f"{where}.mesh: not a regular file (a device or pipe): {path}")
    if ext in READERS:
        data = limits.read_limited(path, f"{where}.mesh: {path}", limits.MAX_MESH_BYTES)
        try:
            vertices, faces, normals = READERS[ext](data)
        except MeshFileError as e:
            raise InputError(f"{where}.mesh: cannot read {path}: {e}".replace("\n", " ")) from None
        return _checked(vertices, faces, normals, where)
    size = os.path.getsize(path)
    if size > limits.MAX_MESH_BYTES:
        raise InputError(f"{where}.mesh: {path}: {limits.gib(size)}, more than the limit of "
                         f"{limits.gib(limits.MAX_MESH_BYTES)}")
    try:
        parts = _trimesh_parts(path, ext)
    except MeshFileError as e:
        raise InputError(f"{where}.mesh: cannot read {path}: {e}") from None
    except Exception as e:  # trimesh raises anything from KeyError to IndexError on bad files
        raise InputError(f"{where}.mesh: cannot read {path}: {type(e).__name__}: {e}".replace("\n", " ")) from None
    vertices, faces, normals = _concatenate(parts)
    return _checked(vertices, faces, normals, where)


def _trimesh_parts(path: str, ext: str) -> list:
    """[(vertices, faces, normals or None)] of an STL, GLB or glTF file, node transforms applied."""
    if ext == "stl":
        # STL stores facet normals only: no vertex normals
        with open(path, "rb") as f:
            data = f.read()
        binary = len(data) >= 84 and len(data) == 84 + 50 * struct.unpack_from("<I", data, 80)[0]
        if not binary and (data.lstrip(b"\xef\xbb\xbf \t\r\n")[:5].lower() != b"solid" or b"\0" in data):
            raise MeshFileError("not an STL file (neither a binary STL of the size its header gives "
                                "nor an ASCII one starting with 'solid')")
        loaded = trimesh.load(io.BytesIO(data), file_type="stl", process=False, maintain_order=True)
        meshes = [loaded] if isinstance(loaded, trimesh.Trimesh) else [
            g for g in loaded.dump() if isinstance(g, trimesh.Trimesh)]
        return [(m.vertices, m.faces, None) for m in meshes]
    # glTF: trimesh's loader returns the scene as keyword arguments, whose
    # geometry entries carry the file's NORMAL accessor as "vertex_normals";
    # the node graph gives each placement of a geometry its transform.
    with open(path, "rb") as f:
        resolver = trimesh.resolvers.FilePathResolver(path)
        loader = trimesh.exchange.gltf.load_glb if ext == "glb" else trimesh.exchange.gltf.load_gltf
        kwargs = loader(f, resolver=resolver, skip_materials=True)
    graph = trimesh.scene.transforms.SceneGraph(base_frame=kwargs.get("base_frame", "world"))
    for edge in kwargs.get("graph") or []:
        graph.update(**edge)
    geometry = kwargs.get("geometry") or {}
    parts = []
    for node in graph.nodes_geometry:
        transform, name = graph[node]
        geom = geometry.get(name)
        if geom is None or geom.get("faces") is None or geom.get("vertices") is None:
            continue  # lines and points draw nothing
        v = np.asarray(geom["vertices"], dtype=np.float64).reshape(-1, 3)
        faces = np.asarray(geom["faces"], dtype=np.int64).reshape(-1, 3)
        m = np.asarray(transform, dtype=np.float64)
        n = geom.get("vertex_normals")
        with np.errstate(all="ignore"):  # non-finite results are reported by _checked
            world = v @ m[:3, :3].T + m[:3, 3]
            if n is not None and np.shape(n) == v.shape:
                try:
                    inverse = np.linalg.inv(m[:3, :3])
                except np.linalg.LinAlgError:
                    raise MeshFileError(f"node {node!r} has a singular transform") from None
                n = unit_rows(np.asarray(n, dtype=np.float64) @ inverse)
            else:
                n = None
        parts.append((world, faces, n))
    return parts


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
    if len(faces) > limits.MAX_FACES:
        raise InputError(f"{where}.mesh: {len(faces):,} triangles, more than the limit of {limits.MAX_FACES:,}")
    bad = np.nonzero(~np.isfinite(vertices).all(axis=1))[0]
    if len(bad):
        raise InputError(f"{where}.mesh: vertex {bad[0]} is not finite: {vertices[bad[0]].tolist()}")
    bad = np.nonzero(np.abs(vertices).max(axis=1) > limits.NUMBER_MAX)[0] if len(vertices) else []
    if len(bad):
        raise InputError(f"{where}.mesh: vertex {bad[0]} {vertices[bad[0]].tolist()} is past the limit of "
                         f"{limits.NUMBER_MAX:g} per coordinate (float32 range on the GPU)")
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
    # trimesh's own arithmetic (normalising, merging vertices by rounding them to its tolerance of 1e-8)
    # overflows past about 1e10 and divides by zero near 1e-18: a primitive whose largest size is
    # outside [1e-3, 1e6] is made at unit size and scaled here (the others as they always were)
    sizes = {"icosphere": ("radius",), "uv_sphere": ("radius",), "cylinder": ("radius", "height"),
             "torus": ("major", "minor"), "box": ("extents",)}.get(name, ())
    largest = max((float(np.max(p[k])) for k in sizes), default=1.0)
    size = 1.0 if 1e-3 <= largest <= 1e6 else largest
    q = {k: (np.asarray(v, np.float64) / size if k in sizes else v) for k, v in p.items()}
    if name == "icosphere":
        m = c.icosphere(subdivisions=int(q["subdivisions"]), radius=float(q["radius"]))
    elif name == "uv_sphere":
        m = c.uv_sphere(radius=float(q["radius"]), count=[int(q["rings"]), int(q["segments"])])
    elif name == "box":
        m = c.box(extents=q["extents"])
    elif name == "cylinder":
        m = c.cylinder(radius=float(q["radius"]), height=float(q["height"]), sections=int(q["sections"]))
    elif name == "torus":
        m = c.torus(
            major_radius=float(q["major"]),
            minor_radius=float(q["minor"]),
            major_sections=int(q["major_sections"]),
            minor_sections=int(q["minor_sections"]),
        )
    else:
        v, f = plane(float(p["size"]))
        return _checked(v, f, None, where)
    if len(m.faces) == 0:  # trimesh merged every face away: sizes too far apart for its tolerance
        raise InputError(f"{where}: this {name} has no faces left once trimesh merges its close vertices "
                         f"(parameters {', '.join(f'{k} {p[k]}' for k in spec)}); make its sizes less far apart")
    vertices = np.asarray(m.vertices, dtype=np.float64)
    return _checked(vertices * size if size != 1.0 else vertices, m.faces, None, where)


def file_base_color(path: str | os.PathLike) -> np.ndarray | None:
    """The linear RGB base colour a glTF/GLB file's materials give, or None where they give none.

    Each geometry's colour is its material's base colour factor times the
    mean of its base colour texture (sRGB-decoded: polyshade has no
    textures); the file's is their mean weighted by face count. Geometries
    without a factor or a texture do not count.
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    if ext not in ("glb", "gltf"):
        return None
    with open(path, "rb") as f:
        loader = trimesh.exchange.gltf.load_glb if ext == "glb" else trimesh.exchange.gltf.load_gltf
        kwargs = loader(f, resolver=trimesh.resolvers.FilePathResolver(path))
    total, weight = np.zeros(3), 0
    for geom in (kwargs.get("geometry") or {}).values():
        material = getattr(geom.get("visual"), "material", None)
        factor = getattr(material, "baseColorFactor", None)
        texture = getattr(material, "baseColorTexture", None)
        if material is None or (factor is None and texture is None) or geom.get("faces") is None:
            continue
        c = np.ones(3) if factor is None else np.asarray(factor, np.float64)[:3] / 255.0  # trimesh keeps 8 bits
        if texture is not None:
            t = np.asarray(texture.convert("RGB"), np.float64).reshape(-1, 3) / 255.0
            linear = np.where(t <= 0.04045, t / 12.92, ((t + 0.055) / 1.055) ** 2.4)
            c = c * linear.mean(axis=0)
        n = len(geom["faces"])
        total += n * c
        weight += n
    return total / weight if weight else None


def _gltf_json(path: str) -> dict:
    """The JSON part of a .gltf or .glb file (MeshFileError where it has none)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] == b"glTF":
        if len(data) < 20 or data[16:20] != b"JSON":
            raise MeshFileError("not a GLB file: no JSON chunk first")
        n = struct.unpack_from("<I", data, 12)[0]
        data = data[20:20 + n]
    try:
        return json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise MeshFileError(f"not a glTF file: {e}") from None


def _node_matrix(node: dict) -> np.ndarray:
    """A glTF node's local 4x4 (column-major ``matrix``, else T R S from translation, rotation, scale)."""
    if "matrix" in node:
        return np.asarray(node["matrix"], np.float64).reshape(4, 4).T
    x, y, z, w = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r * np.asarray(node.get("scale", (1.0, 1.0, 1.0)), np.float64)
    m[:3, 3] = node.get("translation", (0.0, 0.0, 0.0))
    return m


def file_camera(path: str | os.PathLike):
    """The first perspective camera of a glTF/GLB file's scene, in the file's world space, or None.

    Returns (eye, forward, up, fov_y degrees, near, far or None): the camera
    node's world transform applied to glTF's camera, which looks down its
    -z with +y up.
    """
    doc = _gltf_json(os.fspath(path))
    nodes, cameras = doc.get("nodes", []), doc.get("cameras", [])
    scenes = doc.get("scenes", [])
    roots = scenes[doc.get("scene", 0)].get("nodes", []) if scenes else list(range(len(nodes)))
    stack = [(i, np.eye(4)) for i in reversed(roots)]
    while stack:
        i, parent = stack.pop()
        node = nodes[i]
        world = parent @ _node_matrix(node)
        cam = cameras[node["camera"]] if "camera" in node and node["camera"] < len(cameras) else None
        if cam is not None and cam.get("type") == "perspective":
            p = cam["perspective"]
            forward = -world[:3, 2]
            up = world[:3, 1]
            return (world[:3, 3], forward / np.linalg.norm(forward), up / np.linalg.norm(up),
                    float(np.degrees(p["yfov"])), float(p.get("znear", 0.1)), p.get("zfar"))
        stack.extend((c, world) for c in reversed(node.get("children", [])))
    return None

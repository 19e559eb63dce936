"""Scene -> Prepared: every object loaded, given normals, moved to world space.

The renderers never see files, primitives or transforms; see
``polyshade.scene.prepared`` for the arrays this fills.
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

from polyshade.scene.camera import orthographic, perspective, view_matrix
from polyshade.errors import InputError
import polyshade.scene.limits as limits
from polyshade.scene.meshes import file_base_color, file_camera, load_mesh, primitive_mesh
from polyshade.scene.normals import crease_normals, facet_cross, is_closed, signed_volume, unit_rows, vertex_normals, weld
from polyshade.scene.prepared import Prepared
from polyshade.scene.format import Camera, Light, Object, Scene
from polyshade.shading import models

# (path, mtime_ns, size) or (primitive, params) -> (vertices, faces, file_normals),
# and the same key plus a normal method -> normals; all arrays read-only.
_MESH_CACHE: dict = {}
_NORMAL_CACHE: dict = {}
_COLOR_CACHE: dict = {}  # glTF file -> its base colour (or None)


def clear_cache() -> None:
    """Forget every loaded mesh (tests use this; files are re-read anyway when they change)."""
    _MESH_CACHE.clear()
    _NORMAL_CACHE.clear()
    _INSIDE_OUT_CACHE.clear()
    _COLOR_CACHE.clear()


def _frozen(*arrays):
    for a in arrays:
        if a is not None:
            a.setflags(write=False)
    return arrays


def _object_mesh(obj: Object, where: str):
    """(key, vertices, faces, file_normals) of an object in object space."""
    if obj.mesh is not None:
        try:
            st = os.stat(obj.mesh)
        except OSError:
            raise InputError(f"{where}.mesh: file not found: {obj.mesh}") from None
        key = (os.path.abspath(obj.mesh), st.st_mtime_ns, st.st_size)
        if key not in _MESH_CACHE:
            _MESH_CACHE[key] = _frozen(*load_mesh(obj.mesh, where))
    else:
        key = (obj.primitive, tuple(sorted((k, _hashable(v)) for k, v in obj.params.items())))
        if key not in _MESH_CACHE:
            _MESH_CACHE[key] = _frozen(*primitive_mesh(obj.primitive, obj.params, where))
    return (key, *_MESH_CACHE[key])


INSIDE_OUT_MAX_FACES = 2_000_000  # larger meshes are not checked (the edge count would cost seconds)
_INSIDE_OUT_CACHE: dict = {}


def _inside_out(key, v, f, flipped) -> float | None:
    """The (negative) signed volume of a closed mesh wound inside out, else None; object space."""
    ckey = (key, flipped)
    if ckey not in _INSIDE_OUT_CACHE:
        result = None
        if 4 <= len(f) <= INSIDE_OUT_MAX_FACES:
            # closed once vertices at the same position are one (files split them at seams)
            wf = weld(v)[f]
            if is_closed(wf):
                vol = signed_volume(v, f)
                result = vol if vol < 0 else None
        _INSIDE_OUT_CACHE[ckey] = result
    return _INSIDE_OUT_CACHE[ckey]


def _hashable(v):
    return tuple(v) if isinstance(v, (list, tuple)) else v


def rotation_matrix(rotate_deg) -> np.ndarray:
    """(3, 3) float64 Rz @ Ry @ Rx for Euler angles in degrees (X applied first)."""
    ax, ay, az = (math.radians(a) for a in rotate_deg)
    cx, sx, cy, sy, cz, sz = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay), math.cos(az), math.sin(az)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def object_transform(obj: Object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, t, N): world = M @ p + t for object-space p; N = inverse transpose of M.

    M = Rz Ry Rx S (3, 3), t (3,), N = R S^-1 (3, 3), all float64. N is
    formed from R and 1/s directly rather than by inverting M, which would
    lose digits for very uneven scales.
    """
    s = np.broadcast_to(np.asarray(obj.scale, dtype=np.float64), (3,))
    r = rotation_matrix(obj.rotate)
    return r * s, np.asarray(obj.translate, dtype=np.float64), r / s


# the framed bounding sphere's radius times this fills the image's shorter side
FIT_MARGIN = 1.05
FIT_DIRECTION = {"y": (0.0, 0.0, 1.0), "z": (0.0, -1.0, 0.0)}  # from the target towards the eye


def bounding_sphere(positions: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre, radius) of points (N, 3): the centre of their axis-aligned box, the farthest point's distance."""
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    centre = 0.5 * lo + 0.5 * hi
    radius = float(np.sqrt(np.max(np.einsum("nc,nc->n", positions - centre, positions - centre))))
    # a point (or coincident points) still gets a finite view volume
    return centre, max(radius, 1e-6 * max(1.0, float(np.abs(centre).max())))


def fit_camera(cam: Camera, positions: np.ndarray, aspect: float) -> Camera:
    """``cam`` aimed at the bounding sphere of ``positions`` so that it fills the image's shorter side.

    The rule (docs/scene-format.md, "Framing"): the target is the sphere's
    centre; the eye looks from the direction of ``eye - target`` where the
    camera names an eye, else from +z (``up_axis = "y"``) or -y (``"z"``);
    perspective: at the distance where the sphere, grown by FIT_MARGIN,
    touches the narrower of the two field-of-view angles; orthographic: the
    vertical extent that holds it. near and far bound the grown sphere.
    """
    centre, radius = bounding_sphere(positions)
    r = FIT_MARGIN * radius
    given = np.asarray(cam.eye, np.float64) - np.asarray(cam.target, np.float64)
    explicit = cam.eye != Camera.eye or cam.target != Camera.target
    direction = unit_rows((given if explicit else np.asarray(FIT_DIRECTION[cam.up_axis]))[None])[0]
    if cam.type == "perspective":
        half_v = math.radians(cam.fov_y) / 2
        half = min(half_v, math.atan(math.tan(half_v) * aspect))
        distance = r / math.sin(half)
        height = cam.height
    else:
        distance = 2.0 * r
        height = 2.0 * r / min(1.0, aspect)
    eye = centre + distance * direction
    near, far = max(distance - r, 1e-4 * distance), distance + r
    return Camera(type=cam.type, eye=tuple(float(x) for x in eye), target=tuple(float(x) for x in centre),
                  up=cam.up, fov_y=cam.fov_y, height=height, near=near, far=far, fit=False, up_axis=cam.up_axis)


def prepare(scene: Scene) -> Prepared:
    """Validate ``scene`` and flatten it into world-space arrays (see Prepared)."""
    scene = scene.validate()
    src = scene.source
    img = scene.image
    aspect = img.width / img.height
    notes = []

    # the memory the scene needs, estimated before anything is made (limits.check_memory)
    prim_faces = sum(limits.primitive_faces(o.primitive, o.params) for o in scene.objects if o.primitive)
    file_bytes = sum(os.path.getsize(m) for m in {o.mesh for o in scene.objects if o.mesh} if os.path.isfile(m))
    limits.check_memory(src, prim_faces, file_bytes, img.width * img.height,
                        planes=scene.render.interpolants == "planes")

    positions, normals, faces, face_ids, face_object, vertex_object, names = [], [], [], [], [], [], []
    n_vertices = n_faces = 0
    for i, obj in enumerate(scene.objects):
        where = f"{src}: object[{i}]"
        key, v, f, file_normals = _object_mesh(obj, where)
        if obj.flip:
            f = f[:, [0, 2, 1]]  # v0 first, the other two swapped: every face turned over
        name = obj.name or (os.path.basename(obj.mesh) if obj.mesh else obj.primitive)
        inside_out = _inside_out(key, v, f, obj.flip)
        if inside_out is not None:
            notes.append(f"object[{i}] ({name}) is inside out: a closed mesh whose faces wind clockwise seen "
                         f"from outside (signed volume {inside_out:.3g}); set flip = true, or cull = \"none\"")
        if obj.crease_angle is not None:
            ckey = (key, obj.flip, obj.normals, obj.crease_angle)
            if ckey not in _NORMAL_CACHE:
                _NORMAL_CACHE[ckey] = _frozen(*crease_normals(v, f, obj.normals, obj.crease_angle))
            v, f, n = _NORMAL_CACHE[ckey]
        elif obj.normals == "facet":
            # every face gets its own three vertices carrying its own normal:
            # the faceted mesh on which flat, Gouraud and Phong can agree
            v, f = v[f].reshape(-1, 3), np.arange(3 * len(f), dtype=np.int64).reshape(-1, 3)
            n = np.repeat(unit_rows(facet_cross(v, f)), 3, axis=0)
        elif obj.normals == "file":
            if file_normals is None:
                raise InputError(f"{where}.normals: 'file' asked for, but {obj.mesh} stores no vertex normals")
            n = unit_rows(file_normals)
        else:
            nkey = (key, obj.flip, obj.normals)
            if nkey not in _NORMAL_CACHE:
                _NORMAL_CACHE[nkey] = _frozen(vertex_normals(v, f, obj.normals))[0]
            n = _NORMAL_CACHE[nkey]

        m, t, normal_matrix = object_transform(obj)
        with np.errstate(over="ignore", invalid="ignore"):  # overflow is reported below
            world = v @ m.T + t
            world_normals = unit_rows(n @ normal_matrix.T)
        if not (np.isfinite(world).all() and np.isfinite(world_normals).all()):
            bad = ~(np.isfinite(world).all(axis=1) & np.isfinite(world_normals).all(axis=1))
            i = int(np.argmax(bad))
            raise InputError(f"{where}: vertex {i} {tuple(float(x) for x in v[i])}: the transform "
                             f"(scale, rotate, translate) makes it non-finite in world space")
        far = np.abs(world).max(axis=1) > limits.WORLD_MAX
        if far.any():  # its square would pass float32's range where the GPU computes distances
            i = int(np.argmax(far))
            raise InputError(f"{where}: vertex {i} is at {_vec(world[i])} in world space, past the limit of "
                             f"{limits.WORLD_MAX:g} per coordinate (check scale and translate)")

        keep = np.nonzero(np.any(facet_cross(v, f) != 0.0, axis=1))[0]
        kept = f[keep]
        if np.linalg.det(m) < 0:
            # a mirror turns counter-clockwise into clockwise; swapping two
            # corners (keeping v0 first) makes outward faces front faces again
            kept = kept[:, [0, 2, 1]]
        positions.append(world)
        normals.append(world_normals)
        faces.append(kept + n_vertices)
        face_ids.append(keep + n_faces)
        face_object.append(np.full(len(kept), i, dtype=np.int32))
        vertex_object.append(np.full(len(v), i, dtype=np.int32))
        names.append(name)
        n_vertices += len(v)
        n_faces += len(f)

    def cat(parts, shape, dtype):
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(shape, dtype=dtype)

    all_positions, all_faces = cat(positions, (0, 3), np.float64), cat(faces, (0, 3), np.int64)
    cam = scene.camera
    if not scene.objects:
        notes.append("the scene has no objects: the image is the background")
    elif not len(all_faces):
        notes.append("no object has a face of non-zero area: the image is the background")
    elif cam.from_file:
        cam = _file_camera(scene, cam, src)
        notes.append(f"camera from the glTF file: eye {_vec(cam.eye)}, fov_y {cam.fov_y:.4g}, near {cam.near:.4g}, "
                     f"far {cam.far:.4g}")
    elif cam.fit:
        cam = fit_camera(cam, all_positions[np.unique(all_faces)], aspect)
        notes.append(f"camera framed to the scene's bounding sphere: eye {_vec(cam.eye)}, target {_vec(cam.target)}, "
                     f"near {cam.near:.4g}, far {cam.far:.4g}")
    view = view_matrix(cam.eye, cam.target, cam.up, where=f"{src}: camera")
    orthographic_camera = cam.type == "orthographic"
    if not cam.far - cam.near > 0:  # e.g. a framing at a tiny fov_y: near and far round to one number
        raise InputError(f"{src}: camera: near {cam.near:.17g} and far {cam.far:.17g} are the same number in "
                         f"floating point; nothing has a depth between them")
    if orthographic_camera:
        projection = orthographic(cam.height, aspect, cam.near, cam.far)
    else:
        projection = perspective(cam.fov_y, aspect, cam.near, cam.far)
    if not np.abs(projection).max() <= limits.NUMBER_MAX:
        raise InputError(f"{src}: camera: the projection has entries past {limits.NUMBER_MAX:g} (float32 range on the "
                         f"GPU): fov_y {cam.fov_y:g}, height {cam.height:g}, near {cam.near:g}, far {cam.far:g}")
    eye = np.asarray(cam.eye, dtype=np.float64)
    view_vector = unit_rows((eye - np.asarray(cam.target, dtype=np.float64))[None])[0]

    mats = []
    for i, o in enumerate(scene.objects):
        m = o.material
        if o.file_color and o.mesh:
            if o.mesh not in _COLOR_CACHE:
                _COLOR_CACHE[o.mesh] = file_base_color(o.mesh)
            c = _COLOR_CACHE[o.mesh]
            if c is not None:
                m = dataclasses.replace(m, color=tuple(float(x) for x in c))
                notes.append(f"object[{i}] ({names[i]}): the file's base colour {_vec(c)} (linear)")
        mats.append(m)
    lights = list(scene.lights)
    if scene.render.headlight:
        # along the view: what faces the camera is lit head-on
        lights.append(Light(type="directional", direction=tuple(float(x) for x in -view_vector)))
        notes.append("no lights in the scene: a headlight (directional, along the view) lights it; "
                     "[render] headlight = false for ambient light only")
    directional = [lt for lt in lights if lt.type == "directional"]
    point = [lt for lt in lights if lt.type == "point"]

    def rows(values, width=3):
        return np.array(values, dtype=np.float64).reshape(-1, width) if width else np.array(values, dtype=np.float64)

    return Prepared(
        width=img.width,
        height=img.height,
        background=np.array(img.background, dtype=np.float64),
        srgb=img.srgb,
        mode=scene.render.mode,
        interpolation=scene.render.interpolation,
        precision=scene.render.precision,
        arithmetic=scene.render.arithmetic,
        raster=scene.render.raster,
        rasterizer=scene.render.rasterizer,
        interpolants=scene.render.interpolants,
        backend=scene.render.backend,
        lighting=models.resolve(scene.render.lighting, twin=scene.render.lighting_twin),
        orthographic=orthographic_camera,
        eye=eye,
        view=view,
        projection=projection,
        view_vector=view_vector,
        positions=all_positions,
        normals=cat(normals, (0, 3), np.float64),
        faces=all_faces,
        face_ids=cat(face_ids, (0,), np.int64),
        face_object=cat(face_object, (0,), np.int32),
        vertex_object=cat(vertex_object, (0,), np.int32),
        total_faces=n_faces,
        color=rows([m.color for m in mats]),
        specular_color=rows([m.specular_color for m in mats]),
        ka=rows([m.ka for m in mats], 0),
        kd=rows([m.kd for m in mats], 0),
        ks=rows([m.ks for m in mats], 0),
        shininess=rows([m.shininess for m in mats], 0),
        two_sided=np.array([o.cull == "none" for o in scene.objects], dtype=bool),
        ambient=np.array(scene.ambient, dtype=np.float64),
        # directions were checked non-zero by Scene validation
        dir_to_light=unit_rows(-rows([lt.direction for lt in directional])),
        dir_intensity=rows([lt.intensity for lt in directional]),
        point_position=rows([lt.position for lt in point]),
        point_intensity=rows([lt.intensity for lt in point]),
        point_attenuation=rows([lt.attenuation for lt in point]),
        object_names=names,
        notes=notes,
    )


def _file_camera(scene: Scene, cam: Camera, src: str) -> Camera:
    """The first camera of the scene's glTF/GLB objects, carried into world space by its object's transform."""
    for obj in scene.objects:
        if obj.mesh is None or os.path.splitext(obj.mesh)[1].lower() not in (".glb", ".gltf"):
            continue
        found = file_camera(obj.mesh)
        if found is None:
            continue
        eye, forward, up, fov_y, near, far = found
        m, t, _ = object_transform(obj)
        eye_w = m @ eye + t
        f, u = unit_rows((m @ forward)[None])[0], unit_rows((m @ up)[None])[0]
        scale = float(np.cbrt(abs(np.linalg.det(m))))  # near and far scale with the object
        return Camera(type="perspective", eye=tuple(float(x) for x in eye_w),
                      target=tuple(float(x) for x in eye_w + f), up=tuple(float(x) for x in u), fov_y=fov_y,
                      near=near * scale, far=(far if far is not None else cam.far / scale) * scale)
    raise InputError(f"{src}: camera = \"file\": no glTF/GLB object of the scene has a perspective camera")


def _vec(v) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"

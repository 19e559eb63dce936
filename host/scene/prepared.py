"""The flattened, world-space form of a scene that both renderers consume.

``prepare(scene)`` (in ``polyshade.scene.prepare``) turns a ``Scene`` into a
``Prepared``: every object loaded, triangulated, given vertex normals,
transformed to world space and concatenated, so that neither the GPU
renderer nor the float64 reference needs to know about files, primitives or
transforms. All arrays are float64 unless stated; all positions, directions
and normals are in world space (right-handed, y up).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from polyshade.shading import models


@dataclass
class Prepared:
    # --- image -----------------------------------------------------------
    width: int
    height: int
    background: np.ndarray  # (3,) linear RGB
    srgb: bool

    # --- render settings ---------------------------------------------------
    mode: str  # a name of polyshade.shading.modes.MODES: where the lighting model runs
    interpolation: str  # "perspective" | "screen"
    precision: str  # "fp16" | "fp32" | "fp64"

    # --- camera --------------------------------------------------------------
    orthographic: bool
    eye: np.ndarray  # (3,) world
    view: np.ndarray  # (4, 4) world -> eye space (look-at, translation included)
    projection: np.ndarray  # (4, 4) eye -> clip, OpenGL style (z_ndc in [-1, 1])
    view_vector: np.ndarray  # (3,) orthographic V: unit vector opposite the view direction

    # --- geometry (all objects concatenated, file order) ----------------------
    positions: np.ndarray  # (V, 3) world-space vertex positions
    normals: np.ndarray  # (V, 3) unit world-space vertex normals; a zero row = no normal
    faces: np.ndarray  # (F, 3) int64 vertex indices; winding already reversed for mirrored
    #                    objects; faces of zero area in object space are left out
    face_ids: np.ndarray  # (F,) int64 global face index in the original meshes
    #                       (objects in file order, faces in mesh order); increasing
    face_object: np.ndarray  # (F,) int32 index of the face's object
    vertex_object: np.ndarray  # (V,) int32 index of the vertex's object
    total_faces: int  # faces before zero-area ones were left out

    # --- materials, one row per object --------------------------------------
    color: np.ndarray  # (O, 3) Cd
    specular_color: np.ndarray  # (O, 3) Cs
    ka: np.ndarray  # (O,)
    kd: np.ndarray  # (O,)
    ks: np.ndarray  # (O,)
    shininess: np.ndarray  # (O,)
    two_sided: np.ndarray  # (O,) bool: cull = "none"

    # --- lights ----------------------------------------------------------------
    ambient: np.ndarray  # (3,) I_ambient
    dir_to_light: np.ndarray  # (Ld, 3) unit vectors towards each directional light (= normalize(-direction))
    dir_intensity: np.ndarray  # (Ld, 3)
    point_position: np.ndarray  # (Lp, 3) world
    point_intensity: np.ndarray  # (Lp, 3)
    point_attenuation: np.ndarray  # (Lp, 3) constant, linear, quadratic

    object_names: list = field(default_factory=list)  # for error messages
    notes: list = field(default_factory=list)  # what prepare decided for the user (framing, headlight), in words
    raster: str = "barycentric"  # "barycentric" | "scanline"
    rasterizer: str = "atomic"  # "atomic" | "tiled": how the visibility buffer is made
    interpolants: str = "weights"  # "weights" | "planes": how the shade pass evaluates the interpolated values
    backend: str = "compute"  # "compute" | "graphics"
    lighting: models.LightingModel = models.PHONG  # what is computed at a surface point
    arithmetic: str = "exact"  # "exact" | "fast" (polyshade.shading.modes.ARITHMETICS)

    @property
    def n_objects(self) -> int:
        return int(self.color.shape[0])

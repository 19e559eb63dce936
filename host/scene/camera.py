"""Look-at view and OpenGL-style projection matrices (4x4 float64).

The eye looks down its -z axis with +y up and +x to the right (right-handed).
Projections map eye space to clip space with z_ndc in [-1, 1]: a point is in
front of the near plane when ``z + w >= 0`` and before the far plane when
``w - z >= 0`` (docs/rasterization.md, section 1).
"""

from __future__ import annotations

import math

import numpy as np

from polyshade.errors import InputError


def _unit(v: np.ndarray) -> np.ndarray:
    scale = np.max(np.abs(v))
    m = v / scale
    return m / np.linalg.norm(m)


def view_matrix(eye, target, up, where: str = "camera") -> np.ndarray:
    """World -> eye space (4, 4) float64: the eye at the origin looking down -z.

    eye, target: (3,) world positions; up: (3,) world direction, need not be
    unit or perpendicular to the view direction. ``where`` prefixes error
    messages (e.g. ``"scene.toml: camera"``).
    """
    eye = np.asarray(eye, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    up = np.asarray(up, dtype=np.float64)
    forward = target - eye
    if not np.any(forward != 0.0):
        raise InputError(f"{where}.target: must differ from the eye position, got {target.tolist()}")
    if not np.any(up != 0.0):
        raise InputError(f"{where}.up: must not be zero")
    f = _unit(forward)
    s = np.cross(f, _unit(up))
    # a sine below 1e-12 leaves the side vector to rounding noise
    if np.linalg.norm(s) <= 1e-12:
        raise InputError(f"{where}.up: must not be parallel to the view direction (target - eye), got {up.tolist()}")
    s = _unit(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Eye -> clip (4, 4) float64, as gluPerspective.

    fov_y_deg: full vertical field of view in degrees; aspect = width / height;
    near, far: positive distances along -z (eye space units).
    """
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(height: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Eye -> clip (4, 4) float64, as glOrtho centred on the view axis.

    height: vertical extent in world units (horizontal: height * aspect);
    near, far: distances along -z (near may be zero or negative here).
    """
    half_h = height / 2.0
    half_w = half_h * aspect
    m = np.eye(4)
    m[0, 0] = 1.0 / half_w
    m[1, 1] = 1.0 / half_h
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m

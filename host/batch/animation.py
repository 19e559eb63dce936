"""A scene's ``[animation]`` evaluated frame by frame (docs/animation.md).

``frame_scene(scene, i)`` is the still scene of frame ``i``: every track's
value at that frame written into the scene, the camera turned by the orbit,
and the result validated like a scene file (a value out of range names the
frame and the key). ``interpolate(keys, frame, how)`` is one track's value.

Interpolation between keyframes (f0, v0) and (f1, v1), u = (f - f0) / (f1 - f0):

- ``linear``: v0 + u (v1 - v0);
- ``smooth``: the cubic Hermite curve through the keys with tangents
  (v[k+1] - v[k-1]) / (f[k+1] - f[k-1]) at inner keys (Catmull-Rom on the
  keys' own frame spacing) and 0 at the first and last (easing in and out);
  between two keys only it is v0 + (v1 - v0) u^2 (3 - 2u);
- ``step``: v0 held until f1.

Before the first key and after the last the end value is held. Integer
values (a primitive's subdivisions) are interpolated, then rounded half up;
text and true/false are always held (render.mode = "flat", then "phong").
"""

from __future__ import annotations

import math

import numpy as np

from polyshade.errors import InputError
from polyshade.scene.format import Scene


def interpolate(keys: list, frame: float, how: str = "linear"):
    """The value of a track with keyframes ``keys`` [(frame, value), ...] at ``frame``."""
    frames = [k[0] for k in keys]
    first = keys[0][1]
    if isinstance(first, (str, bool)):
        how = "step"
    if frame <= frames[0]:
        return first
    if frame >= frames[-1]:
        return keys[-1][1]
    k = max(i for i, f in enumerate(frames) if f <= frame)
    (f0, v0), (f1, v1) = keys[k], keys[k + 1]
    if how == "step":
        return v0
    u = (frame - f0) / (f1 - f0)
    a, b = np.asarray(v0, np.float64), np.asarray(v1, np.float64)
    if how == "linear":
        v = a + u * (b - a)
    else:
        m0 = _tangent(keys, k)
        m1 = _tangent(keys, k + 1)
        h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
        h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
        v = h00 * a + h10 * (f1 - f0) * m0 + h01 * b + h11 * (f1 - f0) * m1
    return _like(v, first)


def _tangent(keys, k):
    if k == 0 or k == len(keys) - 1:
        return np.zeros_like(np.asarray(keys[k][1], np.float64))
    (fa, va), (fb, vb) = keys[k - 1], keys[k + 1]
    return (np.asarray(vb, np.float64) - np.asarray(va, np.float64)) / (fb - fa)


def _like(v, example):
    if isinstance(example, int):
        return int(math.floor(float(v) + 0.5))
    if isinstance(example, (tuple, list)):
        return [float(x) for x in v]
    return float(v)


def frames(scene: Scene) -> int:
    """How many frames the scene has (1 without an [animation])."""
    return scene.animation.frames if scene.animation is not None else 1


def frame_scene(scene: Scene, i: int) -> Scene:
    """The still scene of frame ``i`` (no [animation]); the scene itself where it has none."""
    a = scene.animation
    if a is None:
        return scene
    if not 0 <= i < a.frames:
        raise InputError(f"{scene.source}: frame {i}: the animation has frames 0..{a.frames - 1}")
    d = scene.to_dict()
    del d["animation"]
    for t in a.track:
        _set(d, t.key, interpolate(t.keys, i, t.interpolation))
    if a.orbit:
        cam = d["camera"]
        angle = math.radians(a.orbit * i / a.frames)
        eye, target = np.asarray(cam["eye"], np.float64), np.asarray(cam["target"], np.float64)
        cam["eye"] = [float(x) for x in target + rotate(eye - target, np.asarray(cam["up"], np.float64), angle)]
    try:
        still = Scene.from_dict(d, scene.base_dir, source=f"{scene.source} frame {i}")
    except InputError as exc:
        raise InputError(str(exc)) from None
    return still


def rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """``v`` turned by ``angle`` radians about ``axis`` (right-handed; Rodrigues' formula)."""
    k = axis / np.linalg.norm(axis)
    return v * math.cos(angle) + np.cross(k, v) * math.sin(angle) + k * np.dot(k, v) * (1 - math.cos(angle))


def _set(d: dict, path: str, value) -> None:
    node, parts = d, path.split(".")
    for part in parts[:-1]:
        name, _, index = part.partition("[")
        node = node[name][int(index[:-1])] if index else node[name]
    name, _, index = parts[-1].partition("[")
    if index:
        node[name][int(index[:-1])] = value
    else:
        node[name] = value


def light_sweep(scene: Scene, frames: int = 24, degrees: float = 120.0) -> Scene:
    """``scene`` with an [animation] turning its first light ``degrees`` about the camera's up axis,
    from -degrees/2 to +degrees/2 (a point light about the camera's target): the highlight moves across
    the object. A scene with an [animation] of its own is returned as it is."""
    from polyshade.scene.format import Animation, Track

    if scene.animation is not None:
        return scene
    if not scene.lights:
        raise InputError(f"{scene.source}: --animate moves the first light; the scene has none")
    light, cam = scene.lights[0], scene.camera
    up = np.asarray(cam.up, np.float64)
    keys = []
    for i in range(frames):
        angle = math.radians(degrees * (i / max(1, frames - 1) - 0.5))
        if light.type == "directional":
            keys.append((i, [float(x) for x in rotate(np.asarray(light.direction, np.float64), up, angle)]))
        else:
            centre = np.asarray(cam.target, np.float64)
            p = centre + rotate(np.asarray(light.position, np.float64) - centre, up, angle)
            keys.append((i, [float(x) for x in p]))
    key = "light[0].direction" if light.type == "directional" else "light[0].position"
    return scene.replace(animation=Animation(frames=frames, fps=12.0, track=[Track(key=key, keys=keys)]))

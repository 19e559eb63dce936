"""Output templates: where each frame of a batch goes.

``-o 'out/{scene}_{mode}_{frame:04d}.png'`` is a Python format string over
the fields of a frame:

=============  ==========================================================
``scene``      the scene file's name without its folder and suffix ("demo")
``mode``       flat | gouraud | phong (| auto)
``frame``      the animation frame, 0 .. frames-1 (0 for a still scene)
``frames``     the number of frames of that scene
``index``      the frame's place in the whole batch, from 0
``precision``, ``interpolation``, ``raster``, ``backend``, ``lighting``
               the render settings (lighting: the model's name or file stem)
``width``, ``height``, ``samples``
=============  ==========================================================

Format specs work as in Python (``{frame:04d}``). A template naming an
unknown field, or mapping two frames of the batch to one path, is refused
before anything is rendered.
"""

from __future__ import annotations

import string
from pathlib import Path

from polyshade.errors import InputError

FIELDS = ("scene", "mode", "frame", "frames", "index", "precision", "interpolation", "raster", "backend", "lighting",
          "width", "height", "samples")


def fields_of(template: str, flag: str = "-o") -> set:
    """The field names a template uses (exit 2 on an unknown one or a malformed template)."""
    try:
        parsed = list(string.Formatter().parse(template))
    except ValueError as exc:
        raise InputError(f"{flag} {template}: not a valid template: {exc}") from None
    names = set()
    for _, name, _, _ in parsed:
        if name is None:
            continue
        base = name.split(".")[0].split("[")[0]
        if base not in FIELDS:
            raise InputError(f"{flag} {template}: unknown field {{{name}}} (fields: {', '.join(FIELDS)})")
        names.add(base)
    return names


def expand(template: str, values: list, flag: str = "-o") -> list:
    """The path of each frame (``values``: one dict of FIELDS each); two frames to one path is refused."""
    fields_of(template, flag)
    paths, seen = [], {}
    for v in values:
        try:
            path = Path(template.format(**v))
        except (ValueError, TypeError) as exc:
            raise InputError(f"{flag} {template}: cannot format {describe(v)}: {exc}") from None
        key = str(path.resolve()) if path.parent.exists() else str(path)
        if key in seen:
            raise InputError(f"{flag} {template}: {describe(seen[key])} and {describe(v)} would both be written to "
                             f"{path}; add the field(s) that tell them apart (e.g. {{mode}}, {{frame:04d}}, {{scene}})")
        seen[key] = v
        paths.append(path)
    return paths


def describe(v: dict) -> str:
    """A frame in words: 'demo phong frame 3'."""
    frame = f" frame {v['frame']}" if v.get("frames", 1) > 1 else ""
    return f"{v['scene']} {v['mode']}{frame}"

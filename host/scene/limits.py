"""Limits on what a scene may ask for, checked before the work (docs/limits.md).

A hostile or mistaken input is refused with one line and exit status 2
before it costs time or memory: a scene file that is too large or not a
regular file, TOML nested too deeply for the parser, a number whose square
or reciprocal square would leave float32's range on the GPU, a mesh file
or face count past the limits, and a scene whose estimated memory exceeds
what the machine has available (``MemAvailable`` of /proc/meminfo) or the
limit set by ``--max-memory`` / ``POLYSHADE_MAX_MEMORY``.

The memory estimate is deliberately simple and errs high: bytes per face,
per vertex and per output pixel, measured on lavapipe (where device memory
is host memory) with the command line's own copies included.
"""

from __future__ import annotations

import os
import re
import stat

from polyshade.errors import InputError
from polyshade.shading.modes import PAYLOAD_MAX_BYTES, PAYLOAD_MIN_PIXELS, PLANES_MAX_BYTES

MAX_SCENE_BYTES = 1 << 20  # a scene file: keys and numbers, never near a megabyte
MAX_TOML_DEPTH = 32  # nested arrays / inline tables in a scene file
# every number of a scene is 0 or of magnitude in [NUMBER_MIN, NUMBER_MAX]: its square and the
# square of its reciprocal stay inside float32's range (1.2e-38 .. 3.4e38) where the GPU computes
NUMBER_MAX = 1e18
NUMBER_MIN = 1e-18
# colours, intensities and material coefficients: products of three stay under NUMBER_MAX
PHOTOMETRIC_MAX = 1e6
WORLD_MAX = 1e18  # a world-space coordinate after the object's transform
MAX_MESH_BYTES = 2 << 30  # one mesh file
MAX_FACES = 100_000_000  # triangles of a scene, all objects together

# the memory estimate: bytes of host + lavapipe memory per triangle (its vertices included: a
# closed mesh has about half as many vertices as faces), per output pixel and per mesh-file byte
BYTES_PER_FACE = 450
BYTES_PER_PIXEL = 200  # a pixel of the band being drawn: device buffers, readback and the frame
# Images past one band are drawn band by band (a band's colour fits one 128 MiB storage
# buffer: 8,388,608 pixels of 16 bytes); their other pixels cost only what the finished frame
# holds (float colour, 8-bit image, visibility, depth).
BAND_PIXELS = 1 << 23
BYTES_PER_HELD_PIXEL = 32
BYTES_PER_FILE_BYTE = 12
BASE_BYTES = 200 << 20  # the process, the Vulkan driver and the shader compiler
# the per-triangle shade payload (polyshade.render.plan payload_for): made by default only where
# the image has PAYLOAD_MIN_PIXELS pixels a triangle, so for at most pixels / PAYLOAD_MIN_PIXELS
# triangles, PAYLOAD_MAX_BYTES each; with interpolants = "planes" for every triangle,
# PLANES_MAX_BYTES each

_max_memory: int | None = None  # set by --max-memory (bytes)


def set_max_memory(limit) -> None:
    """The memory a scene may need at most (bytes, or text such as "2G"), None: what is available."""
    global _max_memory
    _max_memory = None if limit is None else parse_size(limit, "--max-memory")


def parse_size(text, what: str) -> int:
    """Bytes from an integer or text such as 512M, 2G, 1.5GiB (exit 2 on anything else)."""
    if isinstance(text, int) and not isinstance(text, bool):
        value = text
    else:
        m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]+)?)\s*([kKmMgGtT]?)(i?[bB])?\s*", str(text))
        if not m:
            raise InputError(f"{what} {text}: expected a size such as 512M or 2G")
        value = int(float(m.group(1)) * 1024 ** " kmgt".index(m.group(2).lower() or " "))
    if value <= 0:
        raise InputError(f"{what} {text}: must be more than 0 bytes")
    return value


def memory_limit() -> tuple[int | None, str]:
    """(bytes a scene may need, where that figure comes from); (None, ...) where nothing is known."""
    env = os.environ.get("POLYSHADE_MAX_MEMORY")
    limit, source = _max_memory, "--max-memory"
    if limit is None and env:
        limit, source = parse_size(env, "POLYSHADE_MAX_MEMORY"), "POLYSHADE_MAX_MEMORY"
    available = _mem_available()
    if available is not None and (limit is None or available < limit):
        return available, "available memory (MemAvailable)"
    return limit, source


def _mem_available() -> int | None:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def gib(n: float) -> str:
    return f"{n / (1 << 30):.3g} GiB" if n >= 1 << 30 else f"{n / (1 << 20):.3g} MiB"


# -- files ----------------------------------------------------------------------------


def read_limited(path, what: str, limit: int, kind: str = "file") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (InputError naming ``what`` otherwise).

    A device (/dev/zero), pipe or folder is refused before reading, and a
    file growing past the limit while it is read is refused too.
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{what}: {kind} not found") from None
    except OSError as e:
        raise InputError(f"{what}: cannot read: {e.strerror or e}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{what}: is a directory, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{what}: not a regular file (a device or pipe)")
    if st.st_size > limit:
        raise InputError(f"{what}: {gib(st.st_size)}, more than the limit of {gib(limit)}")
    try:
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as e:
        raise InputError(f"{what}: cannot read: {e.strerror or e}") from None
    if len(data) > limit:
        raise InputError(f"{what}: more than the limit of {gib(limit)}")
    return data


def toml_depth(text: str, limit: int = MAX_TOML_DEPTH) -> tuple[int, int]:
    """(depth, line) of the first place TOML text nests arrays / inline tables past ``limit``; (0, 0) if none.

    A scan of the brackets outside strings and comments, before the parser
    (whose recursion a deeply nested value would exhaust). Table headers
    count too ([[a]] is 2), which only ever makes the count higher.
    """
    specials = re.compile(r"\"\"\"|'''|[\"'#\[\]{}\n\\]")
    depth, line, state = 0, 1, None  # state: None, '"', "'", '"""', "'''", '#'
    skip = -1
    for m in specials.finditer(text):
        tok, at = m.group(), m.start()
        if at < skip:
            continue
        if tok == "\n":
            line += 1
            if state in ('"', "'", "#"):
                state = None
            continue
        if state == "#":
            continue
        if state is None:
            if tok in ('"', "'", '"""', "'''"):
                state = tok
            elif tok == "#":
                state = "#"
            elif tok in "[{":
                depth += 1
                if depth > limit:
                    return depth, line
            elif tok in "]}":
                depth -= 1
            continue
        # inside a string
        if tok == "\\" and state in ('"', '"""'):
            skip = at + 2  # the escaped character is not a quote
        elif tok == state:
            state = None
    return 0, 0


# -- numbers ----------------------------------------------------------------------------


def number_problem(x: float, photometric: bool = False) -> str | None:
    """Why ``x`` cannot go to the GPU, or None."""
    top = PHOTOMETRIC_MAX if photometric else NUMBER_MAX
    if abs(x) > top:
        return (f"must be at most {top:g} in magnitude ({'a colour, intensity or coefficient' if photometric else 'its'}"
                f"{' whose products' if photometric else ' square'} must stay in float32 range), got {x!r}")
    if x != 0 and abs(x) < NUMBER_MIN:
        return f"must be 0 or at least {NUMBER_MIN:g} in magnitude (float32 loses it), got {x!r}"
    return None


# -- memory ---------------------------------------------------------------------------


def primitive_faces(name: str, p: dict) -> int:
    """An upper bound of the triangles a primitive's parameters make (before it is made)."""
    if name == "icosphere":
        return 20 * 4 ** int(p.get("subdivisions", 3))
    if name == "uv_sphere":  # trimesh rounds both counts up to even numbers and doubles the segments
        rings, segments = int(p.get("rings", 16)), int(p.get("segments", 32))
        return 2 * (rings + rings % 2) * 2 * (segments + segments % 2)
    if name == "cylinder":
        return 4 * int(p.get("sections", 32))
    if name == "torus":
        return 2 * int(p.get("major_sections", 32)) * int(p.get("minor_sections", 16))
    if name == "box":
        return 12
    return 2


def check_memory(source: str, faces: int, file_bytes: int, pixels: int, images: int = 1,
                 planes: bool = False) -> int:
    """Refuse (InputError with the estimate) a scene that would need more memory than the limit; the estimate.

    ``faces``: triangles of the primitives (upper bounds), ``file_bytes``:
    bytes of its mesh files, ``pixels``: output pixels (width x height),
    ``images``: frames held at once (the demo's three modes); ``planes``: interpolants = "planes"
    (a payload for every triangle).
    """
    if faces > MAX_FACES:
        raise InputError(f"{source}: the scene asks for {faces:,} triangles, more than the limit of {MAX_FACES:,}")
    held = pixels * images
    pixel_bytes = BYTES_PER_PIXEL * min(held, BAND_PIXELS) + BYTES_PER_HELD_PIXEL * max(0, held - BAND_PIXELS)
    payload_bytes = PAYLOAD_MAX_BYTES * min(faces, pixels // PAYLOAD_MIN_PIXELS) if faces else 0
    if planes:  # the planes' payload is made whatever the triangles' size
        payload_bytes = PLANES_MAX_BYTES * faces
    need = BASE_BYTES + BYTES_PER_FACE * faces + payload_bytes + BYTES_PER_FILE_BYTE * file_bytes + pixel_bytes
    limit, where = memory_limit()
    if limit is not None and need > limit:
        parts = [f"{faces:,} triangles {gib(BYTES_PER_FACE * faces + payload_bytes)}"] if faces else []
        if file_bytes:
            parts.append(f"mesh files {gib(BYTES_PER_FILE_BYTE * file_bytes)}")
        parts.append(f"{held:,} pixels {gib(pixel_bytes)}")
        hint = "" if where.startswith("available") else " or set a higher --max-memory"
        raise InputError(f"{source}: needs about {gib(need)} of memory ({', '.join(parts)}), more than the "
                         f"{gib(limit)} of {where}; lower the sizes{hint}")
    return need

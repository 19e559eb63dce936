"""Where the materials' (binding 7) and lights' (binding 8) rows are bound: the rule both backends follow.

Every lane of the compute backend's vertex, facet and shade passes, and
every invocation of the graphics backend's vertex and fragment shaders,
reads these rows, nearly always at the same address. On lavapipe a
storage-buffer read is a loop of scalar loads and a uniform-buffer read one
load, 13x cheaper in a lane's loop (glsl/bench/uload.comp, timed by
bench/uniform_reads.py). So where both arrays fit the device's
uniform-buffer range they are uniform buffers
(glsl/shade/lights.glsl UNIFORM_ROWS, its arrays declared UNIFORM_ROWS_MAX
rows long); where either is larger (a scene of thousands of lights or
objects) both stay storage buffers. ``shader_defines={"POLYSHADE_UNIFORM_ROWS": 0}``
forces storage buffers.
"""

from __future__ import annotations

import numpy as np

SWITCH = "POLYSHADE_UNIFORM_ROWS"
# the declared arrays never pass 64 KiB, whatever larger range a device reports
# (lavapipe's is 65,536 bytes; the Vulkan minimum 16,384)
MAX_BYTES = 65536


def row_bytes(precision: str) -> int:
    """Bytes of one row as lights.glsl declares it: a dvec4 (fp64) or a vec4."""
    return 32 if precision == "fp64" else 16


def rows_max(info, precision: str) -> int:
    """The rows a uniform array of lights.glsl is declared with: as many as the device's range allows."""
    return min(info.max_uniform_buffer_range, MAX_BYTES) // row_bytes(precision)


def uniform_rows_defines(info, precision: str, arrays, shader_defines: dict) -> dict:
    """The defines that make lights.glsl read ``arrays`` (the rows: material_rows, light_rows) from
    uniform buffers, ``{"UNIFORM_ROWS": 1, "UNIFORM_ROWS_MAX": n}``, where every array fits ``n``
    rows of device ``info``'s range and the switch is not off; ``{}`` where they stay storage buffers."""
    if not int(shader_defines.get(SWITCH, 1)):
        return {}
    n = rows_max(info, precision)
    if any(np.asarray(a).size // 4 > n for a in arrays):  # rows of 4 components
        return {}
    return {"UNIFORM_ROWS": 1, "UNIFORM_ROWS_MAX": n}

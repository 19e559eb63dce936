"""host/layouts.py mirrors glsl/include/layouts.glsl byte for byte.

The offsets on the GLSL side are read from the compiler itself: the SPIR-V
that glslangValidator makes for a shader using every struct carries an
Offset decoration per member and an ArrayStride per array.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from polyshade.gpu import layouts as L
from polyshade.gpu.shaders import GLSL_DIR, INCLUDE_DIR


def spirv_text(shader: str) -> str:
    exe = shutil.which("glslangValidator")
    out = subprocess.run([exe, "-V", "--target-env", "vulkan1.2", "-S", "comp", f"-I{INCLUDE_DIR}",
                          f"-I{GLSL_DIR / 'shade'}", "-H", "-o", "/dev/null", str(GLSL_DIR / shader)],
                         capture_output=True, text=True, check=True)
    return out.stdout


def member_offsets(text: str, struct: str) -> dict:
    ids = re.findall(rf"Name (\d+)\s+\"{struct}\"", text)
    assert ids, f"{struct} not in the SPIR-V"
    # a struct used both in a buffer and as a function's value is two SPIR-V types of that name:
    # the one with Offset decorations is the buffer's
    for sid in ids:
        names = dict(re.findall(rf"MemberName {sid}\({struct}\) (\d+)\s+\"(\w+)\"", text))
        offsets = dict(re.findall(rf"MemberDecorate {sid}\({struct}\) (\d+) Offset (\d+)", text))
        if offsets:
            return {names[i]: int(offsets[i]) for i in names}
    raise AssertionError(f"{struct} has no Offset decorations in the SPIR-V")


def array_stride_of(text: str, struct: str) -> int:
    # the runtime array type whose element is the struct, and its stride
    m = re.search(rf"(\d+):\s+TypeRuntimeArray \d+\({struct}\)", text)
    assert m, f"no runtime array of {struct}"
    return int(re.search(rf"Decorate {m.group(1)} ArrayStride (\d+)", text).group(1))


@pytest.mark.parametrize("struct, dtype, renames", [
    ("FrameData", L.FRAME, {"clip_from_eye": "clip_from_eye_columns"}),
    ("Piece", L.PIECE, {}),
    ("Counters", L.COUNTERS, {}),
])
def test_struct_offsets_agree(struct, dtype, renames):
    text = spirv_text("passes/raster_large.comp") + spirv_text("passes/setup.comp")
    glsl = member_offsets(text, struct)
    glsl = {renames.get(k, k): v for k, v in glsl.items()}
    host = {name: dtype.fields[name][1] for name in dtype.names}
    assert glsl == host


def test_piece_array_stride():
    text = spirv_text("passes/raster_large.comp")
    assert array_stride_of(text, "Piece") == L.PIECE.itemsize == 96


def test_push_constants_agree():
    text = spirv_text("passes/raster_large.comp")
    glsl = member_offsets(text, "Push")
    assert glsl == {name: L.PUSH.fields[name][1] for name in L.PUSH.names}
    assert L.PUSH.itemsize == 20  # five 4-byte members


def test_counters_dispatch_offset():
    assert L.COUNTERS.fields["dispatch"][1] == L.COUNTERS_DISPATCH_OFFSET

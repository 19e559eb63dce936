"""Image files: 8- and 16-bit PNG, and float EXR (through the OpenEXR bindings).

    write_png(path, rgb_uint8_or_uint16)      (H, W, 3) uint8 or uint16
    write_exr(path, {"RGB": (H, W, 3) float32, "Z": (H, W) float32, "id": (H, W) uint32, ...})
    png_bytes(...), exr_bytes(...), npy_bytes(array): the same files' bytes, for polyshade.files.publish_all

Every file is written by polyshade.files.publish (a temporary beside the
target, then its name taken: never half a file, never an existing file
replaced without ``force``).

EXR keeps float32 as it is (linear, NaN and inf included); pypng writes the
16-bit PNG that Pillow cannot. Both are small, well-kept libraries.
"""

from __future__ import annotations

import io

import numpy as np

from polyshade.files import publish

FORMATS = {".png": "PNG", ".exr": "OpenEXR"}


def png_bytes(pixels: np.ndarray) -> bytes:
    """(H, W, 3) uint8 or uint16 RGB as the bytes of a PNG of that bit depth."""
    pixels = np.ascontiguousarray(pixels)
    buf = io.BytesIO()
    if pixels.dtype == np.uint8:
        from PIL import Image

        Image.fromarray(pixels, "RGB").save(buf, format="PNG")
        return buf.getvalue()
    import png

    H, W, _ = pixels.shape
    writer = png.Writer(width=W, height=H, greyscale=False, bitdepth=16)
    writer.write(buf, pixels.reshape(H, W * 3).astype(">u2"))
    return buf.getvalue()


def exr_bytes(channels: dict) -> bytes:
    """Float32 (or uint32) channels as the bytes of one EXR file, ZIP-compressed; keys are channel names
    ("RGB" for a 3-vector)."""
    import OpenEXR

    data = {}
    for name, a in channels.items():
        a = np.ascontiguousarray(a)
        data[name] = a.astype(np.uint32) if np.issubdtype(a.dtype, np.integer) else a.astype(np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    buf = io.BytesIO()
    with OpenEXR.File(header, data) as f:
        f.write(buf)
    return buf.getvalue()


def npy_bytes(array: np.ndarray) -> bytes:
    """The bytes of a .npy file holding ``array`` (numpy's own format, no pickles)."""
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array), allow_pickle=False)
    return buf.getvalue()


def write_png(path, pixels: np.ndarray, *, force: bool = False, flag: str = ""):
    """(H, W, 3) uint8 or uint16 RGB to a PNG of that bit depth, through publish; the path written."""
    return publish(path, png_bytes(pixels), force=force, flag=flag)


def write_exr(path, channels: dict, *, force: bool = False, flag: str = ""):
    """Float32 (or uint32) channels to one EXR file (exr_bytes), through publish; the path written."""
    return publish(path, exr_bytes(channels), force=force, flag=flag)


def quantize16(color: np.ndarray, srgb: bool) -> np.ndarray:
    """(H, W, 3) uint16 floor(65535 c + 0.5) of the clamped colours (after sRGB encoding if asked)."""
    from polyshade.render.frame import srgb_encode

    c = np.clip(np.asarray(color, np.float64), 0.0, 1.0)
    if srgb:
        c = srgb_encode(c)
    return np.floor(65535.0 * c + 0.5).astype(np.uint16)

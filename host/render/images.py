"""Image files: 8- and 16-bit PNG, and float EXR (through the OpenEXR bindings).

    write_png(path, rgb_uint8_or_uint16)      (H, W, 3) uint8 or uint16
    write_exr(path, {"RGB": (H, W, 3) float32, "Z": (H, W) float32, "id": (H, W) uint32, ...})

EXR keeps float32 as it is (linear, NaN and inf included); pypng writes the
16-bit PNG that Pillow cannot. Both are small, well-kept libraries.
"""

from __future__ import annotations

import numpy as np

FORMATS = {".png": "PNG", ".exr": "OpenEXR"}


def write_png(path, pixels: np.ndarray) -> None:
    """(H, W, 3) uint8 or uint16 RGB to a PNG of that bit depth."""
    pixels = np.ascontiguousarray(pixels)
    if pixels.dtype == np.uint8:
        from PIL import Image

        Image.fromarray(pixels, "RGB").save(path)
        return
    import png

    H, W, _ = pixels.shape
    writer = png.Writer(width=W, height=H, greyscale=False, bitdepth=16)
    with open(path, "wb") as f:
        writer.write(f, pixels.reshape(H, W * 3).astype(">u2"))


def write_exr(path, channels: dict) -> None:
    """Float32 (or uint32) channels to one EXR file, ZIP-compressed; keys are channel names ("RGB" for a 3-vector)."""
    import OpenEXR

    data = {}
    for name, a in channels.items():
        a = np.ascontiguousarray(a)
        data[name] = a.astype(np.uint32) if np.issubdtype(a.dtype, np.integer) else a.astype(np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, data) as f:
        f.write(str(path))


def quantize16(color: np.ndarray, srgb: bool) -> np.ndarray:
    """(H, W, 3) uint16 floor(65535 c + 0.5) of the clamped colours (after sRGB encoding if asked)."""
    from polyshade.render.frame import srgb_encode

    c = np.clip(np.asarray(color, np.float64), 0.0, 1.0)
    if srgb:
        c = srgb_encode(c)
    return np.floor(65535.0 * c + 0.5).astype(np.uint16)

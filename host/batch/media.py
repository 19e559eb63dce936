"""Frames to an animated GIF (Pillow) or an MP4 (H.264 through imageio-ffmpeg's own ffmpeg binary).

Both return the file's bytes, for polyshade.files.publish to write.
"""

from __future__ import annotations

import io
import os
import tempfile

import numpy as np

MOVIES = (".gif", ".mp4")


def gif(frames: list, fps: float) -> bytes:
    """(H, W, 3) uint8 frames as a looping GIF; each frame's own 256-colour palette (Pillow's median cut)."""
    from PIL import Image

    images = [Image.fromarray(np.ascontiguousarray(f), "RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                                                        dither=Image.Dither.NONE) for f in frames]
    buf = io.BytesIO()
    # GIF delays are in hundredths of a second
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=max(20, round(1000 / fps)),
                   loop=0, optimize=True, disposal=1)
    return buf.getvalue()


def mp4(frames: list, fps: float) -> bytes:
    """(H, W, 3) uint8 frames as H.264 in MP4 (yuv420p; an odd size is padded by one black row or column)."""
    import imageio_ffmpeg

    H, W, _ = frames[0].shape
    h2, w2 = H + H % 2, W + W % 2
    with tempfile.TemporaryDirectory(prefix="polyshade-mp4-") as tmp:
        path = os.path.join(tmp, "movie.mp4")
        writer = imageio_ffmpeg.write_frames(path, (w2, h2), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                             macro_block_size=1, quality=None, ffmpeg_log_level="error",
                                             output_params=["-crf", "18", "-movflags", "+faststart"])
        writer.send(None)
        for f in frames:
            if (h2, w2) != (H, W):
                f = np.pad(f, ((0, h2 - H), (0, w2 - W), (0, 0)))
            writer.send(np.ascontiguousarray(f, np.uint8).tobytes())
        writer.close()
        with open(path, "rb") as fh:
            return fh.read()


def encode(suffix: str, frames: list, fps: float) -> bytes:
    return gif(frames, fps) if suffix == ".gif" else mp4(frames, fps)


def decode_png(data: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        return np.asarray(im.convert("RGB"))

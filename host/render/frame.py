"""A rendered frame: linear colours, the 8-bit image, visibility and timings."""

from __future__ import annotations

import numpy as np


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 encoding of linear values in [0, 1] (float64 result)."""
    c = np.asarray(linear, dtype=np.float64)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(np.maximum(c, 0.0031308), 1 / 2.4) - 0.055)


def quantize(color: np.ndarray, srgb: bool) -> np.ndarray:
    """floor(255 c + 0.5) of clamped colours, after sRGB encoding if asked; uint8."""
    c = np.clip(np.asarray(color, dtype=np.float64), 0.0, 1.0)
    if srgb:
        c = srgb_encode(c)
    return np.floor(255.0 * c + 0.5).astype(np.uint8)


def quantize_thresholds(srgb: bool) -> np.ndarray:
    """(256,) float32: entry k (1..255) is the smallest float32 colour ``quantize`` turns into k or more.

    ``quantize`` is monotone, so the 8-bit code of any float32 c is the
    number of entries 1..255 at or below it: the GPU's sRGB 8-bit output
    settles its float32 estimate against the two entries around it and so
    gives exactly the host's codes. Found by bisection over the bit
    patterns of the float32 values in [0, 1], whose order is that of the
    values.
    """
    k = np.arange(1, 256)
    lo = np.zeros(255, np.int64)  # quantize(0.0) = 0 < k
    hi = np.full(255, np.float32(1.0).view(np.int32), np.int64)  # quantize(1.0) = 255 >= k
    while np.any(hi - lo > 1):
        mid = (lo + hi) // 2
        up = quantize(mid.astype(np.int32).view(np.float32), srgb) >= k
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    out = np.zeros(256, np.float32)
    out[1:] = hi.astype(np.int32).view(np.float32)
    return out


class Frame:
    """One rendered image.

    color: (H, W, 3) float32 linear colours clamped to [0, 1], the background
    where nothing was drawn. visibility: (H, W) int64 global triangle index
    (objects in file order, faces in mesh order), -1 for background; built
    from the raw visibility keys on first use. image: (H, W, 3) uint8, made
    on first use. timings: GPU milliseconds per pass (timestamp queries),
    summed over bands. wall_ms: host wall-clock time of the render call.
    """

    def __init__(self, color, visibility=None, srgb=False, timings=None, wall_ms=0.0, bands=1, auto=None,
                 *, keys=None, to_ids=None, chunks=1, image=None):
        self.color = color
        self._visibility = visibility
        self._keys, self._to_ids = keys, to_ids
        self.srgb = srgb
        self.timings = dict(timings or {})
        self.wall_ms = wall_ms
        self.bands = bands
        self.chunks = chunks  # chunks of faces the scene was drawn in (polyshade.render.chunks)
        self.auto = auto  # mode = "auto": the AutoChoice made (polyshade.science.auto)
        self._image = image  # given: the 8-bit output of the GPU (then color is None)
        # set by Renderer.render: host ms from submit to fence, and ms copying out of the mapped buffers
        self.submit_ms = self.readback_ms = None
        self.prep = None  # set by Renderer.render: the Prepared scene drawn (read only)

    @property
    def notes(self) -> list:
        """What was decided for the user while preparing the scene (framing, headlight), in words."""
        return list(self.prep.notes) if self.prep is not None else []

    def objects_seen(self) -> list:
        """Indices of the scene's objects that drew at least one pixel (objects in file order)."""
        ids = np.unique(self.visibility)
        ids = ids[ids >= 0]
        p = self.prep
        rows = np.searchsorted(p.face_ids, ids)  # face_ids is increasing
        return sorted(set(int(o) for o in p.face_object[rows]))

    @property
    def visibility(self) -> np.ndarray:
        if self._visibility is None and self._to_ids is None:
            from polyshade.errors import PolyshadeError

            raise PolyshadeError("visibility: not read back (this frame was rendered with output rgba8)")
        if self._visibility is None:
            self._visibility = self._to_ids(self._keys)
            self._keys = self._to_ids = None
        return self._visibility

    @property
    def image(self) -> np.ndarray:
        """(H, W, 3) uint8, quantized as docs/scene-format.md says."""
        if self._image is None:
            self._image = quantize(self.color, self.srgb)
        return self._image

    @property
    def height(self) -> int:
        return int(self._pixels.shape[0])

    @property
    def width(self) -> int:
        return int(self._pixels.shape[1])

    @property
    def _pixels(self) -> np.ndarray:
        # the float colours, or for output rgba8 the 8-bit image
        return self.color if self.color is not None else self._image

    @property
    def gpu_ms(self) -> float:
        return float(sum(self.timings.values()))

    def __repr__(self):
        return f"Frame({self.width}x{self.height}, {self.gpu_ms:.2f} ms GPU, {self.wall_ms:.2f} ms wall)"

    def save(self, path, raw=None):
        """Write the 8-bit RGB PNG to ``path`` (and the float32 colours to ``raw`` .npy)."""
        from PIL import Image

        Image.fromarray(np.ascontiguousarray(self.image), "RGB").save(path)
        if raw is not None:
            if self.color is None:
                from polyshade.errors import PolyshadeError

                raise PolyshadeError("raw: no float colours (this frame was rendered with output rgba8)")
            np.save(raw, np.ascontiguousarray(self.color, dtype=np.float32))

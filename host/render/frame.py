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
    summed over bands. wall_ms: host wall-clock time of the render call,
    less compile_ms: the first render of a scene's shader compilation and
    pipeline creation, reported apart.
    """

    def __init__(self, color, visibility=None, srgb=False, timings=None, wall_ms=0.0, bands=1, auto=None,
                 *, keys=None, to_ids=None, chunks=1, image=None, compile_ms=0.0, depth=None):
        self.color = color
        self._visibility = visibility
        self._keys, self._to_ids = keys, to_ids
        self._depth = depth  # given where there are no keys (a supersampled frame: its central samples')
        self.srgb = srgb
        self.timings = dict(timings or {})
        self.wall_ms = wall_ms
        # the scene's first render: ms making its pipelines and compiling its shaders (not in timings
        # or wall_ms); 0 for a scene rendered before
        self.compile_ms = compile_ms
        self.bands = bands
        self.chunks = chunks  # chunks of faces the scene was drawn in (polyshade.render.chunks)
        self.auto = auto  # mode = "auto": the AutoChoice made (polyshade.science.auto)
        self._image = image  # given: the 8-bit output of the GPU (then color is None)
        # set by Renderer.render: host ms from submit to fence, and ms copying out of the mapped buffers
        self.submit_ms = self.readback_ms = None
        self.prep = None  # set by Renderer.render: the Prepared scene drawn (read only)
        self.samples = 1  # k of k x k supersampling (render.samples)
        self.coverage = None  # supersampled: (H, W) share of each pixel's samples that drew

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
            self._to_ids = None
        return self._visibility

    # -- more outputs, made on the host from the visibility and the prepared scene -------------

    @property
    def depth(self) -> np.ndarray:
        """(H, W) float32: the depth in [0, 1] that visibility compared (z_ndc / 2 + 1/2), inf for background.

        The very value the GPU stored in the visibility key (float32).
        """
        if self._depth is not None:
            return self._depth
        if self._keys is None:
            from polyshade.errors import PolyshadeError

            raise PolyshadeError("depth: not read back (this frame was rendered with output rgba8)")
        bits = (self._keys >> np.uint64(32)).astype(np.uint32)
        d = bits.view(np.float32).copy()
        d[self.visibility < 0] = np.inf
        return d

    def _surface(self):
        """World position P, interpolated normal N (as the shading sees it) and face normal, per covered pixel."""
        if getattr(self, "_surface_cache", None) is None:
            self._surface_cache = surface_at_pixels(self.prep, self.visibility)
        return self._surface_cache

    @property
    def position(self) -> np.ndarray:
        """(H, W, 3) float64 world-space point of the visible surface at each pixel centre, NaN for background.

        The pixel-centre ray cut with the visible triangle's plane, in float64.
        """
        return self._surface()[0]

    @property
    def distance(self) -> np.ndarray:
        """(H, W) float64 distance from the eye to ``position`` (world units), inf for background."""
        d = np.linalg.norm(self.position - np.asarray(self.prep.eye, np.float64), axis=-1)
        return np.where(np.isnan(d), np.inf, d)

    @property
    def normal(self) -> np.ndarray:
        """(H, W, 3) float64 unit world-space shading normal per pixel, NaN for background.

        Phong and Gouraud: the vertex normals interpolated at ``position``
        (perspective-correct) and renormalized, the face normal where that is
        shorter than 1e-6; flat: the face normal. Turned to the camera's side
        on a two-sided back face, as the lighting sees it.
        """
        return self._surface()[1]

    def _repr_png_(self) -> bytes:
        """The 8-bit image as PNG bytes, so that a notebook shows the frame."""
        import io

        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(np.ascontiguousarray(self.image), "RGB").save(buf, format="PNG")
        return buf.getvalue()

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

    def save(self, path, raw=None, *, force: bool = False) -> list:
        """Write the 8-bit RGB PNG to ``path`` (and the float32 colours to ``raw`` .npy); the paths written.

        Both go through polyshade.files.publish_all: written whole or not at
        all, and an existing file is kept (OutputError) unless ``force``.
        """
        import io

        from polyshade.files import publish_all

        items = [(path, self._repr_png_(), "")]
        if raw is not None:
            if self.color is None:
                from polyshade.errors import PolyshadeError

                raise PolyshadeError("raw: no float colours (this frame was rendered with output rgba8)")
            if not str(raw).lower().endswith(".npy"):
                from polyshade.errors import InputError

                raise InputError(f"raw {raw}: name the file .npy (the path written is the path given)")
            buf = io.BytesIO()
            np.save(buf, np.ascontiguousarray(self.color, dtype=np.float32), allow_pickle=False)
            items.append((raw, buf.getvalue(), ""))
        return publish_all(items, force=force)


def surface_at_pixels(prep, ids: np.ndarray):
    """(position (H, W, 3), normal (H, W, 3)) of the visible surface at each pixel centre; NaN for background.

    ``ids``: (H, W) global face ids (Frame.visibility). The ray through the
    pixel centre is cut with the triangle's plane in float64; the normal is
    the mode's shading normal (module docstring of Frame.normal).
    """
    from polyshade.shading.modes import MODES

    H, W = ids.shape
    position = np.full((H, W, 3), np.nan)
    normal = np.full((H, W, 3), np.nan)
    pix = np.nonzero(ids.reshape(-1) >= 0)[0]
    if not len(pix):
        return position, normal
    rows = np.searchsorted(prep.face_ids, ids.reshape(-1)[pix])  # face_ids is increasing
    tri = prep.faces[rows]
    v0, v1, v2 = (prep.positions[tri[:, k]] for k in range(3))
    # the pixel-centre ray in world space, through the inverse of projection @ view
    inv = np.linalg.inv(prep.projection @ prep.view)
    x = 2.0 * ((pix % W) + 0.5) / W - 1.0
    y = 1.0 - 2.0 * ((pix // W) + 0.5) / H

    def unproject(z):
        h = np.stack([x, y, np.full_like(x, z), np.ones_like(x)], axis=1) @ inv.T
        return h[:, :3] / h[:, 3:4]

    near, far = unproject(-1.0), unproject(1.0)
    d = far - near
    n = np.cross(v1 - v0, v2 - v0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("kc,kc->k", n, v0 - near) / np.einsum("kc,kc->k", n, d)
        P = near + t[:, None] * d
        # barycentrics of P in the triangle (areas against the face normal)
        nn = np.einsum("kc,kc->k", n, n)
        b1 = np.einsum("kc,kc->k", np.cross(P - v0, v2 - v0), n) / nn
        b2 = np.einsum("kc,kc->k", np.cross(v1 - v0, P - v0), n) / nn
    b0 = 1.0 - b1 - b2
    face_n = n / np.sqrt(nn)[:, None]
    if MODES[prep.mode].light_at == "facet":
        N = face_n
    else:
        N = (b0[:, None] * prep.normals[tri[:, 0]] + b1[:, None] * prep.normals[tri[:, 1]]
             + b2[:, None] * prep.normals[tri[:, 2]])
        length = np.linalg.norm(N, axis=1, keepdims=True)
        N = np.where(length < 1e-6, face_n, N / np.where(length < 1e-6, 1.0, length))
    # a two-sided back face is lit from the camera's side: the normal turns with it
    toward_eye = (np.asarray(prep.eye, np.float64) - P) if not prep.orthographic else np.asarray(prep.view_vector)
    back = np.einsum("kc,kc->k", face_n, np.broadcast_to(toward_eye, P.shape)) < 0
    N = np.where(back[:, None], -N, N)
    position.reshape(-1, 3)[pix] = P
    normal.reshape(-1, 3)[pix] = N
    return position, normal

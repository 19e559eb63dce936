"""The Backend protocol: one scene made ready on the device, as the Renderer drives it.

Both backends implement it in full: ``polyshade.render.compute.ComputeScene``
(polyshade's compute passes) and ``polyshade.render.graphics.GraphicsScene``
(lavapipe's own vertex and fragment pipeline). The Renderer and every
measurement (bench, tradeoff, metrics, tests) use only what is named here.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from polyshade.scene.prepared import Prepared

# the buffers filled from the host (scene data); the others are written by the GPU
UPLOADED = ("frame", "faces", "positions", "shade_positions", "normals", "materials", "lights")


@runtime_checkable
class Backend(Protocol):
    prep: Prepared  # the scene as drawn (mode, precision, size, lighting model)
    bands: list  # [(y0, rows)], top to bottom: the image is drawn band by band
    output: str  # "float" (colour and visibility keys read back) or "rgba8" (the packed 8-bit image only)
    chunks: int  # runs of faces drawn with buffers of their own (1 unless the scene passes a buffer limit)
    submit_ms: float  # host milliseconds from submit to fence, of the last run_band
    copy_ms: float  # host milliseconds copying the last band out of the mapped buffers

    def run_band(self, band: int, rgba_out: np.ndarray | None = None, keys_out: np.ndarray | None = None):
        """Render band ``band``: (y0, colour (rows, W, 3), keys (rows, W) uint64 or None, GPU ms per pass).

        ``rgba_out`` (rows, W, 4) and ``keys_out`` (rows, W), where given,
        receive the band directly and views of them are returned.
        """

    def triangle_ids(self, keys: np.ndarray) -> np.ndarray:
        """Scene-wide face index per pixel (Prepared.face_ids) from visibility keys; -1 for background."""

    @property
    def pass_names(self) -> list:
        """The passes a frame runs, in order (compute: vertex, facet, ... shade; graphics: its pipelines)."""

    @property
    def compiled(self) -> bool:
        """Whether every pipeline it runs was made and run already, for another scene of the same variant
        (its first submit then compiles nothing, and needs no warm-up)."""

    @property
    def buffer_sizes(self) -> dict:
        """Every device buffer this scene holds, by name, in bytes (chunks' buffers summed)."""

    @property
    def uploaded_bytes(self) -> int:
        """Bytes the host wrote into device buffers (scene data; a buffer bound twice counted once)."""

    @property
    def allocated_bytes(self) -> int:
        """Bytes of every device buffer and image this scene holds."""

    def destroy(self) -> None:
        """Free every handle, in reverse order of creation; idempotent."""

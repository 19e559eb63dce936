"""Comparison of a GPU Frame with the float64 reference image.

``compare(gpu, ref, max_coverage_mismatch=..., color_tol=..., name=...)``
checks, in this order:

1. The GPU colours are finite (no NaN / Inf anywhere).
2. Visibility: the visible triangle id per pixel (-1 background) of the GPU
   frame equals the reference's, except for at most ``max_coverage_mismatch``
   pixels. Both renderers snap to the same fixed-point grid and apply the
   same exact integer edge tests, so the expected bound is 0; a test that
   needs more must say why.
3. Colour: ``|gpu - ref| <= color_tol`` per channel of the linear colours on
   *interior* pixels, those whose 3x3 neighbourhood (clamped at the image
   border) shows one single triangle id (or only background) in both images.
   The default tolerance is 1/255, one step of the 8-bit output: the GPU
   computes in float32 and the reference in float64, and a float32 pipeline
   differs from float64 by ~1e-5 here, far below one output step, while any
   wrong formula, wrong vertex, wrong light or wrong interpolation shows up
   as errors of several steps. Edge pixels are left out because there the
   interpolation weights extrapolate slightly from a neighbouring fan piece
   or the visible triangle can legitimately differ after a depth near-tie;
   their coverage is still checked exactly by (2). On the same interior
   pixels the 8-bit images (``Frame.image`` and ``ReferenceImage.to_uint8``,
   sRGB-encoded if asked) must differ by at most one step.

On failure it writes ``<name>_gpu.png``, ``<name>_ref.png`` and
``<name>_diff.png`` (absolute difference of the linear colours, amplitude x8,
coverage mismatches in magenta) to ``tests/_failures/`` (or ``failure_dir``)
and raises AssertionError with the counts and the worst pixel.

``ref`` may be a ``ReferenceImage`` or any object with ``color`` (H, W, 3)
and ``triangle`` or ``visibility`` (H, W); ``to_uint8()`` is used when present.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

FAILURE_DIR = Path(__file__).resolve().parent / "_failures"


def _ids(img) -> np.ndarray:
    return np.asarray(img.triangle if hasattr(img, "triangle") else img.visibility)


def _uint8(img, srgb: bool) -> np.ndarray:
    if hasattr(img, "to_uint8"):
        return img.to_uint8()
    if hasattr(img, "image"):
        return img.image
    from polyshade.render.frame import quantize

    return quantize(img.color, srgb)


def interior_mask(ids: np.ndarray) -> np.ndarray:
    """(H, W) bool: the 3x3 neighbourhood (edge-clamped) holds one id only."""
    p = np.pad(ids, 1, mode="edge")
    H, W = ids.shape
    same = np.ones((H, W), bool)
    for dy in range(3):
        for dx in range(3):
            same &= p[dy : dy + H, dx : dx + W] == ids
    return same


def _save(path, rgb_uint8):
    from PIL import Image

    Image.fromarray(np.ascontiguousarray(rgb_uint8), "RGB").save(path)


def compare(
    gpu,
    ref,
    *,
    max_coverage_mismatch: int = 0,
    color_tol: float = 1.0 / 255.0,
    name: str = "image",
    failure_dir: str | os.PathLike | None = None,
) -> dict:
    """Check ``gpu`` (a Frame) against ``ref``; returns statistics, raises AssertionError on failure.

    Returns ``{"coverage_mismatch", "interior", "covered", "max_diff", "max_diff_all"}``:
    max_diff over interior pixels, max_diff_all over every pixel whose
    visible triangle agrees (for information only).
    """
    g_col = np.asarray(gpu.color, np.float64)
    r_col = np.asarray(ref.color, np.float64)
    g_ids, r_ids = _ids(gpu), _ids(ref)
    problems = []
    if g_col.shape != r_col.shape or g_ids.shape != r_ids.shape:
        raise AssertionError(f"{name}: shapes differ: gpu {g_col.shape} {g_ids.shape}, ref {r_col.shape} {r_ids.shape}")
    finite = np.isfinite(g_col).all(axis=2)
    if not finite.all():
        j, i = np.argwhere(~finite)[0]
        problems.append(f"{int((~finite).sum())} non-finite GPU pixels, first at (col {i}, row {j})")

    mismatch = g_ids != r_ids
    n_mis = int(mismatch.sum())
    if n_mis > max_coverage_mismatch:
        j, i = np.argwhere(mismatch)[0]
        problems.append(
            f"coverage: {n_mis} pixels differ in visible triangle (allowed {max_coverage_mismatch}); "
            f"first at (col {i}, row {j}): gpu {g_ids[j, i]}, ref {r_ids[j, i]}"
        )

    interior = interior_mask(g_ids) & interior_mask(r_ids) & ~mismatch
    diff = np.abs(np.nan_to_num(g_col, nan=np.inf) - r_col).max(axis=2)
    d_int = np.where(interior, diff, 0.0)
    max_diff = float(d_int.max(initial=0.0))
    max_all = float(np.where(mismatch, 0.0, diff).max(initial=0.0))
    bad = interior & (diff > color_tol)
    if bad.any():
        j, i = np.unravel_index(np.argmax(d_int), d_int.shape)
        problems.append(
            f"colour: {int(bad.sum())} of {int(interior.sum())} interior pixels differ by more than {color_tol:.3g}; "
            f"worst {max_diff:.4g} at (col {i}, row {j}) triangle {g_ids[j, i]}: "
            f"gpu {g_col[j, i].tolist()}, ref {r_col[j, i].tolist()}"
        )
    srgb = bool(getattr(gpu, "srgb", False))
    g8 = np.asarray(gpu.image).astype(np.int32)
    r8 = _uint8(ref, srgb).astype(np.int32)
    bad8 = interior & (np.abs(g8 - r8).max(axis=2) > 1)
    if bad8.any():
        j, i = np.argwhere(bad8)[0]
        problems.append(
            f"8-bit: {int(bad8.sum())} interior pixels differ by more than one step; first at (col {i}, row {j}): "
            f"gpu {g8[j, i].tolist()}, ref {r8[j, i].tolist()}"
        )

    if problems:
        out = Path(failure_dir) if failure_dir is not None else FAILURE_DIR
        out.mkdir(parents=True, exist_ok=True)
        _save(out / f"{name}_gpu.png", np.asarray(gpu.image))
        _save(out / f"{name}_ref.png", _uint8(ref, srgb))
        amp = np.abs(np.nan_to_num(g_col, nan=1.0) - r_col) * 8.0
        d8 = np.floor(255.0 * np.clip(amp, 0.0, 1.0) + 0.5).astype(np.uint8)
        d8[mismatch] = (255, 0, 255)
        _save(out / f"{name}_diff.png", d8)
        raise AssertionError(f"{name}: " + "; ".join(problems) + f" (images in {out})")
    return {
        "coverage_mismatch": n_mis,
        "interior": int(interior.sum()),
        "covered": int((g_ids >= 0).sum()),
        "max_diff": max_diff,
        "max_diff_all": max_all,
    }

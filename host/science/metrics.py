"""Error and cost metrics of a rendered image against the ground truth.

Every image here is (H, W, 3) float64/float32 linear RGB unless stated;
"intensity" is the Rec. 709 luminance of linear RGB,
``Y = 0.2126 R + 0.7152 G + 0.0722 B``, in [0, 1]. Coverage is (H, W) in
[0, 1]: 0/1 at one sample a pixel, the covered fraction of the k x k sample
block when supersampled. All distances are in output pixels.

The metrics, and what each answers:

- ``shading_error``: how wrong the colour is where both images draw the
  surface (pixels fully covered by both): RMSE and max over all channels,
  PSNR = 20 log10(1 / RMSE) (peak 1, linear values).
- ``silhouette_error``: "polygonal silhouettes remain": the coverage the
  render has and the truth has not, and the other way round, summed over
  pixels (|cov_render - cov_truth|; at 1x a count of pixels).
- ``highlight``: the specular highlight. The highlight is the set of pixels
  whose specular intensity is at least ``threshold`` (default 0.5) times the
  truth's specular peak; the peak position is the centroid of the pixels
  within 1e-6 of an image's own maximum (a flat-shaded facet is a plateau).
  Reported: the peak intensity error (render peak - truth peak), the peak
  position error, and the fraction of the truth's highlight area the render
  does not reach (``area_lost``), and the area it adds outside (``area_gained``).
- ``mach_banding``: the discontinuity of the intensity gradient across
  triangle edges, where Gouraud shading's Mach bands come from. At every
  edge crossing between pixels x and x + 1 (visibility ids differ) whose
  neighbours x - 1 and x + 2 lie in the same triangles as x and x + 1, the
  slope on each side is measured inside its own triangle,
  ``g_left = I[x] - I[x-1]`` and ``g_right = I[x+2] - I[x+1]``, and the
  slope jump is ``|g_right - g_left|`` (intensity per pixel). For a surface
  whose intensity is piecewise linear with a kink anywhere between x and
  x + 1 this is exactly the change of slope. The crossings are taken along
  rows and along columns; the same measure is taken on the truth at the same
  crossings, so ``slope_jump - truth_slope_jump`` is the banding the
  tessellation adds. ``value_step``, the jump of the intensity itself beyond
  what the slopes predict, ``|I[x+1] - I[x] - (g_left + g_right) / 2|``,
  measures flat shading's facet edges the same way.
- ``work`` and ``bytes_uploaded``: what the renderer did to get there.
"""

from __future__ import annotations

import math

import numpy as np

from polyshade.shading.modes import MODES

LUMA = np.array([0.2126, 0.7152, 0.0722])
PLATEAU = 1e-6  # pixels within this of an image's maximum share the peak


def luminance(color: np.ndarray) -> np.ndarray:
    """(H, W, 3) linear RGB -> (H, W) float64 Rec. 709 luminance."""
    return np.asarray(color, dtype=np.float64) @ LUMA


def shading_error(color: np.ndarray, truth: np.ndarray, both: np.ndarray) -> dict:
    """RMSE, max and PSNR of ``color - truth`` over the pixels ``both`` (H, W) bool, all channels."""
    both = np.asarray(both, dtype=bool)
    n = int(both.sum())
    if n == 0:
        return {"rmse": None, "max": None, "psnr": None, "pixels": 0}
    d = np.asarray(color, np.float64)[both] - np.asarray(truth, np.float64)[both]
    rmse = float(np.sqrt(np.mean(d * d)))
    return {
        "rmse": rmse,
        "max": float(np.abs(d).max()),
        "psnr": float(20.0 * math.log10(1.0 / rmse)) if rmse > 0 else math.inf,
        "pixels": n,
    }


def silhouette_error(coverage: np.ndarray, truth_coverage: np.ndarray) -> dict:
    """Coverage differences (H, W) in [0, 1]: extra (render only), missing (truth only), in pixels."""
    a = np.asarray(coverage, np.float64)
    b = np.asarray(truth_coverage, np.float64)
    extra = float(np.maximum(a - b, 0.0).sum())
    missing = float(np.maximum(b - a, 0.0).sum())
    area = float(b.sum())
    return {
        "pixels": extra + missing,
        "extra": extra,
        "missing": missing,
        "fraction": (extra + missing) / area if area > 0 else None,
        "truth_area": area,
    }


def peak(s: np.ndarray) -> tuple[float, tuple[float, float]]:
    """(maximum, (x, y) centroid of the pixels within PLATEAU of it) of an (H, W) image."""
    m = float(s.max())
    jj, ii = np.nonzero(s >= m - PLATEAU)
    return m, (float(ii.mean()) + 0.5, float(jj.mean()) + 0.5)


def highlight(specular: np.ndarray, truth_specular: np.ndarray, threshold: float = 0.5) -> dict:
    """Specular highlight errors; both (H, W, 3) specular colours (or (H, W) intensities).

    See the module docstring for the definitions; all None when the truth
    has no highlight (peak 0).
    """
    s = np.asarray(specular, np.float64)
    t = np.asarray(truth_specular, np.float64)
    if s.ndim == 3:
        s, t = luminance(s), luminance(t)
    t_peak, t_pos = peak(t)
    if t_peak <= 0:
        keys = ("truth_peak", "peak", "peak_error", "position_error", "truth_area", "area_lost", "area_gained")
        return dict.fromkeys(keys)
    s_peak, s_pos = peak(s)
    level = threshold * t_peak
    H_t, H_s = t >= level, s >= level
    area = int(H_t.sum())
    return {
        "truth_peak": t_peak,
        "peak": s_peak,
        "peak_error": s_peak - t_peak,
        "position_error": float(math.hypot(s_pos[0] - t_pos[0], s_pos[1] - t_pos[1])),
        "truth_area": area,
        "area_lost": float((H_t & ~H_s).sum() / area),
        "area_gained": float((H_s & ~H_t).sum() / area),
    }


def _crossings(ids: np.ndarray, valid: np.ndarray):
    """Index arrays (x-1, x, x+1, x+2) along the last axis of every qualifying edge crossing."""
    a, b, c, d = ids[..., :-3], ids[..., 1:-2], ids[..., 2:-1], ids[..., 3:]
    va, vb, vc, vd = valid[..., :-3], valid[..., 1:-2], valid[..., 2:-1], valid[..., 3:]
    ok = (b != c) & (a == b) & (c == d) & (b >= 0) & (c >= 0) & va & vb & vc & vd
    return np.nonzero(ok)


def _jumps(I: np.ndarray, where) -> tuple[np.ndarray, np.ndarray]:
    rows, x = where  # crossing between x + 1 and x + 2 of the trimmed arrays' base x
    g_left = I[rows, x + 1] - I[rows, x]
    g_right = I[rows, x + 3] - I[rows, x + 2]
    step = I[rows, x + 2] - I[rows, x + 1]
    return np.abs(g_right - g_left), np.abs(step - 0.5 * (g_left + g_right))


def mach_banding(intensity: np.ndarray, visibility: np.ndarray, truth_intensity: np.ndarray | None = None,
                 valid: np.ndarray | None = None) -> dict:
    """Slope jump and value step across triangle edges (see the module docstring).

    intensity, truth_intensity: (H, W) float; visibility: (H, W) int triangle
    ids, -1 background; valid: (H, W) bool pixels allowed in a crossing
    (e.g. where the truth is covered). Means over all crossings along rows
    and columns; None where there is no crossing.
    """
    I = np.asarray(intensity, np.float64)
    ids = np.asarray(visibility)
    ok = np.ones(ids.shape, bool) if valid is None else np.asarray(valid, bool)
    out_r, out_t = [[], []], [[], []]
    for I_, T_, ids_, ok_ in ((I, truth_intensity, ids, ok), (I.T, None if truth_intensity is None else np.asarray(truth_intensity, np.float64).T, ids.T, ok.T)):
        where = _crossings(ids_, ok_)
        sj, vs = _jumps(I_, where)
        out_r[0].append(sj)
        out_r[1].append(vs)
        if T_ is not None:
            tj, tv = _jumps(np.asarray(T_, np.float64), where)
            out_t[0].append(tj)
            out_t[1].append(tv)
    slope = np.concatenate(out_r[0])
    step = np.concatenate(out_r[1])
    n = len(slope)

    def mean(a):
        return float(a.mean()) if n else None

    res = {"crossings": n, "slope_jump": mean(slope), "value_step": mean(step)}
    if truth_intensity is not None:
        res["truth_slope_jump"] = mean(np.concatenate(out_t[0]))
        res["truth_value_step"] = mean(np.concatenate(out_t[1]))
    return res


# ---------------------------------------------------------------------------
# cost
# ---------------------------------------------------------------------------

def work(mode: str, n_vertices: int, n_faces: int, pixels_covered: int) -> dict:
    """Lighting-model evaluations by where they happen (docs/scene-format.md's shading modes).

    flat lights every facet once (facet pass), Gouraud every vertex once
    (vertex pass), Phong every covered pixel (shade pass); the others only
    interpolate or copy.
    """
    light_at = MODES[mode].light_at
    return {
        "vertices_lit": n_vertices if light_at == "vertex" else 0,
        "facets_lit": n_faces if light_at == "facet" else 0,
        "pixels_lit": pixels_covered if light_at == "pixel" else 0,
        "pixels_covered": pixels_covered,
    }


def bytes_uploaded(backend) -> dict:
    """Bytes the host wrote into a scene's device buffers, and bytes of device buffers allocated.

    ``backend``: what ``Renderer.upload`` returns (the Backend protocol).
    """
    return {"uploaded": int(backend.uploaded_bytes), "allocated": int(backend.allocated_bytes)}

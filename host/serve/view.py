"""One state of the page rendered: every mode, the truth or reference, the error map, the numbers.

``render_view(renderer, scene, state)`` returns a dict ready to send as
JSON: the 8-bit pictures as PNG (base64), the numbers of each mode and the
time each stage took. Everything here runs in the render thread.

The numbers (``polyshade.science.metrics``), for each mode against the base:

- base ``truth`` (the analytic surface, ray cast at the same samples a
  pixel): RMSE and max over the pixels both cover fully
  (``shading_error``), the highlight (``highlight``: the render's
  specular colour is its colour minus that of the same render with ks = 0),
  the Mach-band slope jump across triangle edges with the truth's at the
  same crossings (``mach_banding``, valid where the truth covers), and the
  silhouette error (``silhouette_error``);
- base ``reference`` (the float64 reference of the same mesh, mode and
  interpolation; where there is no analytic surface, or asked for): RMSE,
  max and the slope jumps of both; no highlight (the reference has no
  specular image of its own).

The error map is |I_mode - I_base| of the selected mode (luminance), on
pixels either covers, scaled to its own maximum (shown beside it).

The ray-cast truth runs in a thread of its own while the render thread
renders (it needs no Renderer); the "truth" stage is the time the render
thread then still waits for it.
"""

from __future__ import annotations

import base64
import io
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from polyshade.science import metrics, reference, truth
from polyshade.scene.prepare import prepare
from polyshade.shading.modes import MODE_NAMES

EDGE_RGBA = (255, 255, 255, 150)
_TRUTH_POOL = ThreadPoolExecutor(max_workers=1, thread_name_prefix="polyshade-truth")


def png(image: np.ndarray) -> bytes:
    """An (H, W, 3) or (H, W, 4) uint8 array as PNG bytes (no colour-space chunk: the codes are shown as they are)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


_MAGMA = None


def heat(err: np.ndarray, vmax: float) -> np.ndarray:
    """(H, W) errors -> (H, W, 3) uint8 through matplotlib's magma colour map, 0 .. vmax."""
    global _MAGMA
    if _MAGMA is None:
        from matplotlib import colormaps

        _MAGMA = (255.0 * colormaps["magma"](np.linspace(0.0, 1.0, 256))[:, :3] + 0.5).astype(np.uint8)
    idx = np.clip(np.floor(255.0 * err / max(vmax, 1e-12) + 0.5), 0, 255).astype(np.intp)
    return _MAGMA[idx]


def edges(visibility: np.ndarray) -> np.ndarray:
    """(H, W, 4) uint8 overlay: a pixel whose triangle differs from its right or lower neighbour's."""
    v = np.asarray(visibility)
    e = np.zeros(v.shape, bool)
    e[:, :-1] |= v[:, :-1] != v[:, 1:]
    e[:-1, :] |= v[:-1, :] != v[1:, :]
    e &= v >= 0
    out = np.zeros(v.shape + (4,), np.uint8)
    out[e] = EDGE_RGBA
    return out


def _clean(x):
    """JSON-safe numbers: NaN and infinities become None."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def _coverage(frame) -> np.ndarray:
    """(H, W) float share of each pixel the render covers: 0 or 1 at one sample a pixel."""
    cov = getattr(frame, "coverage", None)
    return np.asarray(cov, np.float64) if cov is not None else (frame.visibility >= 0).astype(np.float64)


def render_view(renderer, scene, state, truth_cache: dict | None = None, quick: bool = False) -> dict:
    """Render ``scene`` (from ``polyshade.serve.state.build``) in every mode and measure it (module docstring).

    ``quick``: leave the highlight numbers out (None), and with them the second render of each mode they
    need: what a page asks for while the light is being dragged.
    """
    stages: dict = {}
    t = time.perf_counter()

    def lap(name):
        nonlocal t
        now = time.perf_counter()
        stages[name] = stages.get(name, 0.0) + 1e3 * (now - t)
        t = now

    analytic = truth.supported(scene) is None
    base = "truth" if state.against == "truth" or (state.against == "auto" and analytic) else "reference"
    if base == "truth" and not analytic:
        from polyshade.errors import InputError

        raise InputError(f"against: truth needs analytic surfaces: {truth.supported(scene)}")
    tr = pending = None
    if analytic:
        key = _truth_key(scene)
        tr = truth_cache.get(key) if truth_cache is not None else None
        if tr is None:
            # the ray cast (numpy, no Renderer) runs beside the renders: making a scene's pipelines ready is
            # mostly one core's shader compilation
            pending = _TRUTH_POOL.submit(truth.render, _framed(scene), samples=scene.render.samples)
    frames = {m: renderer.render(scene, mode=m) for m in MODE_NAMES}
    lap("render")
    if pending is not None:
        tr = pending.result()
        if truth_cache is not None:
            truth_cache[key] = tr
            while len(truth_cache) > 8:
                truth_cache.pop(next(iter(truth_cache)))
    if analytic:
        lap("truth")  # the time still waited for the ray cast (about 0 when it was kept)
    lum = {m: metrics.luminance(f.color) for m, f in frames.items()}
    numbers, base_color, base_cov = {}, {}, {}
    has_specular = any(o.material.ks > 0 for o in scene.objects)
    for m, f in frames.items():
        cov = _coverage(f) >= 1.0
        if base == "truth":
            bc, bmask = tr.color, tr.mask
        else:
            k = scene.render.samples
            # the Prepared the frame was drawn from (drawn k times larger when supersampled)
            prep = f.prep if k == 1 else prepare(scene.replace(mode=m))
            ref = reference.render(prep, samples=k)
            lap("reference")
            bc, bmask = ref.color, ref.triangle >= 0
        base_color[m], base_cov[m] = bc, bmask
        both = cov & bmask
        n = {"shading": metrics.shading_error(f.color, bc, both),
             "mach": metrics.mach_banding(lum[m], f.visibility, metrics.luminance(bc), valid=bmask),
             "gpu_ms": f.gpu_ms, "passes_ms": dict(f.timings), "highlight": None, "silhouette": None}
        if base == "truth":
            n["silhouette"] = metrics.silhouette_error(_coverage(f), tr.coverage)
            if has_specular and not quick:
                nospec = renderer.render(_without_specular(scene), mode=m)
                lap("render")
                spec = f.color.astype(np.float64) - nospec.color
                n["highlight"] = metrics.highlight(spec, tr.specular)
                if n["highlight"]["peak"] is not None:  # where the peaks are, (x, y) in pixels from the top left
                    n["highlight"]["peak_at"] = metrics.peak(metrics.luminance(spec))[1]
                    n["highlight"]["truth_peak_at"] = metrics.peak(metrics.luminance(tr.specular))[1]
        numbers[m] = n
        lap("metrics")

    sel = state.mode
    either = (frames[sel].visibility >= 0) | base_cov[sel]
    err = np.where(either, np.abs(lum[sel] - metrics.luminance(base_color[sel])), 0.0)
    vmax = float(err.max())
    images = {m: b64(png(f.image)) for m, f in frames.items()}
    if tr is not None:
        from polyshade.render.frame import quantize

        images["truth"] = b64(png(quantize(tr.color, scene.image.srgb)))
    images["error"] = b64(png(heat(err, vmax)))
    images["edges"] = b64(png(edges(frames[sel].visibility)))
    lap("encode")
    prep = frames[MODE_NAMES[-1]].prep
    return _clean({
        "base": base,
        "analytic": analytic,
        "width": scene.image.width,
        "height": scene.image.height,
        "faces": int(len(prep.faces)),
        "vertices": int(len(prep.positions)),
        # the lights drawn with (a headlight prepare added included): unit vectors towards them, or positions
        "lights": [{"type": "directional", "towards": [float(x) for x in d]} for d in prep.dir_to_light] +
                  [{"type": "point", "position": [float(x) for x in p]} for p in prep.point_position],
        "images": images,
        "numbers": numbers,
        "error_max": vmax,
        "quick": quick,
        "stages_ms": stages,
    })


def _framed(scene):
    """``scene`` as ``prepare`` completes it, for the truth (which takes the scene as it is given): the camera
    framing it where it asks to be framed, and the headlight where it has no lights of its own."""
    if not (scene.camera.fit or scene.render.headlight):
        return scene
    import dataclasses

    from polyshade.scene.format import Light
    from polyshade.scene.prepare import fit_camera

    prep = prepare(scene)
    if not len(prep.faces):
        return scene
    changes = {}
    if scene.camera.fit:
        changes["camera"] = fit_camera(scene.camera, prep.positions[np.unique(prep.faces)], prep.width / prep.height)
    if scene.render.headlight:
        changes["lights"] = [*scene.lights, Light(type="directional",
                                                  direction=tuple(float(x) for x in -prep.view_vector))]
        changes["render"] = dataclasses.replace(scene.render, headlight=False)
    return dataclasses.replace(scene, **changes)


def _truth_key(scene) -> str:
    """What the truth depends on: not the render settings, nor how finely the primitives are tessellated."""
    import dataclasses

    from polyshade.scene.meshes import PRIMITIVES

    shape = {"radius", "major", "minor"}
    objs = [dataclasses.replace(o, params={k: v for k, v in o.params.items() if k in shape or
                                           PRIMITIVES.get(o.primitive, {}).get(k, ("int",))[0] != "int"})
            for o in scene.objects]
    return repr((scene.image, scene.camera, scene.ambient, scene.lights, objs, scene.render.samples,
                 scene.render.lighting))


def _without_specular(scene):
    import dataclasses

    objs = [dataclasses.replace(o, material=dataclasses.replace(o.material, ks=0.0)) for o in scene.objects]
    return dataclasses.replace(scene, objects=objs).validate()

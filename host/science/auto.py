"""``mode = "auto"``: the cheapest setting whose image is within ``tolerance``.

The target is the Phong, fp64 image of the scene as given. The choice is
made in this order:

1. **Proven.** Where the scene plan proves that flat, Gouraud and Phong give
   the same image (lighting constant across every facet), flat is chosen
   and the error is known without rendering the target: it is the
   difference between precisions, which the probe below still measures for
   fp32 against fp64.
2. **Measured.** Otherwise every candidate — mode x precision x (for
   primitives) a coarser tessellation — is rendered at a low-resolution
   probe size next to the target at the same size; the cheapest candidate
   whose largest error (linear intensity, any pixel, any channel) is within
   the tolerance wins.

"Cheapest" is a fixed order, so that the choice does not change with the
machine's load: mode first (flat < Gouraud < Phong: where the lighting runs),
then precision (on a CPU device fp32 < fp64 < fp16, since lavapipe emulates
fp16; elsewhere fp16 < fp32 < fp64), then the coarser tessellation. The
measured GPU times of the probe are reported next to the choice.

A probe is a measurement at a smaller size: its error is a sample of the
full-size error, not a bound, and the report says so.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field, replace

import numpy as np

from polyshade.render.plan import make_plan
from polyshade.scene.prepare import prepare
from polyshade.shading.modes import MODES, PRECISIONS

PROBE_MAX = 128  # the probe's longer side, in pixels
CANDIDATE_MODES = tuple(sorted(MODES, key=lambda m: MODES[m].cost))  # cheapest first
TARGET_MODE = CANDIDATE_MODES[-1]  # the dearest (per-pixel lighting) in fp64 is what the others are held to
CANDIDATE_PRECISIONS = PRECISIONS
CPU_PRECISION_ORDER = ("fp32", "fp64", "fp16")  # lavapipe emulates fp16: slower than fp64
GPU_PRECISION_ORDER = ("fp16", "fp32", "fp64")
# tessellation parameters tried below the scene's own, per primitive
TESSELLATION = {
    "icosphere": ("subdivisions", lambda v: range(max(0, v - 3), v)),
    "uv_sphere": ("rings", lambda v: [r for r in (v // 4, v // 2) if r >= 3]),
    "torus": ("major_sections", lambda v: [s for s in (v // 4, v // 2) if s >= 3]),
    "cylinder": ("sections", lambda v: [s for s in (v // 4, v // 2) if s >= 3]),
}
DEFAULTS = {"icosphere": 3, "uv_sphere": 16, "torus": 32, "cylinder": 32}


@dataclass
class AutoChoice:
    mode: str
    precision: str
    tessellation: dict  # object index -> {parameter: value}, only where coarser than the scene's
    error: float  # largest error against the target at the probe size (linear)
    proven: bool  # the plan proves the modes equal (the error is then only the precision's)
    tolerance: float
    probe_size: tuple
    target_ms: float  # GPU ms of the target (Phong fp64) at the probe size
    chosen_ms: float  # GPU ms of the choice at the probe size
    reason: str
    candidates: list = field(default_factory=list)  # every candidate measured: dicts

    @property
    def time_saved(self) -> float:
        """Fraction of the target's GPU time the choice saves at the probe size."""
        return 1.0 - self.chosen_ms / self.target_ms if self.target_ms > 0 else 0.0

    def summary(self) -> str:
        tess = ", ".join(f"object[{i}] {k}={v}" for i, d in self.tessellation.items() for k, v in d.items())
        how = "proven equal modes" if self.proven else f"measured at {self.probe_size[0]}x{self.probe_size[1]}"
        return (f"auto: {self.mode} {self.precision}{' ' + tess if tess else ''}; error {self.error:.3g} "
                f"<= tolerance {self.tolerance:.3g} ({how}); {self.time_saved:.0%} of the Phong fp64 "
                f"GPU time saved ({self.chosen_ms:.2f} vs {self.target_ms:.2f} ms); {self.reason}")


def _probe_size(scene):
    w, h = scene.image.width, scene.image.height
    s = min(1.0, PROBE_MAX / max(w, h))
    return max(1, round(w * s)), max(1, round(h * s))


def _gpu_ms(renderer, scene, frames=3):
    renderer.render(scene)  # warm: compile, upload, record
    times, frame = [], None
    for _ in range(frames):
        frame = renderer.render(scene)
        times.append(frame.gpu_ms)
    return frame, statistics.median(times)


def _coarser(scene):
    """(object index, parameter, value, scene) for each coarser tessellation of each primitive."""
    out = []
    for i, obj in enumerate(scene.objects):
        spec = TESSELLATION.get(obj.primitive or "")
        if spec is None:
            continue
        key, values = spec
        current = obj.params.get(key, DEFAULTS[obj.primitive])
        for v in values(int(current)):
            objects = list(scene.objects)
            objects[i] = replace(obj, params={**obj.params, key: v})
            out.append((i, key, v, replace(scene, objects=objects)))
    return out


def choose(renderer, scene) -> AutoChoice:
    """The cheapest (mode, precision, tessellation) within ``scene.render.tolerance``."""
    tol = scene.render.tolerance
    pw, ph = _probe_size(scene)
    probe = scene.replace(width=pw, height=ph, mode=TARGET_MODE, precision="fp64")
    target, target_ms = _gpu_ms(renderer, probe)
    plan = make_plan(prepare(probe))
    proven = len(plan.equal_modes(TARGET_MODE)) == len(CANDIDATE_MODES)
    modes = CANDIDATE_MODES[:1] if proven else CANDIDATE_MODES
    variants = [({}, probe)]
    if not proven:
        variants += [({i: {k: v}}, s) for i, k, v, s in _coarser(probe)]
    candidates = []
    for tess, base in variants:
        for mode in modes:
            for precision in CANDIDATE_PRECISIONS:
                if not tess and mode == TARGET_MODE and precision == "fp64":
                    err, ms = 0.0, target_ms
                else:
                    frame, ms = _gpu_ms(renderer, base.replace(mode=mode, precision=precision))
                    err = float(np.max(np.abs(frame.color.astype(np.float64) - target.color))) if frame.color.size else 0.0
                candidates.append({"mode": mode, "precision": precision, "tessellation": tess,
                                   "error": err, "gpu_ms": ms})
    ok = [c for c in candidates if c["error"] <= tol]
    precision_order = CPU_PRECISION_ORDER if renderer.ctx.info.type == "cpu" else GPU_PRECISION_ORDER

    def cost(c):
        # a coarser tessellation is cheaper; the scene's own is the dearest
        tess = sum(v for d in c["tessellation"].values() for v in d.values()) if c["tessellation"] else float("inf")
        return (CANDIDATE_MODES.index(c["mode"]), precision_order.index(c["precision"]), tess)

    best = min(ok, key=cost)  # the target itself always qualifies
    if proven:
        reason = f"the plan proves {' = '.join(plan.exact[0]['modes'])} here: " + plan.exact[0]["why"]
    else:
        reason = "varies across a facet: " + "; ".join(plan.varies)
    return AutoChoice(mode=best["mode"], precision=best["precision"], tessellation=best["tessellation"],
                      error=best["error"], proven=proven, tolerance=tol, probe_size=(pw, ph),
                      target_ms=target_ms, chosen_ms=best["gpu_ms"], reason=reason, candidates=candidates)


def apply(scene, choice: AutoChoice):
    """The scene with the choice made: mode, precision and any coarser tessellation."""
    objects = list(scene.objects)
    for i, params in choice.tessellation.items():
        objects[i] = replace(objects[i], params={**objects[i].params, **params})
    return replace(scene, objects=objects).replace(mode=choice.mode, precision=choice.precision)


def render(renderer, scene, **overrides):
    """Render ``scene`` with ``mode = "auto"``: choose, then render the choice; ``frame.auto`` says what and why.

    Overrides as for ``Renderer.render`` (``mode`` is taken as ``"auto"``).
    """
    overrides.pop("mode", None)
    scene = scene.replace(**overrides)
    choice = choose(renderer, scene)
    frame = renderer.render(apply(scene, choice))
    frame.auto = choice
    return frame

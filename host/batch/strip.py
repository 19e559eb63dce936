"""The flat | Gouraud | Phong | truth strip of each frame of an animation (``polyshade compare --animate``).

Each frame: the three modes rendered on the device and the ray-cast truth
where the scene has analytic surfaces (polyshade.science.truth), side by
side in sRGB 8-bit, each labelled with its RMSE against the truth (over the
pixels both cover). As the highlight moves across a coarse sphere, flat
jumps from facet to facet, Gouraud's highlight swells and fades as it
passes vertices, and Phong's follows the truth.
"""

from __future__ import annotations

import numpy as np

from polyshade.batch.animation import frame_scene, frames
from polyshade.render.frame import quantize
from polyshade.science import metrics, truth
from polyshade.shading.modes import LABELS, MODE_NAMES

LABEL_ROWS = 14
GAP = 2


def strip(renderer, still) -> tuple[np.ndarray, dict]:
    """One frame's strip (H + LABEL_ROWS, n W + gaps, 3) uint8, and each mode's RMSE against the truth."""
    from PIL import Image, ImageDraw

    columns, covered = {}, {}
    for m in MODE_NAMES:
        f = renderer.render(still, mode=m)
        columns[m], covered[m] = f.color.astype(np.float64), f.visibility >= 0
    if truth.supported(still) is None:
        t = truth.render(still)
        columns["truth"], covered["truth"] = t.color, t.mask
    rmse = {}
    if "truth" in columns:
        for m in MODE_NAMES:
            rmse[m] = metrics.shading_error(columns[m], columns["truth"], covered[m] & covered["truth"])["rmse"]
    H, W = still.image.height, still.image.width
    n = len(columns)
    out = np.full((H + LABEL_ROWS, n * W + (n - 1) * GAP, 3), 255, np.uint8)
    for c, (k, col) in enumerate(columns.items()):
        out[LABEL_ROWS:, c * (W + GAP):c * (W + GAP) + W] = quantize(col, True)
    image = Image.fromarray(out)
    draw = ImageDraw.Draw(image)
    for c, k in enumerate(columns):
        name = "truth" if k == "truth" else LABELS[k].split(" ")[0].capitalize()
        text = name + (f" {rmse[k]:.3f}" if k in rmse and rmse[k] is not None else "")
        draw.text((c * (W + GAP) + 2, 1), text, fill=(0, 0, 0))
    return np.asarray(image), rmse


def strips(renderer, scene, progress=None):
    """Yield (frame index, strip, rmse) for every frame of ``scene``'s animation."""
    for i in range(frames(scene)):
        image, rmse = strip(renderer, frame_scene(scene, i))
        if progress is not None:
            progress.update()
        yield i, image, rmse

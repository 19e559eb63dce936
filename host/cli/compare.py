"""``polyshade compare SCENE``: flat | Gouraud | Phong (| truth) side by side in one picture.

    polyshade compare scene.toml [-o scene_compare.png] [--width W] [--height H] [--force]

Rows: the three renders (and the ray-cast truth where every object has an
analytic surface, see ``polyshade.science.truth``), labelled with their error; the
error heat map of each (|intensity - truth intensity|, or against Phong when
there is no truth); a magnified inset around the specular highlight; and the
intensity along the scanline through the highlight with its slope, in which
Gouraud's Mach bands show as kinks of the slope at triangle edges.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from polyshade.science import metrics
from polyshade.science import truth
from polyshade.scene.format import Scene
from polyshade.shading.modes import LABELS, MODE_NAMES

MODES = MODE_NAMES

INSET = 24  # magnified inset: pixels each side of the highlight centre, at most


def add_parser(subparsers):
    p = subparsers.add_parser("compare", help="flat | Gouraud | Phong (| truth) side by side, with error maps")
    p.add_argument("scene", help="scene TOML file")
    p.add_argument("-o", "--output", help="PNG to write (default: SCENE_compare.png)")
    p.add_argument("--width", type=int)
    p.add_argument("--height", type=int)
    p.add_argument("--precision", help="fp16 | fp32 | fp64")
    p.add_argument("--interpolation", help="perspective | screen")
    p.add_argument("--lighting", help="lighting model: phong, blinn-phong, a .glsl file (twin beside it) or module:name")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    p.add_argument("--animate", action="store_true", help="an animated GIF (or .mp4) of the flat | Gouraud | Phong | "
                                                          "truth strip over the scene's [animation], or else as its "
                                                          "first light sweeps across the object")
    p.add_argument("--frames", type=int, default=24, help="--animate without an [animation]: frames of the sweep")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("-f", "--force", action="store_true", help="overwrite an existing output file")
    return p


def run(args) -> int:
    from polyshade.cli.output import check_output
    from polyshade.render.renderer import Renderer

    scene = Scene.load(args.scene)
    inputs = [Path(args.scene)] + [Path(o.mesh) for o in scene.objects if o.mesh]
    if args.animate:
        return _animate(args, scene, inputs)
    out = check_output(args.output or Path(args.scene).with_suffix("").name + "_compare.png", "-o", args.force, inputs)
    scene = scene.replace(width=args.width, height=args.height, precision=args.precision,
                          interpolation=args.interpolation, lighting=args.lighting)
    with Renderer(device=args.device) as r:
        numbers = compare_figure(r, scene, out, force=args.force)
    for name, n in numbers.items():
        if n.get("rmse") is not None:
            print(f"{name}: RMSE {n['rmse']:.5f} against {n['against']}")
    print(f"wrote {out}")
    return 0


def _animate(args, scene, inputs) -> int:
    """compare --animate: one strip a frame, to a GIF or MP4 (polyshade.batch.strip)."""
    from polyshade.batch import media
    from polyshade.batch.animation import frames, light_sweep
    from polyshade.batch.strip import strips
    from polyshade.cli.output import check_output
    from polyshade.cli.progress import Progress
    from polyshade.errors import InputError
    from polyshade.files import publish
    from polyshade.render.renderer import Renderer

    out = check_output(args.output or Path(args.scene).with_suffix("").name + "_compare.gif", "-o", args.force, inputs)
    if out.suffix.lower() not in media.MOVIES:
        raise InputError(f"-o {out}: --animate writes a .gif or .mp4")
    if not 1 <= args.frames <= 10000:
        raise InputError(f"--frames {args.frames}: must be in 1..10000")
    scene = light_sweep(scene.replace(width=args.width, height=args.height, precision=args.precision,
                                      interpolation=args.interpolation, lighting=args.lighting), args.frames)
    images, worst = [], {}
    with Renderer(device=args.device) as r, Progress(frames(scene), "compare --animate", args.quiet, unit="frame") as progress:
        for _, image, rmse in strips(r, scene, progress):
            images.append(image)
            for m, e in rmse.items():
                worst[m] = max(worst.get(m, 0.0), e or 0.0)
    data = media.encode(out.suffix.lower(), images, scene.animation.fps)
    publish(out, data, force=args.force, flag="-o")
    for m, e in worst.items():
        print(f"{m}: worst RMSE {e:.5f} against the truth over {len(images)} frames")
    print(f"wrote {out} ({len(images)} frames, {len(data) / 1024:.0f} KiB)")
    return 0


def _srgb8(color: np.ndarray) -> np.ndarray:
    """What a viewer should see: sRGB-encoded 8-bit (the linear values look too dark on screen)."""
    from polyshade.render.frame import quantize

    return quantize(color, True)


def compare_figure(renderer, scene: Scene, path, title: str | None = None, dpi: int = 64, force: bool = False) -> dict:
    """Render ``scene`` in every mode (and the truth), write the comparison PNG; returns the errors shown.

    The returned dict maps "flat", "gouraud", "phong" to {"rmse", "against"}
    (RMSE over pixels both cover; "truth" or "phong").
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    for m in MODES:  # warm-up: the first render of a scene builds its pipelines
        renderer.render(scene, mode=m)
    frames = {m: renderer.render(scene, mode=m) for m in MODES}
    t = truth.render(scene) if truth.supported(scene) is None else None
    H, W = scene.image.height, scene.image.width
    columns = {m: frames[m].color.astype(np.float64) for m in MODES}
    covered = {m: frames[m].visibility >= 0 for m in MODES}
    if t is not None:
        columns["truth"] = t.color
        covered["truth"] = t.mask
        base, base_name = "truth", "truth"
    else:
        base, base_name = "phong", "phong"
    lum = {k: metrics.luminance(c) for k, c in columns.items()}

    # the highlight: the brightest truth (or Phong) pixel, its scanline and an inset around it
    peak_img = lum[base] if t is None else metrics.luminance(t.specular)
    jy, ix = np.unravel_index(np.argmax(np.where(covered[base], peak_img, -1.0)), (H, W))
    half = max(4, min(INSET, H // 6, W // 6))
    x0, y0 = int(np.clip(ix - half, 0, max(0, W - 2 * half))), int(np.clip(jy - half, 0, max(0, H - 2 * half)))
    x1, y1 = min(W, x0 + 2 * half), min(H, y0 + 2 * half)

    numbers, errors = {}, {}
    for k in columns:
        both = covered[k] & covered[base]
        either = covered[k] | covered[base]
        err = np.where(either, np.abs(lum[k] - lum[base]), 0.0)
        errors[k] = err
        if k != base:
            numbers[k] = {"rmse": metrics.shading_error(columns[k], columns[base], both)["rmse"], "against": base_name}
    vmax = max(1e-6, max(float(e.max()) for k, e in errors.items() if k != base))

    names = list(columns)
    n = len(names)
    fig = plt.figure(figsize=(2.6 * n, 10.4), dpi=dpi)
    gs = fig.add_gridspec(5, n, height_ratios=[1, 1, 1, 0.75, 0.75], hspace=0.35, wspace=0.08)
    label = {**LABELS, "truth": "truth (ray cast)"}
    for c, k in enumerate(names):
        ax = fig.add_subplot(gs[0, c])
        ax.imshow(_srgb8(columns[k]), interpolation="nearest")
        ax.add_patch(Rectangle((x0 - 0.5, y0 - 0.5), x1 - x0, y1 - y0, fill=False, ec="cyan", lw=1))
        sub = f"\nRMSE {numbers[k]['rmse']:.4f}" if k in numbers and numbers[k]["rmse"] is not None else "\n(reference)"
        if k in frames:
            sub += f", {frames[k].gpu_ms:.1f} ms"
        ax.set_title(label[k] + sub, fontsize=9)
        ax.set_axis_off()
        ax = fig.add_subplot(gs[1, c])
        if k == base:
            ax.imshow(_srgb8(t.specular) if t is not None else np.zeros((H, W)), cmap="gray", interpolation="nearest")
            ax.set_title("truth specular term" if t is not None else "", fontsize=8)
        else:
            ax.imshow(errors[k], cmap="magma", vmin=0, vmax=vmax, interpolation="nearest")
            ax.set_title(f"|I - I_{base_name}|, max {errors[k].max():.3f}", fontsize=8)
        ax.set_axis_off()
        ax = fig.add_subplot(gs[2, c])
        ax.imshow(_srgb8(columns[k][y0:y1, x0:x1]), interpolation="nearest")
        ax.set_title(f"highlight, {x1 - x0}x{y1 - y0} px", fontsize=8)
        ax.set_axis_off()

    xs = np.arange(W)
    ax_i = fig.add_subplot(gs[3, :])
    ax_s = fig.add_subplot(gs[4, :], sharex=ax_i)
    styles = {**{m: (c, "-") for m, c in zip(MODES, ("tab:blue", "tab:orange", "tab:green", "tab:red"))},
              "truth": ("black", "--")}
    for k in names:
        row = np.where(covered[k][jy], lum[k][jy], np.nan)
        color, ls = styles[k]
        ax_i.plot(xs + 0.5, row, color=color, ls=ls, lw=1, label=label[k].split(" ")[0])
        ax_s.plot(xs[1:], np.diff(row), color=color, ls=ls, lw=1)
    ax_i.set_ylabel("intensity")
    ax_i.set_title(f"scanline y = {jy} (through the highlight)", fontsize=9)
    ax_i.legend(fontsize=8, ncol=n, loc="upper left")
    ax_s.set_ylabel("slope / px")
    ax_s.set_xlabel("x (pixels)")
    cols = [i for i in range(W) if any(covered[k][jy, i] for k in names)]
    if cols:
        ax_i.set_xlim(cols[0] - 1, cols[-1] + 2)
    if title:
        fig.suptitle(title, fontsize=10)
    from polyshade.files import publish

    try:  # written whole or not at all; an existing file kept unless force
        publish(path, lambda f: fig.savefig(f, format="png", dpi=dpi), force=force, flag="-o")
    finally:
        plt.close(fig)
    return numbers

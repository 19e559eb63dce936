"""``polyshade bench``: the compute backend against lavapipe's graphics pipeline, side by side.

    polyshade bench [--quick] [--sizes 256 1024 4096] [--scenes NAME ...] [--modes M ...]
                    [--frames 7] [--warmup 2] [--reference-sizes 256] [--out docs/benchmarks.md]
                    [--plots docs] [--data DIR] [--no-write]

For every scene, image size and mode, both backends render the same Prepared
scene in the same process, one after the other: ``--warmup`` frames first
(shaders compiled, buffers uploaded, command buffers recorded), then
``--frames`` timed frames, of which the medians are reported:

- GPU ms: the sum of the timestamp spans, and each pass on its own
  (the two backends' frames alternate, so a swing in the machine's speed
  hits both alike);
- wall ms: ``Renderer.render`` from call to returned Frame;
- host ms: wall minus GPU, the Python and driver overhead of a frame;
- readback ms: host time after the fence signalled (timestamps read, the
  mapped colour and key buffers copied into numpy, keys mapped to face ids);
- peak memory: the process's peak resident set so far (getrusage maxrss,
  monotone over the run) and the bytes of the scene's buffers and images.

The float64 reference (``polyshade.science.reference``) is timed at
``--reference-sizes`` only (3 runs, median), where it finishes in seconds.
Generated meshes (2k large triangles, a 113k-triangle scan-like rock) are
written as PLY files under ``--data`` the first time they are needed.
``--quick`` (CI) renders small variants at 96x96 with 1 + 3 frames and writes
nothing unless ``--out`` is given; no timing is asserted anywhere.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from polyshade.files import publish
from polyshade.shading.modes import LABELS, MODE_NAMES
from polyshade.cli.progress import Progress

ROOT = Path(__file__).resolve().parent.parent
BACKENDS = ("compute", "graphics")
MODES = MODE_NAMES
FULL_SCENES = ("ico4", "ico6", "ico8", "soup2k", "fullscreen", "fullscreen4", "rock", "mesh10m")
QUICK_SCENES = ("ico4", "soup2k", "fullscreen", "rock")
# the 10-million-triangle mesh: compute only (the graphics backend keeps its
# faces in one storage buffer, which cannot hold them), at 1024² only
COMPUTE_ONLY = {"mesh10m"}
SIZES_OF = {"mesh10m": (1024,), "fullscreen4": (1024,)}


# -- scenes ---------------------------------------------------------------------


def _lights():
    from polyshade.scene.format import Light

    return [Light(type="directional", direction=(-1.0, -1.0, -1.0), intensity=(0.8, 0.8, 0.8)),
            Light(type="point", position=(2.0, 2.0, 2.0), intensity=(0.8, 0.8, 0.8))]


def _four_point_lights():
    from polyshade.scene.format import Light

    return [Light(type="point", position=(x, y, 1.5), intensity=(0.5, 0.5, 0.5), attenuation=(1.0, 0.1, 0.05))
            for x, y in ((-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0))]


def _write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray):
    import trimesh

    path.parent.mkdir(parents=True, exist_ok=True)
    data = trimesh.Trimesh(vertices, faces, process=False).export(file_type="ply")
    publish(path, data, force=True)  # a concurrent run never reads half a file; the same mesh either way


def soup_mesh(path: Path, count: int = 2000, seed: int = 6) -> Path:
    """``count`` separate triangles of ~500 px each at 1024² (camera at z = 3, fov 45), facing the camera.

    Centres uniform over the visible square at depth z in [-0.5, 0.5]: about
    one layer of overdraw on average, as in a scene of large polygons.
    """
    if path.exists():
        return path
    rng = np.random.default_rng(seed)
    px_per_unit = 1024 / (2 * 3.0 * np.tan(np.radians(22.5)))  # at z = 0
    side = np.sqrt(500.0 / (np.sqrt(3) / 4)) / px_per_unit  # an equilateral triangle of 500 px
    centre = np.c_[rng.uniform(-1.1, 1.1, (count, 2)), rng.uniform(-0.5, 0.5, count)]
    angle = rng.uniform(0, 2 * np.pi, count)[:, None] + np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    stretch = rng.uniform(0.7, 1.4, (count, 1))  # some long, some squat; area kept
    r = side / np.sqrt(3)
    corners = np.stack([r * stretch * np.cos(angle), r / stretch * np.sin(angle), np.zeros_like(angle)], axis=2)
    v = (centre[:, None, :] + corners).reshape(-1, 3)
    _write_ply(path, v, np.arange(3 * count).reshape(-1, 3))
    return path


def rock_mesh(path: Path, rings: int = 120, segments: int = 240, seed: int = 3) -> Path:
    """A scan-like stone: a jittered UV sphere with fractal radial relief, anisotropically scaled.

    Irregular triangles of varying size and shape, slivers at the poles,
    concavities that hide parts of the surface: what a scanned object looks
    like to a rasterizer. About 4 * rings * segments triangles (113k by default).
    """
    if path.exists():
        return path
    import trimesh

    rng = np.random.default_rng(seed)
    sphere = trimesh.creation.uv_sphere(radius=1.0, count=[rings, segments])
    v = np.asarray(sphere.vertices, np.float64)
    f = np.asarray(sphere.faces, np.int64)
    # jitter within a fraction of the local vertex spacing, so that no triangle folds over
    spacing = np.minimum(np.pi / rings, 2 * np.pi * np.sqrt(np.maximum(0.0, 1 - v[:, 2] ** 2)) / segments)
    u = v + rng.normal(0.0, 1.0, v.shape) * (0.12 * spacing)[:, None]
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    relief = np.zeros(len(u))
    for octave in range(6):
        for _ in range(4):
            k = rng.normal(size=3)
            k *= (1.5 * 2.0**octave) / np.linalg.norm(k)
            relief += 0.09 * 0.55**octave * np.sin(u @ k + rng.uniform(0, 2 * np.pi))
    v = u * (1.0 + relief)[:, None] * np.array([1.0, 0.8, 0.65])
    _write_ply(path, v, f)
    return path


def bench_scene(name: str, data: Path, quick: bool):
    """The Scene of a bench row (its image size is set per row)."""
    from polyshade.scene.format import Camera, Image, Material, Object, Scene

    material = Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=32.0)
    image = Image(width=256, height=256)
    if name.startswith("ico"):
        sub = int(name[3:])
        return Scene(image=image, camera=Camera(eye=(0.0, 0.0, 2.6), fov_y=45.0), lights=_lights(),
                     objects=[Object(primitive="icosphere", params={"subdivisions": sub}, material=material)])
    if name == "soup2k":
        path = soup_mesh(data / ("soup200.ply" if quick else "soup2k.ply"), count=200 if quick else 2000)
        return Scene(image=image, camera=Camera(eye=(0.0, 0.0, 3.0), fov_y=45.0), lights=_lights(),
                     objects=[Object(mesh=str(path), material=material)])
    if name in ("fullscreen", "fullscreen4"):
        # orthographic, the square plane a little larger than the view: two triangles, every pixel;
        # fullscreen4: under four point lights (the Phong shade pass's goal)
        lights = _lights() if name == "fullscreen" else _four_point_lights()
        return Scene(image=image, camera=Camera(type="orthographic", eye=(0.0, 0.0, 3.0), height=2.0),
                     lights=lights, objects=[Object(primitive="plane", params={"size": 2.2}, material=material)])
    if name == "mesh10m":
        # a UV sphere of 4 * 1120 * 2240 = 10,035,200 triangles, drawn in chunks of faces
        return Scene(image=image, camera=Camera(eye=(0.0, 0.0, 2.6), fov_y=45.0), lights=_lights(),
                     objects=[Object(primitive="uv_sphere", params={"rings": 1120, "segments": 2240},
                                     material=material)])
    if name == "rock":
        path = rock_mesh(data / "rock_small.ply", rings=20, segments=24) if quick else rock_mesh(data / "rock.ply")
        return Scene(image=image, camera=Camera(eye=(0.3, 0.5, 2.8), fov_y=45.0), lights=_lights(),
                     objects=[Object(mesh=str(path), rotate=(-60.0, 20.0, 0.0), material=material)])
    raise ValueError(name)


# -- measuring --------------------------------------------------------------------


def _scene_bytes(renderer, prep, **settings) -> int:
    """Bytes of buffers and images held by the scene made ready for ``prep`` with ``settings`` (kept, so not made again)."""
    return int(renderer.upload(prep, **settings).allocated_bytes)


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kilobytes


def measure(renderers, preps: dict, frames: int, warmup: int, outputs: dict | None = None) -> dict:
    """Medians per backend of ``preps`` ({backend: Prepared}); the backends' frames alternate,
    so that a change in the machine's speed hits both alike. ``renderers``: one Renderer
    per backend ({backend: Renderer}): once lavapipe has drawn with a graphics pipeline in
    a context, its compute timestamps in that context land one dispatch late (the totals
    stay right, the per-pass split does not), so each backend keeps a context of its own.
    ``outputs``: extra runs {label: (backend, render keyword arguments)}, e.g. the 8-bit
    output of the compute backend, measured in the same alternation."""
    if not isinstance(renderers, dict):
        renderers = {b: renderers for b in preps}
    runs = {b: (b, {}) for b in preps}
    runs.update(outputs or {})
    for _ in range(warmup):
        for label, (backend, kw) in runs.items():
            renderers[backend].render(preps[backend], **kw)
    samples = {b: {"gpu": [], "wall": [], "readback": [], "driver": [], "python": [], "copy": [], "passes": {}}
               for b in runs}
    for _ in range(frames):
        for label, (backend, kw) in runs.items():
            s = samples[label]
            f = renderers[backend].render(preps[backend], **kw)
            s["gpu"].append(f.gpu_ms)
            s["wall"].append(f.wall_ms)
            s["readback"].append(f.wall_ms - f.submit_ms)
            # the host time split three ways
            s["driver"].append(f.submit_ms - f.gpu_ms)
            s["python"].append(f.wall_ms - f.submit_ms - f.readback_ms)
            s["copy"].append(f.readback_ms)
            s["chunks"] = f.chunks
            for k, v in f.timings.items():
                s["passes"].setdefault(k, []).append(v)
    med = statistics.median
    out = {}
    for label, s in samples.items():
        backend = runs[label][0]
        out[label] = {
            "gpu": med(s["gpu"]), "wall": med(s["wall"]), "host": med(w - g for w, g in zip(s["wall"], s["gpu"])),
            "readback": med(s["readback"]), "passes": {k: med(v) for k, v in s["passes"].items()},
            "buffers_mb": _scene_bytes(renderers[backend], preps[backend], **runs[label][1]) / 2**20, "maxrss_mb": _maxrss_mb(),
            "chunks": s["chunks"],
            **{k: med(s[k]) for k in ("driver", "python", "copy")},
        }
    return out


def time_reference(prep, runs: int = 3) -> float:
    from polyshade.science import reference

    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        reference.render(prep)
        times.append(1e3 * (time.perf_counter() - t0))
    return statistics.median(times)


# -- reporting --------------------------------------------------------------------


def _table(header, rows) -> str:
    def fmt(v):
        return f"{v:.2f}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


RESULT_HEADER = ["scene", "triangles", "size", "mode", "backend", "GPU ms", "wall ms", "host ms", "readback ms",
                 "passes (GPU ms)", "buffers MB", "peak RSS MB", "chunks"]
RGBA8_HEADER = ["scene", "triangles", "size", "mode", "float wall ms", "float host ms", "float copy ms",
                "rgba8 GPU ms", "rgba8 wall ms", "rgba8 host ms", "rgba8 driver ms", "rgba8 Python ms",
                "rgba8 copy ms", "shade float / rgba8 ms"]
RATIO_HEADER = ["scene", "triangles", "size", "mode", "compute GPU ms", "graphics GPU ms", "GPU ratio",
                "compute wall ms", "graphics wall ms", "wall ratio", "reference ms"]


def result_rows(results):
    rows = []
    for r in results:
        if r["backend"] not in BACKENDS:
            continue
        passes = ", ".join(f"{k} {v:.2f}" for k, v in r["passes"].items())
        rows.append([r["scene"], r["triangles"], _size(r), r["mode"], r["backend"], r["gpu"], r["wall"],
                     r["host"], r["readback"], passes, r["buffers_mb"], r["maxrss_mb"], r["chunks"]])
    return rows


def _size(r) -> str:
    """A row's image size: N² where square (every built-in row), W x H otherwise."""
    h = r.get("height", r["size"])
    return f"{r['size']}²" if h == r["size"] else f"{r['size']}x{h}"


GOAL_HEADER = ["goal (1024²)", "scene", "flat", "gouraud", "phong", "target", "met"]


def goal_rows(results):
    """The issue's goals, each as measured in this run, and by how much each is met or missed."""
    by = {(r["scene"], r["size"], r["mode"], r["backend"]): r for r in results}
    rows = []

    def ratio(scene, mode):
        c, g = by.get((scene, 1024, mode, "compute")), by.get((scene, 1024, mode, "graphics"))
        return None if c is None or g is None else g["gpu"] / c["gpu"]

    for label, scene, target in (("1M+ triangles of ~1 px: GPU ratio", "ico8", 4.0),
                                 ("~100k triangles of ~10 px: GPU ratio", "ico6", 2.0),
                                 ("~100k triangles of ~10 px: GPU ratio", "rock", 2.0),
                                 ("2k triangles of ~500 px: GPU ratio", "soup2k", 0.7),
                                 ("two triangles covering the screen: GPU ratio", "fullscreen", 0.67)):
        values = [ratio(scene, m) for m in MODES]
        if all(v is None for v in values):
            continue
        met = [v >= target for v in values if v is not None]
        worst = min(v for v in values if v is not None)
        verdict = "yes" if all(met) else f"no: worst {worst:.2f}, {100 * (target - worst) / target:.0f}% short"
        rows.append([label, scene, *("-" if v is None else f"{v:.2f}" for v in values), f">= {target}", verdict])
    shade = by.get(("fullscreen4", 1024, "phong", "compute"))
    if shade is not None:
        ms = shade["passes"].get("shade", 0.0)
        rows.append(["Phong shade pass, 4 point lights, every pixel: ms", "fullscreen4", "-", "-", f"{ms:.2f}",
                     "<= 4", "yes" if ms <= 4 else f"no: {ms / 4:.1f}x the target"])
    for label, key, target in (("re-render Python ms (8-bit output)", "python", 0.2),
                               ("8-bit image readback ms", "copy", 1.0)):
        values = [by.get(("fullscreen", 1024, m, "compute rgba8"), {}).get(key) for m in MODES]
        if all(v is None for v in values):
            continue
        worst = max(v for v in values if v is not None)
        rows.append([label, "fullscreen", *("-" if v is None else f"{v:.2f}" for v in values), f"<= {target}",
                     "yes" if worst <= target else f"no: worst {worst:.2f}, {worst / target:.1f}x the target"])
    return rows


def rgba8_rows(results):
    """The compute backend's float output against its 8-bit output (output="rgba8"), same rows."""
    by = {(r["scene"], r["size"], r["mode"], r["backend"]): r for r in results}
    rows = []
    for r in results:
        e = by.get((r["scene"], r["size"], r["mode"], "compute rgba8"))
        if r["backend"] != "compute" or e is None:
            continue
        shade = f"{r['passes'].get('shade', 0.0):.2f} / {e['passes'].get('shade', 0.0):.2f}"
        rows.append([r["scene"], r["triangles"], _size(r), r["mode"], r["wall"], r["host"], r["copy"],
                     e["gpu"], e["wall"], e["host"], e["driver"], e["python"], e["copy"], shade])
    return rows


def ratio_rows(results, reference_ms):
    by = {(r["scene"], r["size"], r["mode"], r["backend"]): r for r in results}
    rows = []
    for r in results:
        if r["backend"] != "compute":
            continue
        g = by.get((r["scene"], r["size"], r["mode"], "graphics"))
        if g is None:
            continue
        ref = reference_ms.get((r["scene"], r["size"], r["mode"]))
        rows.append([r["scene"], r["triangles"], _size(r), r["mode"], r["gpu"], g["gpu"], g["gpu"] / r["gpu"],
                     r["wall"], g["wall"], g["wall"] / r["wall"], "-" if ref is None else ref])
    return rows


def plot(results, out_dir: Path, size_for_triangles: int) -> list[Path]:
    """Two log-log PNGs: GPU ms against triangles (at one size), against pixels (per scene)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    colors = dict(zip(MODES, ("tab:blue", "tab:green", "tab:red", "tab:orange", "tab:purple")))
    style = {"compute": "-", "graphics": "--"}
    written = []

    def guide(ax, x, y, label):
        """A dotted line of slope 1 (cost proportional to x) through (x, y), over two decades below."""
        xs = np.array([x / 100.0, x])
        ax.plot(xs, y * xs / x, ":", color="grey", linewidth=1.2)
        ax.annotate(label, (xs[0], y / 100.0), fontsize=7, color="grey", textcoords="offset points", xytext=(2, 4))

    fig, ax = plt.subplots(figsize=(7, 5))
    for mode in MODES:
        for backend in BACKENDS:
            # fullscreen4 is fullscreen under other lights: not a point of its own on this axis
            rows = sorted((r for r in results if r["size"] == size_for_triangles and r["mode"] == mode
                           and r["backend"] == backend and r["scene"] != "fullscreen4"), key=lambda r: r["triangles"])
            if rows:
                ax.plot([r["triangles"] for r in rows], [r["gpu"] for r in rows], style[backend], marker="o",
                        color=colors[mode], label=f"{backend} {mode}")
                for r in rows if mode == "phong" and backend == "compute" else []:
                    ax.annotate(r["scene"], (r["triangles"], r["gpu"]), fontsize=7, textcoords="offset points",
                                xytext=(3, -10))
    top = max((r for r in results if r["size"] == size_for_triangles and r["backend"] == "compute"
               and r["mode"] == "phong"), key=lambda r: r["triangles"], default=None)
    if top is not None and top["triangles"] >= 1000:
        guide(ax, top["triangles"], top["gpu"], "cost proportional to triangles")
    ax.set(xscale="log", yscale="log", xlabel="triangles", ylabel="GPU ms per frame (median)",
           title=f"Time against triangle count, {size_for_triangles}x{size_for_triangles}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    path = out_dir / "benchmarks_triangles.png"
    fig.tight_layout()
    try:  # the plots are the command's own, replaced on each run
        publish(path, lambda f: fig.savefig(f, format="png", dpi=110), force=True)
    finally:
        plt.close(fig)
    written.append(path)

    scenes = list(dict.fromkeys(r["scene"] for r in results))
    fig, ax = plt.subplots(figsize=(7, 5))
    cmap = plt.get_cmap("tab10")
    for i, scene in enumerate(scenes):
        for backend in BACKENDS:
            rows = sorted((r for r in results if r["scene"] == scene and r["mode"] == "phong"
                           and r["backend"] == backend), key=lambda r: r["size"])
            if len(rows) > 1:
                ax.plot([r["size"] ** 2 for r in rows], [r["gpu"] for r in rows], style[backend], marker="o",
                        color=cmap(i), label=f"{scene} {backend}")
    full = max((r for r in results if r["scene"] == "fullscreen" and r["backend"] == "compute"
                and r["mode"] == "phong"), key=lambda r: r["size"], default=None)
    if full is not None and full["size"] >= 256:
        guide(ax, full["size"] ** 2, full["gpu"], "cost proportional to pixels")
    ax.set(xscale="log", yscale="log", xlabel="pixels", ylabel="GPU ms per frame (median)",
           title="Time against pixel count, phong (solid: compute, dashed: graphics)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    path = out_dir / "benchmarks_pixels.png"
    fig.tight_layout()
    try:  # the plots are the command's own, replaced on each run
        publish(path, lambda f: fig.savefig(f, format="png", dpi=110), force=True)
    finally:
        plt.close(fig)
    written.append(path)
    return written


# -- command ----------------------------------------------------------------------


def add_parser(subparsers):
    p = subparsers.add_parser("bench", help="time the compute backend against lavapipe's graphics pipeline")
    p.add_argument("files", nargs="*", metavar="SCENE.toml",
                   help="time these scene files (in both backends, at their own size unless --sizes) instead of "
                        "the built-in rows; writes only with --out")
    p.add_argument("--quick", action="store_true", help="small scenes at 96x96, 1 + 3 frames, writes nothing (CI)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--sizes", type=int, nargs="+", help="square image sizes (default 256 1024 4096)")
    p.add_argument("--scenes", nargs="+", help=f"of {', '.join(FULL_SCENES)}")
    p.add_argument("--modes", nargs="+", help="flat gouraud phong")
    p.add_argument("--frames", type=int, help="timed frames per row (default 7)")
    p.add_argument("--warmup", type=int, help="untimed frames first (default 2)")
    p.add_argument("--reference-sizes", type=int, nargs="*", help="sizes at which the float64 reference is timed (default 256)")
    p.add_argument("--out", help="Markdown file whose 'bench' section gets the results (default docs/benchmarks.md)")
    p.add_argument("--plots", help="directory for the scaling plots (default: that of --out)")
    p.add_argument("--data", help="directory of the generated meshes (default bench/data)")
    p.add_argument("--skip", nargs="+", default=[], metavar="SCENE:SIZE", help="leave these rows out, e.g. ico8:4096")
    p.add_argument("--no-write", action="store_true", help="print the tables only")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")


def _settings(args):
    from polyshade.errors import InputError

    quick = args.quick
    s = argparse.Namespace(
        quick=quick,
        sizes=args.sizes or ([None] if args.files else [96] if quick else [256, 1024, 4096]),
        scenes=list(args.files) or args.scenes or list(QUICK_SCENES if quick else FULL_SCENES),
        modes=args.modes or list(MODES),
        frames=args.frames or (3 if quick else 7),
        warmup=args.warmup if args.warmup is not None else (1 if quick else 2),
        reference_sizes=args.reference_sizes if args.reference_sizes is not None else ([96] if quick else [256]),
        write=not args.no_write and (args.out is not None or not (quick or args.files)),
        out=Path(args.out) if args.out else ROOT / "docs" / "benchmarks.md",
        data=Path(args.data) if args.data else ROOT / "bench" / "data",
        skip=set(args.skip),
    )
    s.plots = Path(args.plots) if args.plots else s.out.parent
    if args.files and args.scenes:
        raise InputError("--scenes: the built-in rows or scene files, not both")
    for name in s.scenes:
        if args.files:
            from polyshade.scene.format import Scene

            Scene.load(name)  # a bad file is refused here, in one line, before any timing
        elif name not in FULL_SCENES:
            raise InputError(f"--scenes: unknown scene {name!r} (one of: {', '.join(FULL_SCENES)})")
    for mode in s.modes:
        if mode not in MODES:
            raise InputError(f"--modes: unknown mode {mode!r}")
    if any(n is not None and (n < 1 or n > 16384) for n in s.sizes):
        raise InputError("--sizes: each size must be 1..16384")
    if s.frames < 1 or s.warmup < 0:
        raise InputError("--frames must be >= 1 and --warmup >= 0")
    return s


def run(args) -> int:
    from polyshade.scene.prepare import prepare
    from polyshade.render.renderer import Renderer

    s = _settings(args)
    results, reference_ms = [], {}
    t_start = time.perf_counter()
    # the two backends' scenes of the row being measured, no more: memory stays that of the row
    # the compute renderer keeps the row's float and 8-bit variants
    rows = sum(len([z for z in s.sizes if f"{n}:{z}" not in s.skip and z in SIZES_OF.get(n, (z,))]) * len(s.modes)
               for n in s.scenes)
    with Renderer(device=args.device, keep_scenes=2) as r, Renderer(device=args.device, keep_scenes=1) as rg, \
            Progress(rows, "bench", args.quiet) as progress:
        info = r.ctx.info
        renderers = {"compute": r, "graphics": rg}
        for name in s.scenes:
            user = name.endswith(".toml")  # a user's scene file: prepared at each size, its aspect kept right
            base = None if user else prepare(bench_scene(name, s.data, s.quick))  # projection: the aspect only
            backends = ("compute",) if name in COMPUTE_ONLY else BACKENDS
            for size in s.sizes:
                if f"{name}:{size}" in s.skip or size not in SIZES_OF.get(name, (size,)):
                    continue
                if user:
                    from polyshade.scene.format import Scene

                    scene = Scene.load(name)
                    base = prepare(scene if size is None else scene.replace(width=size, height=size))
                tris = len(base.faces)
                for mode in s.modes:
                    preps = {b: dataclasses.replace(base, mode=mode, backend=b, **({} if user else
                                                                                  {"width": size, "height": size}))
                             for b in backends}
                    eight = {"compute rgba8": ("compute", {"output": "rgba8"})}
                    for backend, m in measure(renderers, preps, s.frames, s.warmup, eight).items():
                        m.update(scene=Path(name).name if user else name, triangles=tris,
                                 size=base.width if size is None else size, height=base.height if user else size,
                                 mode=mode,
                                 backend=backend)
                        results.append(m)
                        if not args.quiet:
                            print(f"{name} {tris} {size}² {mode} {backend}: GPU {m['gpu']:.2f} ms, "
                                  f"wall {m['wall']:.2f} ms ({time.perf_counter() - t_start:.0f} s)", file=sys.stderr,
                                  flush=True)
                    progress.update()
                    if size in s.reference_sizes and not user:
                        prep = dataclasses.replace(base, width=size, height=size, mode=mode)
                        reference_ms[(name, size, mode)] = time_reference(prep, runs=1 if s.quick else 3)
            del base

    ratio_table = _table(RATIO_HEADER, ratio_rows(results, reference_ms))
    result_table = _table(RESULT_HEADER, result_rows(results))
    rgba8_table = _table(RGBA8_HEADER, rgba8_rows(results))
    goal_table = _table(GOAL_HEADER, goal_rows(results))
    if not args.files:  # the goals are the built-in rows'
        print("## goals\n")
        print(goal_table)
    print("\n## compute against graphics\n")
    print(ratio_table)
    print("\n## every row\n")
    print(result_table)
    print("\n## 8-bit output\n")
    print(rgba8_table)
    if not s.write:
        return 0

    from polyshade.science import report

    machine = report.machine(info)
    written = plot(results, s.plots, 1024 if 1024 in s.sizes else max(s.sizes))
    body = _body(s, machine, goal_table, ratio_table, result_table, rgba8_table, written, s.out.parent,
                 time.perf_counter() - t_start)
    report.write_section(s.out, "bench", body)
    print(f"wrote {s.out}" + "".join(f", {p}" for p in written), file=sys.stderr)
    return 0


def _body(s, machine, goal_table, ratio_table, result_table, rgba8_table, plots, doc_dir: Path,
          seconds: float) -> str:
    skipped = (f" Rows left out (too slow for this run): {', '.join(sorted(s.skip))}." if s.skip else "")
    images = "\n".join(f"![{p.stem}]({os.path.relpath(p, doc_dir)})" for p in plots)
    return f"""## Compute against graphics (`polyshade bench`)

Machine: {machine}.

Each row renders one Prepared scene with both backends in the same process,
their frames alternating: {s.warmup} warm-up frames each, then the median of
{s.frames} frames each. GPU ms is the sum of the timestamp spans of a frame; wall ms is
`Renderer.render` from call to returned Frame; host ms = wall - GPU; readback
ms is the host time after the fence (timestamps, the mapped colour and key
buffers copied into numpy, keys mapped to face ids). **GPU ratio = graphics
GPU ms / compute GPU ms**: above 1 the compute backend is faster, below 1 the
graphics pipeline is (wall ratio likewise). The float64 reference is timed
at {", ".join(f"{n}²" for n in s.reference_sizes) or "no size"} (median of 3 runs).
Peak RSS is the process's peak so far (monotone over the run); buffers MB are
the scene's own buffers and images. The machine is shared and its speed
swings; compare only within one run. Total run time {seconds / 60:.0f} min.{skipped}

Scenes: `ico4`, `ico6`, `ico8` are icospheres of 5k, 82k and 1.3M triangles
filling most of the image; `soup2k` 2,000 separate triangles of ~500 px each
at 1024² over about one layer of overdraw; `fullscreen` two triangles
covering every pixel (orthographic); `rock` a 113k-triangle scan-like stone
read from a PLY file (generated by the bench into bench/data/ if missing:
a jittered UV sphere with fractal relief). Light: one directional and one
point light. `mesh10m` is a 10-million-triangle UV sphere (4 x 1120 x 2240
faces), compute backend only: the graphics backend keeps its faces in one
storage buffer, which cannot hold them. `fullscreen4` is `fullscreen` under
four point lights, for the Phong shade pass's goal.

### Goals

Each goal as measured in this run (GPU ratio = graphics / compute, per
mode), and by how much it is missed where it is.

{goal_table}

### Compute against graphics

{ratio_table}

{images}

### Every row

`chunks`: the chunks of faces the scene was drawn in (one set of buffers
each, every buffer within maxStorageBufferRange); `mesh10m` is the only
scene that needs more than one.

{result_table}

### 8-bit output

The compute backend's rows again with `output="rgba8"`: the shade pass
writes the packed 8-bit image (bit for bit the codes the host makes from
the float colours) and only those 4 bytes a pixel are read back, instead of
16 bytes of float colour and 8 of visibility key. Host ms = wall - GPU,
split three ways: driver ms (from vkQueueSubmit to the fence, less the
GPU timestamps: lavapipe's own submission and wake-up), Python ms
(polyshade's code of a re-render: scene lookup, submit, counters,
timestamps, Frame) and copy ms (the image copied out of the mapped
buffer: the readback).

{rgba8_table}
"""

"""``polyshade render``: a scene file (or the built-in demo) to PNG, and ``--raw`` float32."""

from __future__ import annotations

import sys
from pathlib import Path

from polyshade.cli import render_batch
from polyshade.cli.output import add_define_option, check_output, number_or_text, shader_defines
from polyshade.cli.progress import Progress, Ticker
from polyshade.errors import InputError
from polyshade.files import publish_all
import polyshade.scene.limits as limits
from polyshade.render.images import FORMATS, exr_bytes, npy_bytes, png_bytes, quantize16
from polyshade.science import auto
from polyshade.shading.modes import AUTO


def add_parser(sub):
    r = sub.add_parser("render", help="render a scene file (or the built-in demo) to PNG")
    r.add_argument("scene", nargs="*", help="scene TOML file(s); none renders the built-in demo; several, --mode all "
                                            "or an [animation] make a batch (docs/batch.md)")
    r.add_argument("-o", "--output", help="image to write: .png (8-bit, or 16 with --png16) or .exr (linear float32) "
                                          "(default: SCENE.png, or demo.png)")
    r.add_argument("--png16", action="store_true", help="write the PNG with 16 bits a channel")
    r.add_argument("--raw", help="also write the linear float32 colours (H, W, 3) to this .npy")
    r.add_argument("--mode", help="flat | gouraud | phong | auto | all (every mode, a batch)")
    r.add_argument("--tolerance", help="mode auto: largest error, linear (0.004) or 8-bit steps ('1 steps')")
    r.add_argument("--width", type=int)
    r.add_argument("--height", type=int)
    r.add_argument("--precision", help="fp16 | fp32 | fp64")
    r.add_argument("--arithmetic", help="exact | fast: cheaper pow and normalization, of bounded error")
    r.add_argument("--interpolation", help="perspective | screen")
    r.add_argument("--samples", type=int, help="k: k x k supersampling with a box filter (anti-aliasing), 1..16")
    r.add_argument("--raster", help="barycentric | scanline")
    r.add_argument("--rasterizer", help="atomic | tiled: how visibility is found (the same bits either way)")
    r.add_argument("--interpolants", help="weights | planes: plane equations of the interpolated values, set up "
                                          "once a triangle (rounds differently from the default weights)")
    r.add_argument("--backend", help="compute | graphics")
    r.add_argument("--lighting", help="lighting model: phong (default), another registered name, "
                                      "a .glsl file (its numpy twin the .py beside it) or module:name")
    r.add_argument("--lighting-twin", help="the numpy twin of a --lighting .glsl file, where it is not beside it")
    r.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    add_define_option(r)
    r.add_argument("--aov", help="also write these per-pixel outputs beside -o (OUT_depth.npy, ...): "
                                 + ", ".join(AOVS))
    r.add_argument("--aov-format", choices=("npy", "exr"), default="npy", help="file format of --aov (default npy)")
    r.add_argument("--fit", action="store_true", help="frame the scene's bounding sphere even where the camera names "
                                                    "an eye (keeping its direction)")
    r.add_argument("--quiet", action="store_true", help="no progress on stderr for long renders")
    r.add_argument("--strict", action="store_true", help="exit 2 where nothing, or not every object, reaches the image")
    r.add_argument("--max-memory", metavar="SIZE", help="refuse a scene estimated to need more memory than this "
                                                        "(e.g. 2G; default: the memory available)")
    r.add_argument("-f", "--force", action="store_true", help="overwrite existing output files")
    render_batch.add_options(r)


def run(args) -> int:
    limits.set_max_memory(args.max_memory)
    try:
        return _run(args)
    finally:
        limits.set_max_memory(None)  # the limit is this command's, not the process's (main() may be called again)


def _run(args) -> int:
    import numpy as np

    from polyshade.scene.demo import DEMO_MODES, demo_scene
    from polyshade.render.frame import quantize
    from polyshade.render.renderer import Renderer
    from polyshade.scene.format import Scene

    if render_batch.wanted(args):
        return render_batch.run(args)
    args.scene = args.scene[0] if args.scene else None
    inputs = []
    if args.scene:
        scene = Scene.load(args.scene)
        inputs.append(Path(args.scene))
        inputs += [Path(o.mesh) for o in scene.objects if o.mesh]
        default_out = Path(args.scene).with_suffix(".png").name
    else:
        scene = demo_scene()
        default_out = "demo.png"
    out = check_output(args.output or default_out, "-o", args.force, inputs)
    if out.suffix.lower() not in FORMATS:
        raise InputError(f"-o {out}: polyshade writes {' or '.join(FORMATS.values())}; name the file "
                         f"{' or '.join(FORMATS)}")
    if args.png16 and out.suffix.lower() != ".png":
        raise InputError(f"--png16: for a .png output, not {out.name}")
    raw = check_output(args.raw, "--raw", args.force, inputs) if args.raw else None
    if raw is not None and raw.suffix.lower() != ".npy":
        raise InputError(f"--raw {raw}: the raw colours are a numpy array; name the file .npy")
    aovs = _aov_paths(args.aov, out, args.force, inputs, args.aov_format)
    if raw is not None and raw.resolve() == out.resolve():
        raise InputError(f"--raw {args.raw}: same file as -o")
    scene = scene.replace(width=args.width, height=args.height, precision=args.precision, arithmetic=args.arithmetic,
                          interpolation=args.interpolation, mode=args.mode, raster=args.raster,
                          rasterizer=args.rasterizer, interpolants=args.interpolants,
                          tolerance=number_or_text(args.tolerance),
                          backend=args.backend, lighting=args.lighting, lighting_twin=args.lighting_twin,
                          fit=True if args.fit else None, samples=args.samples)
    modes = [scene.render.mode] if (args.scene or args.mode) else list(DEMO_MODES)

    with Renderer(device=args.device, shader_defines=shader_defines(args.define)) as r:
        frames = []
        for m in modes:
            with Ticker(f"render {m}", args.quiet) as ticker:  # a line on stderr if it takes more than 2 s
                frames.append(auto.render(r, scene) if m == AUTO else
                              r.render(scene, mode=m, on_band=_progress(m, args.quiet, ticker)))
        device = r.device_name
    problems = _report(frames[0], scene)
    if problems and args.strict:
        raise InputError(f"--strict: {problems[0]}; nothing written")
    color = np.concatenate([f.color for f in frames], axis=1)
    # every file made in memory first, then written together (polyshade.files.publish_all): a failure
    # leaves none of them, and the existence check is made again as each takes its name
    if out.suffix.lower() == ".exr":
        items = [(out, exr_bytes({"RGB": color}), "-o")]  # linear float32, as rendered
    else:
        items = [(out, png_bytes(quantize16(color, scene.image.srgb) if args.png16
                                 else quantize(color, scene.image.srgb)), "-o")]
    if raw is not None:
        items.append((raw, npy_bytes(color.astype(np.float32)), "--raw"))
    for name, path in aovs.items():  # the first frame's (the demo's: flat)
        value = np.ascontiguousarray(getattr(frames[0], AOVS[name]))
        data = exr_bytes({AOV_CHANNELS[name]: value}) if path.suffix == ".exr" else npy_bytes(value)
        items.append((path, data, "--aov"))
    written = publish_all(items, force=args.force)
    for m, f in zip(modes, frames):
        if f.auto is not None:
            print(f.auto.summary())
            m = f.auto.mode
        passes = ", ".join(f"{k} {v:.2f}" for k, v in f.timings.items())
        compiled = f", {f.compile_ms:.0f} ms compiling first" if f.compile_ms else ""
        print(f"{m}: {f.width}x{f.height}, {f.gpu_ms:.2f} ms GPU ({passes}), {f.wall_ms:.1f} ms wall{compiled}")
    print(f"wrote {', '.join(str(p) for p in written)} on {device}")
    return 0


# --aov name -> Frame attribute: depth (H, W) float32 in [0, 1], distance (H, W) float64 world
# units from the eye, position and normal (H, W, 3) float64 world space, id (H, W) int64 face index
AOVS = {"depth": "depth", "distance": "distance", "position": "position", "normal": "normal", "id": "visibility"}
# their EXR channels: one float32 channel or an RGB triple; id as uint32 (background 4294967295)
AOV_CHANNELS = {"depth": "Z", "distance": "Z", "position": "RGB", "normal": "RGB", "id": "id"}


def _aov_paths(spec, out: Path, force: bool, inputs, fmt: str = "npy") -> dict:
    """The path of each --aov output, checked before any work."""
    if not spec:
        return {}
    names = [n.strip() for n in spec.split(",") if n.strip()]
    bad = [n for n in names if n not in AOVS]
    if bad or not names:
        raise InputError(f"--aov {spec}: unknown output {bad[0] if bad else '(none)'!r} (any of: {', '.join(AOVS)})")
    return {n: check_output(str(out.with_name(f"{out.stem}_{n}.{fmt}")), "--aov", force, inputs) for n in names}


def _progress(mode: str, quiet: bool, ticker: Ticker):
    """A callback showing the bands of a long render (polyshade.cli.progress), made at the first band;
    the bar then takes over from the ticker's elapsed time."""
    state = {}

    def on_band(done: int, total: int):
        if "bar" not in state:
            ticker.stop()
            state["bar"] = Progress(total, f"render {mode} (bands)", quiet)
        state["bar"].update()
        if done == total:
            state["bar"].__exit__(None, None, None)

    return on_band


def _report(frame, scene) -> list:
    """Tell the user, on stderr, what was decided for them and what does not show; returns the problems."""
    for note in frame.notes:
        print(f"polyshade: note: {note}", file=sys.stderr)
    problems = []
    if scene.objects:
        seen = set(frame.objects_seen())
        names = frame.prep.object_names
        if not seen:
            problems.append("nothing of the scene reaches the image (check the camera, or render with --fit)")
        else:
            missing = [f"object[{i}] ({names[i]})" for i in range(len(scene.objects)) if i not in seen]
            if missing:
                problems.append(f"{', '.join(missing)} draw(s) no pixel: outside the view, culled or hidden")
    for p in problems:
        print(f"polyshade: warning: {p}", file=sys.stderr)
    return problems

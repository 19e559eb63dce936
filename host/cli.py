"""The ``polyshade`` command line.

    polyshade render [SCENE] [-o out.png] [--raw out.npy] [--mode M] [--width W]
                     [--height H] [--precision P] [--interpolation I] [--device D] [--force]
    polyshade devices
    polyshade --version
    polyshade stability | tradeoff | compare | plan | bench   (see each --help)

Bad input is one line on stderr and exit status 2; a device, driver or
shader failure is one line and exit status 3. Existing files are never
overwritten without ``--force``.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import __version__
from .errors import InputError, PolyshadeError


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, as for every other bad input
        raise InputError(message)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="polyshade", description="Flat, Gouraud and Phong shading on Vulkan compute.")
    p.add_argument("--version", action="version", version=f"polyshade {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)

    r = sub.add_parser("render", help="render a scene file (or the built-in demo) to PNG")
    r.add_argument("scene", nargs="?", help="scene TOML file; none renders the built-in demo")
    r.add_argument("-o", "--output", help="PNG to write (default: SCENE.png, or demo.png)")
    r.add_argument("--raw", help="also write the linear float32 colours (H, W, 3) to this .npy")
    r.add_argument("--mode", help="flat | gouraud | phong | auto")
    r.add_argument("--tolerance", help="mode auto: largest error, linear (0.004) or 8-bit steps ('1 steps')")
    r.add_argument("--width", type=int)
    r.add_argument("--height", type=int)
    r.add_argument("--precision", help="fp16 | fp32 | fp64")
    r.add_argument("--interpolation", help="perspective | screen")
    r.add_argument("--raster", help="barycentric | scanline")
    r.add_argument("--backend", help="compute | graphics")
    r.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    r.add_argument("-f", "--force", action="store_true", help="overwrite existing output files")

    sub.add_parser("devices", help="list the Vulkan devices")
    for name, module in _extra_commands().items():
        module.add_parser(sub)
    return p


# Further subcommands live in their own modules, polyshade.cmd_<name>, each
# with add_parser(subparsers) and run(args) -> exit status.
EXTRA_COMMANDS = ("stability", "tradeoff", "compare", "plan", "bench")


def _extra_commands() -> dict:
    import importlib
    import importlib.util

    found = {}
    for name in EXTRA_COMMANDS:
        if importlib.util.find_spec(f"{__package__}.cmd_{name}") is not None:
            found[name] = importlib.import_module(f"{__package__}.cmd_{name}")
    return found


def check_output(path: str, flag: str, force: bool, inputs: list[Path] = ()) -> Path:
    """The output path, unless writing it would lose something the user has (exit 2)."""
    return _check_output(path, flag, force, list(inputs))


def _check_output(path: str, flag: str, force: bool, inputs: list[Path]) -> Path:
    out = Path(path)
    if any(out.resolve() == i.resolve() for i in inputs):
        raise InputError(f"{flag} {path}: that is an input file; refusing to overwrite it")
    if out.exists() and not force:
        raise InputError(f"{flag} {path}: file exists; pass --force to overwrite it")
    if out.is_dir():
        raise InputError(f"{flag} {path}: is a directory")
    if not out.parent.exists():
        raise InputError(f"{flag} {path}: directory {out.parent} does not exist")
    return out


def _render(args) -> int:
    import numpy as np

    from .demo import DEMO_MODES, demo_scene
    from .frame import quantize
    from .renderer import Renderer
    from .scene import Scene

    inputs = []
    if args.scene:
        scene = Scene.load(args.scene)
        inputs.append(Path(args.scene))
        inputs += [Path(o.mesh) for o in scene.objects if o.mesh]
        default_out = Path(args.scene).with_suffix(".png").name
    else:
        scene = demo_scene()
        default_out = "demo.png"
    out = _check_output(args.output or default_out, "-o", args.force, inputs)
    raw = _check_output(args.raw, "--raw", args.force, inputs) if args.raw else None
    if raw is not None and raw.resolve() == out.resolve():
        raise InputError(f"--raw {args.raw}: same file as -o")
    scene = scene.replace(width=args.width, height=args.height, precision=args.precision,
                          interpolation=args.interpolation, mode=args.mode, raster=args.raster,
                          tolerance=_number_or_text(args.tolerance),
                          backend=args.backend)
    modes = [scene.render.mode] if (args.scene or args.mode) else list(DEMO_MODES)

    with Renderer(device=args.device) as r:
        frames = [r.render(scene, mode=m) for m in modes]
        device = r.device_name
    color = np.concatenate([f.color for f in frames], axis=1)
    from PIL import Image

    Image.fromarray(quantize(color, scene.image.srgb), "RGB").save(out)
    if raw is not None:
        np.save(raw, color.astype(np.float32))
    for m, f in zip(modes, frames):
        if f.auto is not None:
            print(f.auto.summary())
            m = f.auto.mode
        passes = ", ".join(f"{k} {v:.2f}" for k, v in f.timings.items())
        print(f"{m}: {f.width}x{f.height}, {f.gpu_ms:.2f} ms GPU ({passes}), {f.wall_ms:.1f} ms wall")
    print(f"wrote {out}" + (f" and {raw}" if raw else "") + f" on {device}")
    return 0


def _number_or_text(value):
    if value is None:
        return None
    try:
        return float(value)
    except ValueError:
        return value


def _devices(_args) -> int:
    from .context import list_devices

    for d in list_devices():
        feats = ", ".join(n for n, ok in (("fp64", d.float64), ("fp16", d.float16), ("int64 atomics", d.int64_atomics)) if ok)
        print(f"{d.index}: {d.name} [{d.type}, Vulkan {d.api_version}] {feats}")
    return 0


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parser().parse_args(argv)
        if args.command == "render":
            return _render(args)
        if args.command == "devices":
            return _devices(args)
        extra = _extra_commands()
        if args.command in extra:
            return extra[args.command].run(args)
        _parser().print_help()
        return 2
    except PolyshadeError as exc:
        print(f"polyshade: {exc}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())

"""``polyshade serve [SCENE]``: the interactive comparison page in a browser (docs/serve.md).

    polyshade serve [SCENE.toml | FOLDER] [--port 8765] [--host 127.0.0.1] [--lighting MODEL ...]
                    [--device NAME] [--access-log]

Serves the page on 127.0.0.1 (another ``--host`` is warned about) and
prints its address. The page may open the ``*.toml`` files of the folder
given (SCENE's folder, or FOLDER; default: the example scenes) and the
built-in lecture scene, and no other file. ``--lighting`` registers a
lighting model of your own (a .glsl file with its twin beside it, or
module:name) so that the page lists it.
"""

from __future__ import annotations

from pathlib import Path


def add_parser(subparsers):
    p = subparsers.add_parser("serve", help="the interactive comparison page: flat | Gouraud | Phong | truth, live")
    p.add_argument("scene", nargs="?", help="a scene TOML file (its folder is served) or a folder of them")
    p.add_argument("--port", type=int, default=8765, help="TCP port (default 8765; 0: any free port)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--lighting", action="append", default=[],
                   help="a lighting model to offer: a .glsl file (twin beside it) or module:name; repeatable")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    p.add_argument("--access-log", action="store_true", help="log every request (default: errors only)")
    return p


def run(args) -> int:
    from polyshade.errors import InputError
    from polyshade.render.renderer import Renderer
    from polyshade.scene.demo import SCENES_DIR
    from polyshade.serve import app
    from polyshade.serve.state import LECTURE
    from polyshade.shading import models

    if not 0 <= args.port <= 65535:
        raise InputError(f"--port: must be in 0..65535, got {args.port}")
    for spec in args.lighting:
        models.register(models.resolve(spec, Path.cwd()))
    folder, default = SCENES_DIR, LECTURE
    if args.scene:
        path = Path(args.scene)
        if path.is_dir():
            folder = path
        elif path.is_file():
            if path.suffix != ".toml":
                raise InputError(f"{args.scene}: not a .toml scene file")
            folder, default = path.parent, path.name
            from polyshade.scene.format import Scene

            Scene.load(path)  # a broken scene file is reported now, not in the page
        else:
            raise InputError(f"{args.scene}: no such scene file or folder")

    def make_renderer():
        return Renderer(device=args.device, keep_scenes=24)

    return app.serve(folder, default, host=args.host, port=args.port, access_log=args.access_log,
                     make_renderer=make_renderer, announce=lambda line: print(line, flush=True))

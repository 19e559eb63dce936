"""``polyshade plan [SCENE] [--json]``: what the scene requires, per stage.

Prints the scene plan (polyshade.render.plan): the terms present, what varies
across a facet, which modes are exact and why, the work per vertex, facet
and pixel, every buffer with its bytes, and the shader variant. No GPU
work is done.
"""

from __future__ import annotations

import json


def add_parser(sub):
    p = sub.add_parser("plan", help="print what a scene requires: work per stage, buffers, variant, exactness")
    p.add_argument("scene", nargs="?", help="scene TOML file; none: the built-in demo")
    p.add_argument("--mode", help="flat | gouraud | phong (default: the scene's; auto plans phong)")
    p.add_argument("--precision", help="fp16 | fp32 | fp64")
    p.add_argument("--interpolation", help="perspective | screen")
    p.add_argument("--interpolants", help="weights | planes")
    p.add_argument("--width", type=int)
    p.add_argument("--height", type=int)
    p.add_argument("--json", action="store_true", help="machine-readable output")


def run(args) -> int:
    from polyshade.scene.demo import demo_scene
    from polyshade.render.plan import describe, make_plan
    from polyshade.scene.prepare import prepare
    from polyshade.scene.format import Scene

    scene = Scene.load(args.scene) if args.scene else demo_scene()
    scene = scene.replace(mode=args.mode, precision=args.precision, interpolation=args.interpolation,
                          interpolants=args.interpolants, width=args.width, height=args.height)
    note = None
    if scene.render.mode == "auto":
        note = "mode auto: the plan below is Phong's; `polyshade render` measures the cheaper candidates"
        scene = scene.replace(mode="phong")
    prep = prepare(scene)
    plan = make_plan(prep)
    if args.json:
        d = plan.to_json()
        d["objects"] = prep.object_names
        if note:
            d["note"] = note
        print(json.dumps(d, indent=2))
    else:
        if note:
            print(note)
        print(describe(plan, prep.object_names))
    return 0

"""Time to prepare a scene (mesh read or made, normals, framing, checks), this checkout against another.

    python bench/prepare_time.py [--also DIR] [--also-label NAME] [--scenes ico6 ico8 rock spot teapot]
                                 [--rounds 3] [--json FILE]

`polyshade.scene.prepare.prepare` is what every render of a new scene pays
on the host before the device sees it. Scenes: those of `polyshade bench`
(ico6, ico8, rock, soup2k, mesh10m, ...) and the repository's real meshes
(spot, teapot: tests/meshes/, one object at 256²). Each round runs every
checkout in a fresh process of its own (its host/ as the package
polyshade), the checkouts alternating round by round, since this machine's
speed swings by up to 2x for minutes at a time: compare within one run
only. A process prepares each scene once, cold (prepare keeps meshes and
their checks in caches within a process): wall seconds, median over the
rounds, and whether both checkouts gave the same positions, normals and
faces. Prints a Markdown table; ``--json FILE`` writes every figure with
the machine.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

MESHES = {"spot": "spot.obj", "teapot": "teapot.obj"}


def worker(args) -> None:
    """Inside a checkout's process: each scene prepared once, as JSON (seconds, triangles, digest)."""
    import numpy as np

    from polyshade import Renderer
    from polyshade.cli.bench import bench_scene
    from polyshade.scene.format import Scene
    from polyshade.scene.prepare import prepare
    from polyshade.science.report import machine

    out = {}
    for name in args.scenes:
        if name in MESHES:
            scene = Scene.from_dict({"image": {"width": 256, "height": 256},
                                     "object": [{"mesh": str(ROOT / "tests" / "meshes" / MESHES[name])}]})
        else:
            scene = bench_scene(name, Path(args.data), quick=False)
        t0 = time.perf_counter()
        p = prepare(scene)
        seconds = time.perf_counter() - t0
        h = hashlib.sha256()
        # the geometry as drawn, whatever the vertex numbering: every face's corners and normals
        for a in (p.positions[p.faces], p.normals[p.faces]):
            h.update(np.ascontiguousarray(a, np.float64).tobytes())
        out[name] = {"seconds": seconds, "triangles": int(len(p.faces)), "vertices": int(len(p.positions)),
                     "hash": h.hexdigest()}
    with Renderer() as r:
        out["_machine"] = machine(r.ctx.info)
    print(json.dumps(out))


def main(argv=None) -> int:
    import report  # bench/report.py: checkouts, the worker process, the Markdown table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    report.add_checkout_options(ap, str(ROOT / "bench" / "data"))
    ap.add_argument("--scenes", nargs="+", default=["ico6", "ico8", "rock", "spot", "teapot"])
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    if args.worker:
        worker(args)
        return 0
    checkouts = report.checkouts(args.also, args.also_label)
    per, machine = report.rounds_in_checkouts(__file__, ["--data", args.data, "--scenes", *args.scenes], checkouts,
                                              args.rounds)
    names = list(checkouts)
    med = statistics.median
    header = ["scene", "triangles"] + [f"{n}: prepare s" for n in names]
    if len(names) == 2:
        header += ["first / second (range)", "same geometry"]
    rows, figures = [], {"machine": machine, "checkouts": names, "rows": {}}
    for scene in args.scenes:
        runs = {n: [r[scene] for r in per[n]] for n in names}
        row = [scene, runs[names[-1]][0]["triangles"]] + [f"{med(r['seconds'] for r in runs[n]):.3f}" for n in names]
        figures["rows"][scene] = {n: {"seconds": [r["seconds"] for r in runs[n]],
                                      "triangles": runs[n][0]["triangles"], "vertices": runs[n][0]["vertices"],
                                      "hashes": sorted({r["hash"] for r in runs[n]})} for n in names}
        if len(names) == 2:
            ratios = [a["seconds"] / b["seconds"] for a, b in zip(*runs.values())]
            row.append(f"{med(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f})")
            same = {r["hash"] for r in runs[names[0]]} == {r["hash"] for r in runs[names[1]]}
            row.append("yes" if same else "NO")
        rows.append(row)
    report.print_and_save(machine, header, rows, figures, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

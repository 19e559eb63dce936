"""Frame rates of ``polyshade serve`` at 256² and 512²: each mode alone, and the page's whole frame.

    python bench/serve_fps.py [--sizes 256 512] [--frames 8] [--no-write]

Three measures, side by side in one run (the machine's speed swings):

- per mode, the render thread's ``Renderer.render`` of the lecture scene
  (icosphere, 1,280 faces) while the light moves: every frame is a new
  scene to make ready (buffers, pipelines from the cache, recordings), as
  when a page drags the light; and the same state rendered again (a
  submit and a readback);
- the page's whole frame while the light moves, through the websocket of a
  server running here: flat, Gouraud and Phong, the ray-cast truth, the
  metrics and the PNGs (a full frame also the ks = 0 twins for the
  highlight; a frame sent while dragging not), from the message sent to
  the reply received (the browser's decoding and drawing not counted), with
  the median time of each stage.

Writes the tables, with the machine, to docs/serve.md.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import report  # noqa: E402

from polyshade.render.renderer import Renderer  # noqa: E402
from polyshade.scene.demo import SCENES_DIR  # noqa: E402
from polyshade.serve import state as states  # noqa: E402
from polyshade.serve.app import Server  # noqa: E402
from polyshade.shading.modes import LABELS, MODE_NAMES  # noqa: E402

LEVEL = 3  # 1,280 faces


def scene_for(size: int, k: int, prepare_geometry, folder):
    st = states.parse({"size": size, "level": LEVEL, "lu": -0.4 + 0.05 * (k % 16), "lv": 0.2})
    return states.build(st, folder, prepare_geometry)


def per_mode(frames: int, sizes) -> list[list]:
    server = Server(SCENES_DIR)  # only for its scene folder and geometry cache
    rows = []
    with Renderer(keep_scenes=24) as r:
        for size in sizes:
            for mode in MODE_NAMES:
                for k in range(2):  # warm-up: this mode's shaders compiled at this size
                    r.render(scene_for(size, 14 + k, server._prepare_geometry, server.folder), mode=mode)
                moving, gpu = [], []
                for k in range(frames):
                    scene = scene_for(size, k, server._prepare_geometry, server.folder)
                    t0 = time.perf_counter()
                    f = r.render(scene, mode=mode)
                    moving.append(1e3 * (time.perf_counter() - t0))
                    gpu.append(f.gpu_ms)
                same = []
                for _ in range(frames):
                    t0 = time.perf_counter()
                    r.render(scene, mode=mode)
                    same.append(1e3 * (time.perf_counter() - t0))
                m, s = statistics.median(moving), statistics.median(same)
                rows.append([f"{size}²", LABELS[mode], statistics.median(gpu), m, 1e3 / m, s, 1e3 / s])
                print(*rows[-1], flush=True)
    return rows


async def _page(frames: int, sizes) -> list[list]:
    from aiohttp import ClientSession, web

    server = Server(SCENES_DIR)
    server.worker.start()
    runner = web.AppRunner(server.app(), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, "127.0.0.1", 0)
    await site.start()
    port = site._server.sockets[0].getsockname()[1]
    rows = []
    try:
        async with ClientSession() as s, s.ws_connect(f"http://127.0.0.1:{port}/ws", max_msg_size=0) as ws:
            for size, quick in ((s, q) for s in sizes for q in (True, False)):
                times, stages = [], {}
                for k in range(frames + 2):
                    st = {"size": size, "level": LEVEL, "lu": -0.4 + 0.05 * (k % 16), "lv": 0.2, "mode": "gouraud"}
                    t0 = time.perf_counter()
                    await ws.send_str(json.dumps({"id": k, "state": st, "quick": quick}))
                    reply = json.loads((await ws.receive(timeout=600)).data)
                    if not reply.get("ok"):
                        raise SystemExit(f"serve_fps: the server answered {reply}")
                    if k >= 2:  # the first two compile shaders
                        times.append(1e3 * (time.perf_counter() - t0))
                        for name, ms in reply["stages_ms"].items():
                            stages.setdefault(name, []).append(ms)
                m = statistics.median(times)
                med = {k: statistics.median(v) for k, v in stages.items()}
                rows.append([f"{size}²", "dragging (no highlight numbers)" if quick else "full", m, 1e3 / m, med.get("render", 0.0), med.get("truth", 0.0),
                             med.get("metrics", 0.0), med.get("encode", 0.0)])
                print(*rows[-1], flush=True)
    finally:
        await runner.cleanup()
        server.worker.stop()
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 512])
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--out", default=str(report.ROOT / "docs" / "serve.md"))
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)

    with Renderer() as r:
        machine = report.machine(r.device_info)
    load = os.getloadavg()[0]
    modes = per_mode(args.frames, args.sizes)
    page = asyncio.run(_page(args.frames, args.sizes))
    t1 = report.markdown_table(
        ["size", "mode", "GPU ms", "moving light: ms a frame", "frames/s", "same state: ms a frame", "frames/s"],
        modes)
    t2 = report.markdown_table(
        ["size", "frame", "ms a frame (websocket round trip)", "frames/s", "render ms", "truth ms (waited for)",
         "metrics ms", "PNG ms"], page)
    load_end = os.getloadavg()[0]
    body = (f"Machine: {machine}; load average (1 min) {load:.1f} at the start, {load_end:.1f} at the end "
            f"(other work shared the cores)\n\n"
            f"The lecture scene at tessellation level {LEVEL} (1,280 faces), median of {args.frames} frames after "
            f"two warm-up frames, `python bench/serve_fps.py`.\n\n"
            f"Each mode alone, in the render thread:\n\n{t1}\n\n"
            f"The page's whole frame, the light moving every frame: every mode, the ray-cast truth (beside the "
            f"renders, in a thread of its own), the metrics and the PNGs; a full frame also renders each mode "
            f"again with ks = 0 for the highlight numbers, which frames sent while the light is dragged leave "
            f"out:\n\n{t2}\n")
    print(body)
    if not args.no_write:
        report.write_section(Path(args.out), "serve_fps", body, title="# polyshade serve\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

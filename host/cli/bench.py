"""``polyshade bench``: the compute backend against its two peers, side by side, and the machine's limit.

    polyshade bench [--quick] [--sizes 256 1024 4096] [--scenes NAME ...] [--modes M ...]
                    [--frames 7] [--warmup 2] [--reference-sizes 256] [--out docs/benchmarks.md]
                    [--plots docs] [--data DIR] [--no-write] [--no-opengl] [--no-roofline]
                    [--compute-option KEY=VALUE ...]
    polyshade bench --roofline      # the device's limits only
    polyshade bench --workers N | --scheduler ADDRESS   # rows as Dask tasks (polyshade.cli.bench_dask)

The peers: lavapipe's graphics pipeline (``backend = "graphics"``) and
OpenGL on llvmpipe through moderngl (``polyshade.science.opengl``: an EGL
headless context, the same vertex data and lighting formula, the float
colour read back; left out, with the reason, where no context can be made
or with ``--no-opengl``). For every scene, image size and mode, the three
render the same Prepared scene in the same process, one after the other:
``--warmup`` frames first
(shaders compiled, buffers uploaded, command buffers recorded), then
``--frames`` timed frames, of which the medians are reported:

- GPU ms: the sum of the timestamp spans, and each pass on its own
  (the two backends' frames alternate, so a swing in the machine's speed
  hits both alike; for OpenGL: clear and draw up to ``glFinish``);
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
Each row's OpenGL image is checked against polyshade's float image
(``opengl.compare``): the peers are timed doing the same work.
The roofline (``polyshade.science.roofline``): the device's fp32 FMA rate
and storage-buffer bandwidth, measured by glsl/bench/ first, and each
compute pass's time at 1024² against the floor its work implies.
``--compute-option KEY=VALUE`` passes a render option to the compute
backend's frames (e.g. ``rasterizer=tiled``), the peers unchanged.
``--quick`` (CI) renders small variants at 96x96 with 1 + 3 frames and writes
nothing unless ``--out`` is given; no timing is asserted anywhere.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import math
import os
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from polyshade.files import publish
from polyshade.shading.modes import MODE_NAMES
from polyshade.cli.progress import Progress

BACKENDS = ("compute", "graphics", "opengl")
PEERS = ("graphics", "opengl")  # what the compute backend is compared with
PEER_NAME = {"graphics": "graphics", "opengl": "OpenGL"}
# the image check (polyshade.science.opengl.compare): both peers evaluate the same float32
# formula, so colours differ only by rounding (1e-6 here); 1e-3 is a quarter of an 8-bit
# step. Interior pixels (3 x 3 of one triangle) must match; at edges the two rasterizers'
# snapping (float32 in llvmpipe, float64 in polyshade) may give a pixel to the neighbour.
MATCH_TOLERANCE, MATCH_INTERIOR, MATCH_ALL = 1e-3, 0.999, 0.98
MODES = MODE_NAMES
FULL_SCENES = ("ico4", "ico6", "ico8", "soup2k", "fullscreen", "fullscreen4", "rock", "spot", "teapot", "mesh10m")
QUICK_SCENES = ("ico4", "soup2k", "fullscreen", "rock")
# the 10-million-triangle mesh: compute only (the graphics backend keeps its
# faces in one storage buffer, which cannot hold them), at 1024² only
COMPUTE_ONLY = {"mesh10m"}
SIZES_OF = {"mesh10m": (1024,), "fullscreen4": (1024,)}
# real public meshes: the repository's tests/meshes (their licences in LICENSE.md there), in a
# checkout only (an installed package has no tests/): the full run leaves them out elsewhere
PUBLIC_MESHES = {"spot": "spot.obj", "teapot": "teapot.obj"}
PUBLIC_MESH_DIR = Path(__file__).resolve().parents[2] / "tests" / "meshes"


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


def unit_mesh(name: str, data: Path) -> Path:
    """Public mesh ``name`` (PUBLIC_MESHES) centred on the origin and scaled to a bounding radius of 1,
    written into the data folder beside the generated meshes, so that it takes the icospheres'
    camera and lights; made once."""
    out = data / f"{name}_unit.ply"
    if out.exists():
        return out
    import trimesh

    mesh = trimesh.load(PUBLIC_MESH_DIR / PUBLIC_MESHES[name], process=False, force="mesh")
    v = np.asarray(mesh.vertices, np.float64)
    centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
    v = (v - centre) / np.linalg.norm(v - centre, axis=1).max()
    _write_ply(out, v, np.asarray(mesh.faces, np.int64))
    return out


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
    if name in PUBLIC_MESHES:
        # Spot (5,856 triangles, closed) seen from the front; the Utah teapot (6,320, open where its
        # lid meets its body, so both sides drawn) from above
        spot = name == "spot"
        return Scene(image=image, camera=Camera(eye=(0.0, 0.0, 2.6), fov_y=45.0), lights=_lights(),
                     objects=[Object(mesh=str(unit_mesh(name, data)), rotate=(10.0, 210.0, 0.0) if spot
                                     else (25.0, -30.0, 0.0), cull="back" if spot else "none", material=material)])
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


def measure(renderers, preps: dict, frames: int, warmup: int, outputs: dict | None = None,
            options: dict | None = None) -> dict:
    """Medians per backend of ``preps`` ({backend: Prepared}); the backends' frames alternate,
    so that a change in the machine's speed hits both alike. ``renderers``: one Renderer
    per backend ({backend: Renderer}): once lavapipe has drawn with a graphics pipeline in
    a context, its compute timestamps in that context land one dispatch late (the totals
    stay right, the per-pass split does not), so each backend keeps a context of its own.
    ``outputs``: extra runs {label: (backend, render keyword arguments)}, e.g. the 8-bit
    output of the compute backend, measured in the same alternation. ``options``: render
    keyword arguments per backend ({backend: {...}}), given to its every run."""
    if not isinstance(renderers, dict):
        renderers = {b: renderers for b in preps}
    options = options or {}
    runs = {b: (b, dict(options.get(b, {}))) for b in preps}
    runs.update({label: (b, {**options.get(b, {}), **kw}) for label, (b, kw) in (outputs or {}).items()})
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
RATIO_HEADER = ["scene", "triangles", "size", "mode", "compute GPU ms", "graphics GPU ms", "OpenGL GPU ms",
                "graphics / compute GPU", "OpenGL / compute GPU", "compute wall ms", "graphics wall ms",
                "OpenGL wall ms", "graphics / compute wall", "OpenGL / compute wall", "OpenGL image match",
                "reference ms"]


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


def match_passed(m: dict) -> bool:
    """The image check of one row: interior pixels within the tolerance, and nearly every pixel."""
    return m["interior"] >= MATCH_INTERIOR and m["all"] >= MATCH_ALL


def _match_cell(m: dict | None) -> str:
    if m is None:
        return "-"
    verdict = "ok" if match_passed(m) else "FAILED"
    return f"{verdict} {m['interior']:.4f} / {m['all']:.4f}"


def _by(results):
    return {(r["scene"], r["size"], r["mode"], r["backend"]): r for r in results}


def ratio_rows(results, reference_ms):
    by = _by(results)
    rows = []
    for r in results:
        if r["backend"] != "compute":
            continue
        peers = [by.get((r["scene"], r["size"], r["mode"], p)) for p in PEERS]
        if all(p is None for p in peers):
            continue
        ref = reference_ms.get((r["scene"], r["size"], r["mode"]))

        def cell(p, key, ratio=False):
            if p is None:
                return "-"
            return p[key] / r[key] if ratio else p[key]

        g, o = peers
        rows.append([r["scene"], r["triangles"], _size(r), r["mode"], r["gpu"], cell(g, "gpu"), cell(o, "gpu"),
                     cell(g, "gpu", True), cell(o, "gpu", True), r["wall"], cell(g, "wall"), cell(o, "wall"),
                     cell(g, "wall", True), cell(o, "wall", True), _match_cell(o and o.get("match")),
                     "-" if ref is None else ref])
    return rows


# -- the roofline -----------------------------------------------------------------------------

ROOF_HEADER = ["measure", "value", "how"]
FLOOR_HEADER = ["scene", "mode", "pass", "GPU ms", "MFLOP", "MB moved", "floor ms", "bound by", "GPU / floor"]


def roof_rows(roof) -> list:
    from polyshade.science import roofline as rl

    return [["fp32 FMA rate", f"{roof.gflops:.1f} GFLOP/s",
             f"glsl/bench/fma.comp: {rl.CHAINS} independent vec4 FMA chains a lane, best of the runs"],
            ["storage-buffer copy", f"{roof.copy_gbs:.2f} GB/s",
             f"glsl/bench/stream.comp: {rl.STREAM_BYTES >> 20} MiB copied (bytes read + written)"],
            ["storage-buffer read", f"{roof.read_gbs:.2f} GB/s", f"the same {rl.STREAM_BYTES >> 20} MiB read and summed"],
            ["storage-buffer write", f"{roof.write_gbs:.2f} GB/s", f"the same {rl.STREAM_BYTES >> 20} MiB written"],
            ["memory roof", f"{roof.gbs:.2f} GB/s", "the highest of the three"],
            ["balance", f"{roof.gflops / roof.gbs:.1f} flop/byte", "below it a pass is bound by memory"]]


def pass_floors(r, roof) -> dict:
    """{pass: (flops, bytes, floor ms)} of a compute row (its work counted by roofline.pass_work)."""
    from polyshade.science import roofline as rl

    w = rl.pass_work(r["mode"], vertices=r["vertices"], faces=r["triangles"], pixels=r["size"] * r["height"],
                     covered=r["covered"], n_dir=r["lights"][0], n_point=r["lights"][1])
    return {k: (f, b, rl.floor_ms(f, b, roof)) for k, (f, b) in w.items()}


def frame_floor_ms(r, roof) -> float:
    return sum(f[2] for f in pass_floors(r, roof).values())


def goal_size(results) -> int:
    """The size the goals and floors are read at: 1024² where measured (--quick: its own size)."""
    sizes = {r["size"] for r in results}
    return 1024 if 1024 in sizes or not sizes else max(sizes)


def floor_rows(results, roof, size: int = 1024):
    """Each compute pass against its floor; facet and raster together (small triangles are rasterized
    in the facet pass, large ones in raster), and the whole frame."""
    rows = []
    for r in results:
        if r["backend"] != "compute" or r["size"] != size or "covered" not in r:
            continue
        for label, ms, flops, nbytes, floor in pass_groups(r, roof):
            bound = "flops" if flops / roof.gflops > nbytes / roof.gbs else "memory"
            rows.append([r["scene"], r["mode"], label, ms, flops / 1e6, nbytes / 1e6, f"{floor:.3f}",
                         bound if label != "frame" else "-", ms / floor if floor > 0 else "-"])
    return rows


PASS_GROUPS = (("clear", ("clear",)), ("vertex", ("vertex",)), ("facet + raster", ("facet", "raster")),
               ("shade", ("shade",)))


def pass_groups(r, roof, frame: bool = True) -> list:
    """[(label, GPU ms, flops, bytes, floor ms)] of a compute row: its passes (facet and raster together:
    small triangles are rasterized in the facet pass, large ones in raster) and, with ``frame``, the frame."""
    floors = pass_floors(r, roof)
    out = []
    for label, names in PASS_GROUPS + ((("frame", tuple(floors)),) if frame else ()):
        if not all(n in r["passes"] for n in names):
            continue
        ms = sum(r["passes"][n] for n in names) if label != "frame" else r["gpu"]
        out.append((label, ms, *(sum(floors[n][i] for n in names) for i in range(3))))
    return out


# -- the goals ----------------------------------------------------------------------------------

GOAL_HEADER = ["goal (at the size of the table unless stated)", "scene", "peer", "flat", "gouraud", "phong",
               "target", "met", "roofline"]
RATIO_GOALS = (("1.3M triangles of ~1 px: ratio", "ico8", 4.0),
               ("82k triangles: ratio", "ico6", 2.0),
               ("the 113k-triangle rock: ratio", "rock", 2.0),
               ("2k triangles of ~500 px: ratio", "soup2k", 1.0),
               ("two triangles covering the screen: ratio", "fullscreen", 1.0))


def _verdict_at_least(values, target) -> str:
    got = [v for v in values if v is not None]
    worst = min(got)
    return "yes" if worst >= target else f"no: worst {worst:.2f}, {100 * (target - worst) / target:.0f}% short"


def _verdict_at_most(values, target, unit="") -> str:
    got = [v for v in values if v is not None]
    worst = max(got)
    return "yes" if worst <= target else f"no: worst {worst:.2f}{unit}, {worst / target:.2f}x the target"


def _fmt(v, digits=2):
    return "-" if v is None else f"{v:.{digits}f}"


def goal_rows(results, roof=None, size: int = 1024):
    """The goals, each as measured in this run, by how much each is met or missed, and the roofline's bound.

    Ratios are peer GPU ms / compute GPU ms (OpenGL: clear and draw up to glFinish), at 1024²
    and per mode; the roofline column gives the ratio the compute backend would reach at its
    floor (peer ms / the frame's roofline floor), per mode."""
    by = _by(results)
    rows = []

    def ratio(scene, mode, peer, size=size):
        c, g = by.get((scene, size, mode, "compute")), by.get((scene, size, mode, peer))
        return None if c is None or g is None else g["gpu"] / c["gpu"]

    def ceiling(scene, mode, peer, size=size):
        c, g = by.get((scene, size, mode, "compute")), by.get((scene, size, mode, peer))
        if roof is None or c is None or g is None or "covered" not in c:
            return None
        return g["gpu"] / frame_floor_ms(c, roof)

    for label, scene, target in RATIO_GOALS:
        for peer in PEERS:
            values = [ratio(scene, m, peer) for m in MODES]
            if all(v is None for v in values):
                continue
            ceil = [ceiling(scene, m, peer) for m in MODES]
            floor = "-" if all(v is None for v in ceil) else "at the floor: " + " / ".join(_fmt(v, 1) for v in ceil)
            rows.append([label, scene, PEER_NAME[peer], *(_fmt(v) for v in values), f">= {target}",
                         _verdict_at_least(values, target), floor])
    # 4096²: every scene; the worst scene per mode
    for peer in PEERS:
        worst, where, ceil = [], [], []
        for m in MODES:
            got = [(ratio(r["scene"], m, peer, 4096), r["scene"]) for r in results
                   if r["size"] == 4096 and r["backend"] == "compute" and r["mode"] == m]
            got = [g for g in got if g[0] is not None]
            if not got:
                worst.append(None), where.append(None), ceil.append(None)
                continue
            v, sc = min(got)
            worst.append(v), where.append(sc), ceil.append(ceiling(sc, m, peer, 4096))
        if all(v is None for v in worst):
            continue
        rows.append(["4096², every scene: worst ratio", "worst: " + " / ".join(w or "-" for w in where),
                     PEER_NAME[peer], *(_fmt(v) for v in worst), ">= 1.0", _verdict_at_least(worst, 1.0),
                     "-" if all(v is None for v in ceil) else "at the floor: " + " / ".join(_fmt(v, 1) for v in ceil)])
    # Phong under four point lights over every pixel: the compute shade pass against lavapipe's fragment stage
    shade = by.get(("fullscreen4", size, "phong", "compute"))
    draw = by.get(("fullscreen4", size, "phong", "graphics"))
    if shade is not None and draw is not None:
        s_ms, d_ms = shade["passes"].get("shade", 0.0), draw["passes"].get("draw", 0.0)
        share = s_ms / d_ms if d_ms else math.inf
        floor = "-"
        if roof is not None and "covered" in shade:
            floor = f"shade floor {pass_floors(shade, roof)['shade'][2]:.2f} ms"
        rows.append(["Phong, 4 point lights, every pixel: compute shade ms / lavapipe draw ms", "fullscreen4",
                     "graphics", "-", "-", f"{s_ms:.2f} / {d_ms:.2f} = {share:.2f}", "<= 0.5",
                     _verdict_at_most([share], 0.5), floor])
    # the facet pass per triangle, on the densest mesh
    for scene in ("ico8", "mesh10m"):
        rs = [by.get((scene, size, m, "compute")) for m in MODES]
        if all(r is None for r in rs):
            continue
        ns = [None if r is None else 1e6 * r["passes"].get("facet", 0.0) / r["triangles"] for r in rs]
        floor = [None if r is None or roof is None or "covered" not in r
                 else 1e6 * pass_floors(r, roof)["facet"][2] / r["triangles"] for r in rs]
        rows.append(["facet pass: ns a triangle", scene, "-", *(_fmt(v) for v in ns), "<= 15",
                     _verdict_at_most(ns, 15.0, " ns"),
                     "-" if all(v is None for v in floor) else "floor " + " / ".join(_fmt(v) for v in floor) + " ns"])
    # cost linear in triangles (ico6 -> ico8 at 1024²) and in pixels (fullscreen 1024² -> 4096²)
    for label, a, b, xa, xb in (("cost against triangles: exponent, ico6 -> ico8", ("ico6", size), ("ico8", size),
                                 "triangles", "triangles"),
                                ("cost against pixels: exponent, fullscreen 1024² -> 4096²", ("fullscreen", 1024),
                                 ("fullscreen", 4096), "pixels", "pixels")):
        ex = []
        for m in MODES:
            ra, rb = by.get((*a, m, "compute")), by.get((*b, m, "compute"))
            if ra is None or rb is None:
                ex.append(None)
                continue
            na = ra["triangles"] if xa == "triangles" else ra["size"] * ra["height"]
            nb = rb["triangles"] if xb == "triangles" else rb["size"] * rb["height"]
            ex.append(math.log(rb["gpu"] / ra["gpu"]) / math.log(nb / na))
        if all(v is None for v in ex):
            continue
        rows.append([label, f"{a[0]}, {b[0]}", "-", *(_fmt(v) for v in ex), "<= 1.1 (linear)",
                     _verdict_at_most(ex, 1.1), "-"])
    for label, key, target in (("re-render Python ms (8-bit output)", "python", 0.2),
                               ("8-bit image readback ms", "copy", 1.0)):
        values = [by.get(("fullscreen", size, m, "compute rgba8"), {}).get(key) for m in MODES]
        if all(v is None for v in values):
            continue
        rows.append([label, "fullscreen", "-", *(_fmt(v) for v in values), f"<= {target}",
                     _verdict_at_most(values, target), "-"])
    return rows


def rgba8_rows(results):
    """The compute backend's float output against its 8-bit output (output="rgba8"), same rows."""
    by = _by(results)
    rows = []
    for r in results:
        e = by.get((r["scene"], r["size"], r["mode"], "compute rgba8"))
        if r["backend"] != "compute" or e is None:
            continue
        shade = f"{r['passes'].get('shade', 0.0):.2f} / {e['passes'].get('shade', 0.0):.2f}"
        rows.append([r["scene"], r["triangles"], _size(r), r["mode"], r["wall"], r["host"], r["copy"],
                     e["gpu"], e["wall"], e["host"], e["driver"], e["python"], e["copy"], shade])
    return rows


def _save(fig, path: Path) -> Path:
    """A figure as PNG through polyshade.files.publish (atomic; the bench's own output, replaced)."""
    import polyshade.files

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return polyshade.files.publish(path, buf.getvalue(), force=True)


def plot(results, out_dir: Path, size_for_triangles: int, roof=None) -> list[Path]:
    """Log-log PNGs: GPU ms against triangles (at one size), against pixels (per scene); with ``roof``,
    the roofline of the 1024² compute passes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    colors = dict(zip(MODES, ("tab:blue", "tab:green", "tab:red", "tab:orange", "tab:purple")))
    style = {"compute": "-", "graphics": "--", "opengl": ":"}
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
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    path = out_dir / "benchmarks_triangles.png"
    fig.tight_layout()
    written.append(_save(fig, path))
    plt.close(fig)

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
           title="Time against pixel count, phong (solid: compute, dashed: graphics, dotted: OpenGL)")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, ncol=2)
    path = out_dir / "benchmarks_pixels.png"
    fig.tight_layout()
    written.append(_save(fig, path))
    plt.close(fig)

    rows = [r for r in results if r["backend"] == "compute" and r["size"] == size_for_triangles and "covered" in r]
    if roof is not None and rows:
        fig, ax = plt.subplots(figsize=(7, 5))
        passes = [g[0] for g in PASS_GROUPS]
        marks = dict(zip(passes, "osDv"))
        x = np.logspace(-3, 3, 200)
        ax.plot(x, np.minimum(roof.gflops, x * roof.gbs), "-", color="black", linewidth=1.5,
                label=f"roofline: {roof.gflops:.0f} GFLOP/s, {roof.gbs:.1f} GB/s")
        for r in rows:
            for name, ms, flops, nbytes, _floor in pass_groups(r, roof, frame=False):
                if not ms or not nbytes or not flops:
                    continue
                ax.plot(flops / nbytes, flops / (ms * 1e6), marks[name], color=colors[r["mode"]], alpha=0.7,
                        markersize=5)
        for name in passes:
            ax.plot([], [], marks[name], color="grey", label=f"{name} pass")
        for m in MODES:
            ax.plot([], [], "s", color=colors[m], label=m)
        ax.set(xscale="log", yscale="log", xlabel="arithmetic intensity (flop / byte, the pass's least work)",
               ylabel="achieved GFLOP/s (least work / measured time)",
               title=f"Compute passes at {size_for_triangles}² against the device's roofline")
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        written.append(_save(fig, out_dir / "benchmarks_roofline.png"))
        plt.close(fig)
    return written


def bench_row(renderers: dict, name: str, size, s, base=None, say=None, on_mode=None) -> tuple[list, dict, list]:
    """One row of the bench: scene ``name`` at ``size`` in every mode of ``s.modes``, the compute backend
    and its peers (``renderers``: {backend: Renderer or GLPeer or None}) alternating, in this process;
    (results, reference ms {(scene, size, mode): ms}, notes). ``base``: the scene prepared once already."""
    from polyshade.errors import DeviceError, InputError
    from polyshade.scene.prepare import prepare
    from polyshade.science import opengl

    r, gl = renderers["compute"], renderers.get("opengl")
    results, reference_ms, notes = [], {}, []
    user = name.endswith(".toml")
    if user:
        from polyshade.scene.format import Scene

        scene = Scene.load(name)
        base = prepare(scene if size is None else scene.replace(width=size, height=size))
    elif base is None:
        base = prepare(bench_scene(name, s.data, s.quick))
    backends = ("compute",) if name in COMPUTE_ONLY else ("compute", "graphics")
    tris = len(base.faces)
    for mode in s.modes:
        preps = {b: dataclasses.replace(base, mode=mode, backend=b, **({} if user else
                                                                      {"width": size, "height": size}))
                 for b in backends}
        if gl is not None and name not in COMPUTE_ONLY:
            try:
                gl.upload(preps["compute"])  # the same Prepared as the compute backend's
                preps["opengl"] = preps["compute"]
            except (InputError, DeviceError) as exc:  # a scene it cannot draw: the row without it
                notes.append(f"{name} {mode}: {exc}")
        eight = {"compute rgba8": ("compute", {"output": "rgba8"})}
        measured = measure(renderers, preps, s.frames, s.warmup, eight, {"compute": s.compute_options})
        # one more frame of each, for the image check and the covered pixels of the roofline
        frame = r.render(preps["compute"], **s.compute_options)
        covered = int((np.asarray(frame.visibility) >= 0).sum())
        if "opengl" in preps:
            measured["opengl"]["match"] = opengl.compare(gl.render(preps["opengl"]).color, frame,
                                                         MATCH_TOLERANCE)
        for backend, m in measured.items():
            m.update(scene=Path(name).name if user else name, triangles=tris,
                     size=base.width if size is None else size, height=base.height if user else size,
                     mode=mode, backend=backend, vertices=len(base.positions), covered=covered,
                     lights=(len(base.dir_to_light), len(base.point_position)))
            results.append(m)
            if say is not None:
                say(name, tris, size, mode, backend, m)
        if on_mode is not None:
            on_mode()
        if size in s.reference_sizes and not user:
            prep = dataclasses.replace(base, width=size, height=size, mode=mode)
            reference_ms[(name, size, mode)] = time_reference(prep, runs=1 if s.quick else 3)
    return results, reference_ms, notes


# -- command ----------------------------------------------------------------------


def add_parser(subparsers):
    p = subparsers.add_parser("bench", help="time the compute backend against lavapipe's graphics pipeline and "
                                            "OpenGL on llvmpipe, and measure the device's limits")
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
    p.add_argument("--out", help="Markdown file whose 'bench' section gets the results (default docs/benchmarks.md under the "
                        "current folder)")
    p.add_argument("--plots", help="directory for the scaling plots (default: that of --out)")
    p.add_argument("--data", help="directory of the generated meshes (default bench/data under the current folder)")
    p.add_argument("--skip", nargs="+", default=[], metavar="SCENE:SIZE", help="leave these rows out, e.g. ico8:4096")
    p.add_argument("--no-write", action="store_true", help="print the tables only")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    p.add_argument("--no-opengl", action="store_true", help="leave the OpenGL (moderngl, llvmpipe) peer out")
    p.add_argument("--no-roofline", action="store_true", help="do not measure the device's limits")
    p.add_argument("--roofline", action="store_true", help="measure the device's limits only, print them, and stop")
    p.add_argument("--compute-option", action="append", default=[], metavar="KEY=VALUE",
                   help="a render option for the compute backend's frames only (e.g. a rasterizer choice); "
                        "repeatable")
    from polyshade.cli.bench_dask import add_options

    add_options(p)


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
        out=Path(args.out or "docs/benchmarks.md"),  # under the current folder, never inside the package
        data=Path(args.data or "bench/data"),
        skip=set(args.skip),
    )
    s.plots = Path(args.plots) if args.plots else s.out.parent
    s.compute_options = {}
    for item in args.compute_option:
        key, eq, value = item.partition("=")
        if not eq or not key:
            raise InputError(f"--compute-option: {item!r} is not KEY=VALUE")
        for cast in (int, float):
            try:
                value = cast(value)
                break
            except ValueError:
                pass
        s.compute_options[key] = value
    if args.files and args.scenes:
        raise InputError("--scenes: the built-in rows or scene files, not both")
    missing = [n for n in PUBLIC_MESHES if not (PUBLIC_MESH_DIR / PUBLIC_MESHES[n]).is_file()]
    if args.scenes is None and not args.files:
        s.scenes = [n for n in s.scenes if n not in missing]  # outside a checkout the full run has no meshes
    for name in s.scenes:
        if name in missing:
            raise InputError(f"--scenes: {name} is the public mesh tests/meshes/{PUBLIC_MESHES[name]} of a "
                             f"checkout of the repository, which this installation does not have")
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
    if args.roofline:
        from polyshade.science import roofline

        with Renderer(device=args.device) as r:
            roof = roofline.measure(r.ctx, repeats=2 if s.quick else 8)
            print(f"## roofline ({r.ctx.info.name})\n")
            print(_table(ROOF_HEADER, roof_rows(roof)))
        return 0
    results, reference_ms, notes = [], {}, []
    t_start = time.perf_counter()
    # the backends' scenes of the row being measured, no more: memory stays that of the row
    # the compute renderer keeps the row's float and 8-bit variants
    row_keys = [(n, z) for n in s.scenes for z in s.sizes if f"{n}:{z}" not in s.skip and z in SIZES_OF.get(n, (z,))]
    rows = len(row_keys) * len(s.modes)
    dask = bool(args.workers or args.scheduler)  # bench stays in this process unless asked (polyshade.cli.bench_dask)
    machines = None

    def say(name, tris, size, mode, backend, m):
        match = m.get("match")
        print(f"{name} {tris} {size}² {mode} {backend}: GPU {m['gpu']:.2f} ms, "
              f"wall {m['wall']:.2f} ms" + (f", image match {_match_cell(match)}" if match else "")
              + f" ({time.perf_counter() - t_start:.0f} s)", file=sys.stderr, flush=True)
    gl_reason = "left out (--no-opengl)" if args.no_opengl else None
    if gl_reason is None:
        from polyshade.science import opengl

        gl_reason = opengl.available()
    if gl_reason is not None:
        notes.append(f"OpenGL peer: {gl_reason}")
        print(f"bench: OpenGL peer: {gl_reason}", file=sys.stderr)
    roof, gl_name = None, None
    with contextlib.ExitStack() as stack:
        r = stack.enter_context(Renderer(device=args.device, keep_scenes=2))
        # on Dask the peers are the workers' (this process measures the roofline only)
        rg = None if dask else stack.enter_context(Renderer(device=args.device, keep_scenes=1))
        gl = stack.enter_context(opengl.GLPeer(keep_scenes=1)) if gl_reason is None and not dask else None
        if gl is not None:
            gl_name = f"{gl.renderer}, OpenGL {gl.version}"
        progress = stack.enter_context(Progress(rows, "bench", args.quiet))
        info = r.ctx.info
        if not args.no_roofline:
            from polyshade.science import roofline

            roof = roofline.measure(r.ctx, repeats=2 if s.quick else 8)
            if not args.quiet:
                print(f"roofline: {roof.gflops:.1f} GFLOP/s fp32, {roof.copy_gbs:.2f} GB/s copy, "
                      f"{roof.read_gbs:.2f} GB/s read", file=sys.stderr, flush=True)
        renderers = {"compute": r, "graphics": rg, "opengl": gl}
        if dask:
            from polyshade.cli.bench_dask import run_rows

            results, reference_ms, row_notes, machines, gl_name = run_rows(args, s, row_keys, progress,
                                                                            None if args.quiet else say, bench_row)
            notes += row_notes
        for name in [] if dask else s.scenes:
            user = name.endswith(".toml")  # a user's scene file: prepared at each size, its aspect kept right
            base = None if user else prepare(bench_scene(name, s.data, s.quick))  # projection: the aspect only
            for size in s.sizes:
                if (name, size) not in row_keys:
                    continue
                new, refs, row_notes = bench_row(renderers, name, size, s, base, say=None if args.quiet else say,
                                                 on_mode=progress.update)
                results += new
                reference_ms.update(refs)
                notes += row_notes
                if roof is not None and not s.quick:
                    # again after each scene and size: the machine is shared, and its limit is what
                    # it reaches when least disturbed
                    roof = roof.best(roofline.measure(r.ctx, repeats=3))
            del base

    matches = [r["match"] for r in results if "match" in r]
    failed = [f"{r['scene']} {_size(r)} {r['mode']}" for r in results if "match" in r and not match_passed(r["match"])]
    if gl_reason is None and matches:
        check = (f"image check: {'passed' if not failed else 'FAILED'}: OpenGL against compute, "
                 f"{len(matches) - len(failed)} of {len(matches)} rows with interior pixels within "
                 f"{MATCH_TOLERANCE:g} >= {MATCH_INTERIOR} and all pixels >= {MATCH_ALL}; worst interior "
                 f"{min(m['interior'] for m in matches):.4f}, worst all {min(m['all'] for m in matches):.4f}, "
                 f"largest interior difference {max(m['worst'] for m in matches):.2e}"
                 + (f"; failed: {', '.join(failed)}" if failed else ""))
    else:
        check = "image check: not run (no OpenGL peer)"
    ratio_table = _table(RATIO_HEADER, ratio_rows(results, reference_ms))
    result_table = _table(RESULT_HEADER, result_rows(results))
    rgba8_table = _table(RGBA8_HEADER, rgba8_rows(results))
    at = goal_size(results)
    goal_table = f"Goals at {at}²:\n\n" + _table(GOAL_HEADER, goal_rows(results, roof, at))
    roof_table = _table(ROOF_HEADER, roof_rows(roof)) if roof else "(not measured: --no-roofline)"
    floor_table = f"Passes at {at}²:\n\n" + _table(FLOOR_HEADER, floor_rows(results, roof, at)) if roof else ""
    if not args.files:  # the goals are the built-in rows'
        print("## goals\n")
        print(goal_table)
    print("\n## compute against its peers\n")
    print(ratio_table)
    print(f"\n{check}")
    print("\n## roofline\n")
    print(roof_table)
    if floor_table:
        print("\n## passes against the roofline\n")
        print(floor_table)
    print("\n## every row\n")
    print(result_table)
    print("\n## 8-bit output\n")
    print(rgba8_table)
    if machines:  # on Dask: the machine of each host and the rows it ran
        print("\n## machines\n")
        print("\n".join(machines))
    for note in notes:
        print(f"note: {note}")
    status = 1 if failed else 0
    if failed:
        print(f"bench: {check}", file=sys.stderr)
    if not s.write:
        return status

    from polyshade.science import report

    machine = ("on Dask, each row whole on one worker, one row at a time per host: "
               + "; ".join(m.removeprefix("Machine ") for m in machines)) if machines else report.machine(info)
    written = plot(results, s.plots, goal_size(results), roof)
    body = _body(s, machine, gl_name, check, notes, goal_table, ratio_table, roof_table, floor_table, result_table,
                 rgba8_table, written, s.out.parent, time.perf_counter() - t_start)
    report.write_section(s.out, "bench", body)
    # every figure of the run, for comparing runs (before and after a change) without parsing Markdown
    import json

    import polyshade.files

    figures = {"machine": machine, "opengl": gl_name, "roofline": dataclasses.asdict(roof) if roof else None,
               "frames": s.frames, "warmup": s.warmup, "rows": results,
               "reference_ms": [[*k, v] for k, v in reference_ms.items()]}
    data_path = polyshade.files.publish(s.out.with_suffix(".json"), json.dumps(figures, indent=1) + "\n", force=True)
    written.append(data_path)
    print(f"wrote {s.out}" + "".join(f", {p}" for p in written), file=sys.stderr)
    return status


def _body(s, machine, gl_name, check, notes, goal_table, ratio_table, roof_table, floor_table, result_table,
          rgba8_table, plots, doc_dir: Path, seconds: float) -> str:
    skipped = (f" Rows left out (too slow for this run): {', '.join(sorted(s.skip))}." if s.skip else "")
    options = (" Compute backend options: " + ", ".join(f"`{k}={v}`" for k, v in s.compute_options.items()) + "."
               if s.compute_options else "")
    images = "\n".join(f"![{p.stem}]({os.path.relpath(p, doc_dir)})" for p in plots
                       if p.stem != "benchmarks_roofline")
    roof_image = "\n".join(f"![{p.stem}]({os.path.relpath(p, doc_dir)})" for p in plots
                           if p.stem == "benchmarks_roofline")
    note_lines = "".join(f"\n- {n}" for n in notes)
    return f"""## Compute against its peers (`polyshade bench`)

Machine: {machine}; OpenGL peer: {gl_name or "none"}.

Each row renders one Prepared scene with the compute backend and its two
peers in the same process, their frames alternating: {s.warmup} warm-up
frame{"" if s.warmup == 1 else "s"} each, then the median of {s.frames} frames each. The peers:
lavapipe's graphics pipeline (`backend = "graphics"`, a Vulkan vertex +
fragment pipeline writing colour and visibility key) and OpenGL 4.5 on
llvmpipe (the same Mesa's OpenGL driver) through moderngl on a headless
EGL context (`polyshade.science.opengl`): the same vertex data
(eye-relative positions, normals, the clip-from-eye matrix), the same
Phong model and modes in its shaders (glsl/opengl/), an RGBA32F colour
attachment read back with glReadPixels, so it does the work of
polyshade's float output but for the visibility key. GPU ms: for the
Vulkan backends the sum of the timestamp spans of a frame, for OpenGL
clear and draw up to `glFinish` (llvmpipe renders on the CPU: that is its
device time); wall ms: the whole frame from call to numpy image (OpenGL:
plus the `glReadPixels` readback); host ms = wall - GPU; readback ms is
the host time after the fence. **Ratios are peer ms / compute ms**: above
1 the compute backend is faster. The float64 reference is timed at
{", ".join(f"{n}²" for n in s.reference_sizes) or "no size"} (median of 3 runs).
Peak RSS is the process's peak so far (monotone over the run); buffers MB are
the scene's own buffers and images. The machine is shared and its speed
swings; compare only within one run. Total run time {seconds / 60:.0f} min.{skipped}{options}
Every figure is also in `{s.out.with_suffix(".json").name}` beside this file.

Scenes: `ico4`, `ico6`, `ico8` are icospheres of 5k, 82k and 1.3M triangles
filling most of the image; `soup2k` 2,000 separate triangles of ~500 px each
at 1024² over about one layer of overdraw; `fullscreen` two triangles
covering every pixel (orthographic); `rock` a 113k-triangle scan-like stone
read from a PLY file (generated by the bench into bench/data/ if missing:
a jittered UV sphere with fractal relief); `spot` (5,856 triangles) and
`teapot` (6,320, both sides drawn) the real public meshes of tests/meshes/
(in a checkout of the repository), centred and scaled to the icospheres'
framing, which leave most of the image to the background. Light: one directional and one
point light. `mesh10m` is a 10-million-triangle UV sphere (4 x 1120 x 2240
faces), compute backend only: the graphics backend keeps its faces in one
storage buffer, which cannot hold them. `fullscreen4` is `fullscreen` under
four point lights, for the Phong shade pass's goal.

**Image check.** Every row's OpenGL image is compared with the compute
backend's float image of the same Prepared scene: both evaluate the same
float32 formula, so their colours differ by rounding only; the tolerance
is {MATCH_TOLERANCE:g} in every channel (a quarter of an 8-bit step). "OpenGL
image match" gives the fraction of interior pixels (3 x 3 of one triangle
in polyshade's visibility buffer) within it, then the fraction of all
pixels: at an edge the two rasterizers (llvmpipe snaps in float32,
polyshade in float64) may give a pixel to the neighbouring triangle. A row
passes with >= {MATCH_INTERIOR} interior and >= {MATCH_ALL} of all pixels. {check}.{note_lines}

### Goals

Each goal as measured in this run, per mode (flat / Gouraud / Phong), and
by how much it is missed where it is. Ratio = peer GPU ms / compute GPU ms.
"At the floor": the ratio the compute backend would reach if each of its
passes ran at the roofline floor of its least work (below), so a goal
whose floor ratio is below its target cannot be met by this design on
this machine. The Phong goal compares the compute shade pass with the
graphics pipeline's whole draw of the same two triangles (its fragment
stage and little else); the exponents are d log(GPU ms) / d log(n)
between two rows (1.0: cost proportional; below: fixed costs not yet
amortized).

{goal_table}

### Compute against its peers

{ratio_table}

{images}

### The machine's limit (roofline)

{roof_table}

Each compute pass at 1024² against the floor its work implies:
max(flops / FMA rate, bytes / copy bandwidth), with its least work
counted by `polyshade.science.roofline.pass_work` (clear: 8 bytes a pixel;
vertex: a float64 position in, a clip position out; facet: the indices
and each vertex's clip position in, the weights and box out; raster
(counted with facet, which rasterizes the small triangles): one 64-bit key a covered
pixel; shade: the key read and 16 bytes of colour written a pixel, the
interpolation and the lighting model's flops a covered pixel). GPU / floor
is how far a pass is from the machine's limit.

{roof_image}

{floor_table}

### Every row

`chunks`: the chunks of faces the scene was drawn in (one set of buffers
each, every buffer within maxStorageBufferRange); `mesh10m` is the only
scene that needs more than one. OpenGL's passes: draw (clear and draw up
to glFinish) and read (glReadPixels into numpy).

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

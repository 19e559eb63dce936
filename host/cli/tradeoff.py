"""``polyshade tradeoff``: the speed / accuracy trade of flat, Gouraud and Phong shading.

    polyshade tradeoff [--quick] [-o DIR] [--force] [--device D]

Renders analytic surfaces (sphere, ellipsoid, torus) tessellated at many
levels, with every shading mode, and measures each image against the
float64 ray-cast truth (``polyshade.science.truth``) with ``polyshade.science.metrics``.
Writes into DIR (default ``docs``): ``tradeoff.json`` (every number),
``tradeoff.md`` (tables and conclusions computed from the numbers),
``tradeoff_pareto.png`` (GPU time against error, one curve per mode, and one
Pareto front across the modes over every point drawn: fast arithmetic and
plane equations included) and
``compare_*.png`` (the comparison pictures of ``polyshade compare``).

Sweep design. The full cross product of the axes is tens of thousands of
renders; most of it says nothing the axes alone do not. So:

- block "tessellation": every surface x every lighting set-up x every mode x
  every tessellation level, at the central setting (fp32, perspective
  interpolation, barycentric raster, 1x sampling, 256 x 256);
- blocks "precision", "arithmetic", "interpolation", "raster",
  "supersampling", "resolution", "interpolants": one axis at a time moved
  away from the central setting, on the icosphere at three tessellation
  levels, under two set-ups (the highlight between vertices, the close
  point light), every mode. The arithmetic block renders each
  configuration exact and fast one after the other (``[render]
  arithmetic``), both against the float64 reference of the same mesh as
  the precision block is; so does the interpolants block (plane
  equations, ``interpolants = "planes"``).

Lighting set-ups (directions computed for the unit sphere seen from the
camera, so that on an icosphere of any level the mirror highlight's peak
falls exactly where named; on the other surfaces they are the same lights):

- ``between``: the peak at the centre of an icosahedron face, the point
  furthest from any vertex at every subdivision level;
- ``vertex``: the peak on an icosahedron vertex (a vertex at every level);
- ``point_near``: a point light 0.3 above the surface;
- ``grazing``: a directional light 80 degrees off the view direction, the
  terminator across the middle of the picture.

Time is the median over several frames after a warm-up frame, per pass
(GPU timestamps) and wall-clock. Supersampling renders k times the width
and height and averages k x k blocks of linear colour (the truth likewise).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from polyshade.science import metrics
from polyshade.science import truth
from polyshade.errors import DeviceError, InputError, PolyshadeError
from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from polyshade.cli.output import add_dask_options, cluster, on_dask
from polyshade.cli.progress import Progress
from polyshade.shading import models
from polyshade.shading.modes import LABELS, MODE_NAMES

MODES = MODE_NAMES
TARGET = 1.0 / 255.0  # an RMSE below one 8-bit step
# rays a pixel side of the true coverage silhouettes are measured against (to 1/64 of a pixel)
SILHOUETTE_SAMPLES = 8
CENTRAL = {"precision": "fp32", "arithmetic": "exact", "interpolation": "perspective", "raster": "barycentric",
           "samples": 1, "size": 256}
MATERIAL = Material(color=(0.8, 0.3, 0.2), specular_color=(1.0, 1.0, 1.0), ka=0.1, kd=0.7, ks=0.5, shininess=32.0)
EYE = np.array([0.0, 0.0, 3.2])
SETUPS = ("between", "vertex", "point_near", "grazing")

# surface -> (primitive, transform, tessellation levels as primitive parameters)
SURFACES = {
    "sphere": ("icosphere", {}, [{"subdivisions": s} for s in range(8)]),
    "uv_sphere": ("uv_sphere", {}, [{"rings": r, "segments": 2 * r} for r in (4, 8, 16, 32, 64, 128, 256)]),
    "ellipsoid": ("icosphere", {"scale": (1.25, 0.8, 0.9), "rotate": (20.0, 30.0, 0.0)},
                  [{"subdivisions": s} for s in range(8)]),
    "torus": ("torus", {"rotate": (-55.0, 0.0, 10.0)},
              [{"major_sections": 2 * m, "minor_sections": m} for m in (4, 8, 16, 32, 64, 128, 256)]),
}
QUICK_SURFACES = {"sphere": ("icosphere", {}, [{"subdivisions": s} for s in range(4)])}


# ---------------------------------------------------------------------------
# scenes
# ---------------------------------------------------------------------------


def _icosahedron_points() -> tuple[np.ndarray, np.ndarray]:
    """(vertex, face centre) unit directions of the level-0 icosphere nearest the camera, tilted off-axis."""
    from polyshade.scene.meshes import primitive_mesh

    v, f, _ = primitive_mesh("icosphere", {"subdivisions": 0})
    v = v / np.linalg.norm(v, axis=1, keepdims=True)
    c = v[f].mean(axis=1)
    c /= np.linalg.norm(c, axis=1, keepdims=True)
    view = EYE / np.linalg.norm(EYE)

    def pick(points):
        # facing the camera but not dead centre, so the highlight is off the silhouette and off the axis
        score = points @ view
        ok = (score > 0.5) & (score < 0.97)
        return points[np.nonzero(ok)[0][np.argmax(score[ok])]]

    return pick(v), pick(c)


def _mirror_light(n: np.ndarray) -> Light:
    """A directional light whose mirror reflection off the unit sphere at n reaches the eye."""
    V = EYE - n
    V /= np.linalg.norm(V)
    L = 2.0 * (n @ V) * n - V
    return Light(type="directional", direction=tuple(float(x) for x in -L))


def lights(setup: str) -> list[Light]:
    vertex, centre = _icosahedron_points()
    if setup == "between":
        return [_mirror_light(centre)]
    if setup == "vertex":
        return [_mirror_light(vertex)]
    if setup == "point_near":
        p = 1.3 * centre  # 0.3 above the unit sphere
        return [Light(type="point", position=tuple(float(x) for x in p), intensity=(0.8, 0.8, 0.8))]
    if setup == "grazing":
        a = math.radians(80.0)
        return [Light(type="directional", direction=(-math.sin(a), -0.1, -math.cos(a)))]
    raise InputError(f"unknown lighting set-up {setup!r}")


def build_scene(surface: str, level: int, setup: str, size: int = 256, surfaces=SURFACES, ks: float | None = None,
                lighting: str = "phong") -> Scene:
    """The scene of one sweep point (mode and precision are render overrides), lit by ``lighting``."""
    primitive, transform, levels = surfaces[surface]
    mat = MATERIAL if ks is None else dataclasses.replace(MATERIAL, ks=ks)
    obj = Object(primitive=primitive, params=dict(levels[level]), material=mat, **transform)
    cam = Camera(eye=tuple(EYE), fov_y=45.0)
    return Scene(image=Image(width=size, height=size), camera=cam, lights=lights(setup), objects=[obj]).replace(
        lighting=lighting)


# ---------------------------------------------------------------------------
# scanline availability: detected at run time
# ---------------------------------------------------------------------------


def scanline_status(renderer) -> str | None:
    """None when ``raster = "scanline"`` renders through its own path, else why it is not available.

    The probe is a Gouraud plane under a close point light with screen
    interpolation, so that an incremental span walk and direct evaluation
    cannot agree bit for bit by accident; a renderer that raises, or that
    returns the barycentric image with the same passes, has no scanline path.
    """
    probe = Scene(image=Image(width=48, height=48), camera=Camera(eye=(0.0, 0.0, 2.0)),
                  lights=[Light(type="point", position=(0.3, 0.2, 0.4))],
                  objects=[Object(primitive="plane", params={"size": 1.6}, material=MATERIAL)])
    kw = dict(mode="gouraud", interpolation="screen")
    try:
        a = renderer.render(probe, raster="scanline", **kw)
    except (ImportError, NotImplementedError, PolyshadeError) as e:
        return f"not available: the renderer raises {type(e).__name__} for raster='scanline': {e}"
    b = renderer.render(probe, raster="barycentric", **kw)
    if np.array_equal(a.color, b.color) and set(a.timings) == set(b.timings):
        return ("not available: raster='scanline' returns the barycentric image bit for bit, "
                "with the same passes (the setting is ignored)")
    return None


# ---------------------------------------------------------------------------
# one measurement
# ---------------------------------------------------------------------------


class Sweep:
    def __init__(self, renderer, frames: int, surfaces=SURFACES, log=print, lighting: str = "phong"):
        self.r, self.frames, self.surfaces, self.log = renderer, frames, surfaces, log
        self.lighting = lighting
        self._truth: dict = {}
        self.results: list[dict] = []
        self.failed: list[dict] = []

    def coverage_of(self, surface, setup, size):
        key = ("coverage", surface, setup, size)
        if key not in self._truth:
            scene = build_scene(surface, 0, setup, size, self.surfaces, lighting=self.lighting)
            self._truth[key] = truth.coverage(scene, samples=SILHOUETTE_SAMPLES)
        return self._truth[key]

    def truth_of(self, surface, setup, size, samples):
        key = (surface, setup, size, samples)
        if key not in self._truth:
            self._truth[key] = truth.render(build_scene(surface, 0, setup, size, self.surfaces, lighting=self.lighting),
                                            samples=samples)
        return self._truth[key]

    @staticmethod
    def _settings(cfg):
        kw = dict(mode=cfg["mode"], precision=cfg["precision"], interpolation=cfg["interpolation"])
        if cfg["raster"] != "barycentric":
            kw["raster"] = cfg["raster"]
        if cfg.get("arithmetic", "exact") != "exact":
            kw["arithmetic"] = cfg["arithmetic"]
        if cfg.get("interpolants", "weights") != "weights":  # the interpolants block (plane equations)
            kw["interpolants"] = cfg["interpolants"]
        return kw

    def _render(self, scene, cfg):
        return self.r.render(scene, **self._settings(cfg))

    def measure(self, block: str, **cfg) -> dict:
        cfg = {**CENTRAL, **cfg}
        k, size = cfg["samples"], cfg["size"]
        scene = build_scene(cfg["surface"], cfg["level"], cfg["setup"], size * k, self.surfaces, lighting=self.lighting)
        self._render(scene, cfg)  # warm-up: builds the buffers and pipelines
        gs = self.r.upload(scene, **self._settings(cfg))  # the scene just made ready (kept, read only)
        runs = [self._render(scene, cfg) for _ in range(self.frames)]
        f = runs[-1]
        passes = {p: float(np.median([r.timings.get(p, 0.0) for r in runs])) for p in f.timings}
        nospec = self._render(build_scene(cfg["surface"], cfg["level"], cfg["setup"], size * k, self.surfaces, ks=0.0,
                                          lighting=self.lighting), cfg)

        if not (np.isfinite(f.color).all() and np.isfinite(nospec.color).all()):
            raise DeviceError(f"the renderer returned non-finite colours for {cfg}")
        t = self.truth_of(cfg["surface"], cfg["setup"], size, k)
        color = truth.box_filter(f.color, k)
        specular = color - truth.box_filter(nospec.color, k)
        covered = f.visibility >= 0
        coverage = truth.box_filter(covered, k)
        both = (coverage >= 1.0) & t.mask
        vis = f.visibility[k // 2 :: k, k // 2 :: k]
        prim, _, levels = self.surfaces[cfg["surface"]]
        rec = {
            "block": block,
            **cfg,
            "params": levels[cfg["level"]],
            "primitive": prim,
            "vertices": len(gs.prep.positions),
            "facets": len(gs.prep.faces),
            "gpu_ms": float(np.median([r.gpu_ms for r in runs])),
            "gpu_ms_min": float(min(r.gpu_ms for r in runs)),  # the least disturbed frame, on a shared machine
            "passes_ms": passes,
            "wall_ms": float(np.median([r.wall_ms for r in runs])),
            "shading": metrics.shading_error(color, t.color, both),
            # against the true surface's share of each pixel (SILHOUETTE_SAMPLES^2 rays a pixel) whatever the
            # render's own samples: one sample a pixel pays for its staircase, supersampling shows what it saves
            "silhouette": metrics.silhouette_error(coverage, self.coverage_of(cfg["surface"], cfg["setup"], size)),
            "highlight": metrics.highlight(specular, t.specular),
            "mach": metrics.mach_banding(metrics.luminance(color), vis, metrics.luminance(t.color), valid=t.mask),
            "work": metrics.work(cfg["mode"], len(gs.prep.positions), len(gs.prep.faces), int(covered.sum())),
            "bytes": metrics.bytes_uploaded(gs),
        }
        if block in ("precision", "arithmetic", "interpolants") or cfg.get("vs_reference"):
            rec["vs_reference"] = self._vs_reference(scene, cfg, f)
        self.results.append(rec)
        s = rec["shading"]
        self.log(f"{block:13s} {cfg['surface']:9s} L{cfg['level']} {cfg['setup']:10s} {cfg['mode']:7s} "
                 f"{cfg['precision']}{' fast' if cfg.get('arithmetic') == 'fast' else ''} "
                 f"{cfg['interpolation'][:5]} {cfg['raster'][:4]} {k}x {size}px: "
                 f"RMSE {s['rmse'] if s['rmse'] is not None else float('nan'):.5f}, {rec['gpu_ms']:.2f} ms")
        return rec

    def _vs_reference(self, scene, cfg, frame) -> dict:
        """The GPU image against the float64 reference of the same mesh: the precision's own error."""
        from polyshade.science import reference
        from polyshade.scene.prepare import prepare

        prep = prepare(scene.replace(mode=cfg["mode"], precision=cfg["precision"], interpolation=cfg["interpolation"]))
        ref = reference.render(prep)
        both = (frame.visibility >= 0) & (ref.triangle >= 0)
        return metrics.shading_error(frame.color, ref.color, both)


# ---------------------------------------------------------------------------
# the sweep
# ---------------------------------------------------------------------------


def plan(quick: bool, scanline_ok: bool) -> tuple[dict, list[tuple[str, dict]]]:
    """(surfaces, [(block, config)]) of the sweep; see the module docstring for the design."""
    surfaces = QUICK_SURFACES if quick else SURFACES
    runs = []
    size = 48 if quick else CENTRAL["size"]
    setups = ("between", "vertex") if quick else SETUPS
    for surface, (_, _, levels) in surfaces.items():
        for setup in setups:
            for level in range(len(levels)):
                for mode in MODES:
                    runs.append(("tessellation", dict(surface=surface, setup=setup, level=level, mode=mode, size=size)))
    levels = (2,) if quick else (1, 3, 5)
    around = ("between",) if quick else ("between", "point_near")
    axes = [("precision", "precision", ("fp16", "fp64")),
            # exact (the central point, again) and fast one after the other: a fair time ratio
            ("arithmetic", "arithmetic", ("exact", "fast")),
            ("interpolation", "interpolation", ("screen",)),
            ("supersampling", "samples", (2,) if quick else (2, 4)),
            ("resolution", "size", (96,) if quick else (128, 512, 1024)),
            ("interpolants", "interpolants", ("planes",))]
    if scanline_ok:
        axes.insert(2, ("raster", "raster", ("scanline",)))
    for block, key, values in axes:
        for setup in around:
            for level in levels if block != "resolution" or quick else (3, 5):
                for value in values:
                    for mode in MODES:
                        if key in ("interpolation", "interpolants") and mode == "flat":
                            continue  # flat shading interpolates nothing
                        cfg = dict(surface="sphere", setup=setup, level=level, mode=mode, size=size)
                        cfg[key] = value
                        runs.append((block, cfg))
    if quick:  # the precision block's fp32 point, for the ordering fp64 <= fp32 <= fp16
        runs += [("precision", dict(surface="sphere", setup="between", level=2, mode=m, size=size)) for m in MODES]
    else:
        runs += [("precision", dict(surface="sphere", setup=s, level=lv, mode=m))
                 for s in around for lv in levels for m in MODES]
    return surfaces, runs


def add_parser(subparsers):
    p = subparsers.add_parser("tradeoff", help="measure the speed / accuracy trade of the shading modes")
    p.add_argument("--quick", action="store_true", help="a tiny sweep (seconds), for CI")
    p.add_argument("-o", "--output", default="docs", help="directory for tradeoff.json, .md and the pictures (default: docs)")
    p.add_argument("--frames", type=int, help="timed frames per configuration (default 9, --quick 2)")
    p.add_argument("--lighting", default="phong",
                   help="lighting model: phong (default), blinn-phong, a .glsl file (twin beside it) or module:name")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_dask_options(p, "measure", " (the GPU times then share the cores: compare them within one run only)",
                     threads=False)
    p.add_argument("-f", "--force", action="store_true", help="overwrite existing output files")
    return p


OUTPUTS = ("tradeoff.json", "tradeoff.md", "tradeoff_pareto.png")


def _machine(info) -> str:
    from polyshade.science.report import machine

    return machine(info)


def run(args) -> int:
    from polyshade.cli.output import check_output
    from polyshade.render.renderer import Renderer

    out_dir = Path(args.output)
    if not out_dir.is_dir():
        raise InputError(f"-o {args.output}: not a directory")
    pictures = ("compare_sphere.png",) if args.quick else ("compare_sphere.png", "compare_vertex.png",
                                                            "compare_point_near.png", "compare_torus.png")
    paths = {name: check_output(str(out_dir / name), "-o", args.force) for name in OUTPUTS + pictures}
    frames = args.frames or (2 if args.quick else 9)
    if frames < 1:
        raise InputError(f"--frames: must be >= 1, got {frames}")
    # a model file is named as the user gave it, relative to here; a bad one is refused before any render
    lighting = str(Path(args.lighting).resolve()) if args.lighting.endswith(".glsl") else args.lighting
    models.resolve(lighting)
    t0 = time.perf_counter()
    with Renderer(device=args.device) as r:
        scan = scanline_status(r)
        print("raster scanline:", scan or "available")
        surfaces, runs = plan(args.quick, scan is None)
        sweep = Sweep(r, frames, surfaces, lighting=lighting)
        dask = on_dask(args, tasks=len(_groups(runs)))  # a task per truth image
        with Progress(len(runs), "tradeoff", args.quiet) as progress:
            if dask:
                _on_dask(args, runs, frames, surfaces, lighting, sweep, progress)
            for block, cfg in [] if dask else runs:
                try:
                    sweep.measure(block, **cfg)
                except PolyshadeError as e:  # one configuration the renderer cannot do: say so, go on
                    sweep.failed.append({"block": block, **cfg, "error": f"{type(e).__name__}: {e}"})
                    print(f"{block} {cfg}: {type(e).__name__}: {e}")
                progress.update()
        from polyshade.cli.compare import compare_figure

        shots = {"compare_sphere.png": ("sphere", 2, "between"), "compare_vertex.png": ("sphere", 2, "vertex"),
                 "compare_point_near.png": ("sphere", 3, "point_near"), "compare_torus.png": ("torus", 2, "grazing")}
        size = 48 if args.quick else 192
        for name in pictures:
            surface, level, setup = shots[name]
            compare_figure(r, build_scene(surface, level, setup, size, surfaces if surface in surfaces else SURFACES,
                                          lighting=lighting),
                           paths[name], title=f"{surface}, level {level}, light {setup}", force=args.force)
        info = r.ctx.info
        meta = {"machine": _machine(info), "lighting": lighting, "device": info.name, "driver": info.driver, "quick": bool(args.quick),
                "frames": frames, "raster_scanline": scan or "available", "target_rmse": TARGET,
                "sweep_seconds": time.perf_counter() - t0, "central": CENTRAL,
                "on": (f"Dask, {args.scheduler or os.environ.get('POLYSHADE_SCHEDULER')}"
                       if args.dask_workers == "scheduler"
                       else f"Dask LocalCluster, {args.dask_workers} workers" if dask else "one process"),
                "surfaces": {k: {"primitive": v[0], "transform": v[1], "levels": v[2]} for k, v in surfaces.items()},
                "setups": {s: [dataclasses.asdict(lt) for lt in lights(s)] for s in SETUPS},
                "material": dataclasses.asdict(MATERIAL), "eye": EYE.tolist()}
    data = {"meta": meta, "results": sweep.results, "failed": sweep.failed}
    from polyshade.files import publish_all

    # the data, its plot and its report written together: a failure leaves none of the three
    publish_all([(paths["tradeoff.json"], json.dumps(_finite(data), indent=1), "-o"),
                 (paths["tradeoff_pareto.png"], pareto_plot(data), "-o"),
                 (paths["tradeoff.md"], report(data, [n for n in pictures]), "-o")], force=args.force)
    print(f"{len(sweep.results)} configurations in {meta['sweep_seconds']:.0f} s; wrote "
          + ", ".join(str(p) for p in paths.values()))
    return 0


_SWEEPS: dict = {}  # on a Dask worker: (frames, lighting, surfaces) -> Sweep, its truth images kept


def _measure_group(group: list, frames: int, surfaces: dict, lighting: str, options: dict) -> list:
    """On a Dask worker: measure ``group`` [(index, block, cfg), ...]; [(index, record or failure, ok)]."""
    from polyshade.batch.worker import renderer

    key = (frames, lighting, repr(surfaces), repr(sorted(options.items())))
    if key not in _SWEEPS:
        _SWEEPS[key] = Sweep(renderer(options), frames, surfaces, log=lambda *a: None, lighting=lighting)
    sweep = _SWEEPS[key]
    sweep._truth.clear()  # a task is one truth image's configurations: keep none beyond it
    # the 1024-pixel truth images take ~7 GB: one such task at a time on the whole cluster
    large = any({**CENTRAL, **cfg}["size"] * {**CENTRAL, **cfg}["samples"] >= LARGE_PX for _, _, cfg in group)
    if large:
        from distributed import Semaphore

        with Semaphore(max_leases=1, name="polyshade-tradeoff-large"):
            return _measure(sweep, group)
    return _measure(sweep, group)


LARGE_PX = 1024  # image side (size x samples) from which a task holds the cluster's one large lease


def _measure(sweep, group) -> list:
    out = []
    for index, block, cfg in group:
        try:
            out.append((index, sweep.measure(block, **cfg), True))
        except PolyshadeError as e:
            out.append((index, {"block": block, **cfg, "error": f"{type(e).__name__}: {e}"}, False))
        sweep.results.clear()
    return out


def _groups(runs) -> dict:
    """The sweep's Dask tasks: its configurations by surface, light set-up, size and samples."""
    groups: dict = {}
    for index, (block, cfg) in enumerate(runs):
        c = {**CENTRAL, **cfg}
        groups.setdefault((c["surface"], c["setup"], c["size"], c["samples"]), []).append((index, block, cfg))
    return groups


def _on_dask(args, runs, frames, surfaces, lighting, sweep, progress) -> None:
    """The sweep's measurements on Dask: a task per surface, light set-up, size and samples (the
    configurations that share a truth image), their records put back in the sweep's order."""
    from distributed import as_completed

    groups = _groups(runs)
    options = {"device": args.device} if args.device else {}
    done = {}
    with cluster(args) as client:
        futures = [client.submit(_measure_group, g, frames, surfaces, lighting, options, pure=False)
                   for g in sorted(groups.values(), key=len, reverse=True)]
        for future in as_completed(futures):
            for index, rec, ok in future.result():
                if index not in done:
                    done[index] = (rec, ok)
                    progress.update()
    for index in sorted(done):
        rec, ok = done[index]
        (sweep.results if ok else sweep.failed).append(rec)


def _finite(o):
    """JSON-safe copy: numpy scalars as numbers, tuples as lists, inf and nan as null."""
    if isinstance(o, dict):
        return {str(k): _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if isinstance(o, (bool, np.bool_)):
        return bool(o)
    if isinstance(o, (int, np.integer)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    return o


# ---------------------------------------------------------------------------
# the report: every sentence below is computed from the results
# ---------------------------------------------------------------------------

LABEL = LABELS


def _sel(results, **kw) -> list[dict]:
    return [r for r in results if all(r.get(k) == v for k, v in kw.items())]


def _one(results, **kw) -> dict | None:
    found = _sel(results, **kw)
    return found[0] if found else None


def _f(x, digits=4) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        if x != 0 and (abs(x) < 10 ** -digits or abs(x) >= 1e5):
            return f"{x:.2e}"
        return f"{x:.{digits}f}"
    return str(x)


def _rmse(r):
    return r["shading"]["rmse"] if r else None


def _table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_f(v) if not isinstance(v, str) else v for v in row) + " |" for row in rows]
    return "\n".join(lines)


def cheapest_under(results, target=TARGET, **kw) -> dict | None:
    """The configuration with the fewest facets (then least GPU time) whose RMSE is below target."""
    ok = [r for r in _sel(results, **kw) if r["shading"]["rmse"] is not None and r["shading"]["rmse"] < target]
    return min(ok, key=lambda r: (r["facets"], r["gpu_ms"])) if ok else None


def _need_sentence(results, surface, setup) -> str:
    tess = _sel(results, block="tessellation", surface=surface, setup=setup)
    if not tess:
        return ""
    parts = []
    for m in MODES:
        c = cheapest_under(tess, mode=m)
        if c:
            parts.append(f"{LABEL[m]} needs {c['facets']} facets and {c['gpu_ms']:.2f} ms "
                         f"(RMSE {c['shading']['rmse']:.5f})")
        else:
            best = min((r for r in tess if r["mode"] == m and r["shading"]["rmse"] is not None),
                       key=lambda r: r["shading"]["rmse"], default=None)
            if best:
                parts.append(f"{LABEL[m]} never gets there up to {max(r['facets'] for r in tess)} facets "
                             f"(its best is RMSE {best['shading']['rmse']:.5f} at {best['facets']} facets)")
    return (f"To keep the RMSE below 1/255 on the {surface.replace('_', ' ')} (light: {setup}), "
            + "; ".join(parts) + ".")


def _interpolants_sentence(res) -> list[str]:
    """The interpolants block: plane equations against the weights (the precision block's fp32
    point of the same mesh), error against the float64 reference and shade + payload ms."""
    planes = [r for r in _sel(res, block="interpolants", setup="between") if r.get("vs_reference")]
    if not planes:
        return []
    lv = max(r["level"] for r in planes)
    bits = []
    for m in MODES:
        p = _one(planes, mode=m, level=lv)
        w = _one(_sel(res, block="precision", setup="between", precision="fp32"), mode=m, level=lv)
        if not (p and w and w.get("vs_reference")):
            continue
        ms = {k: r["passes_ms"].get("shade", 0.0) + r["passes_ms"].get("payload", 0.0) for k, r in (("p", p), ("w", w))}
        bits.append(f"{LABEL[m]} {p['vs_reference']['rmse']:.2e} against {w['vs_reference']['rmse']:.2e} "
                    f"(max {p['vs_reference']['max']:.1e} against {w['vs_reference']['max']:.1e}), "
                    f"{ms['p']:.2f} against {ms['w']:.2f} ms")
    if not bits:
        return []
    return [f"Plane equations of the interpolants (`interpolants = \"planes\"`, set up once a triangle) against "
            f"the default weights on the {_one(planes, level=lv)['facets']}-facet icosphere at "
            f"{planes[0]['size']} px: RMSE against the float64 reference of the same mesh, "
            f"and GPU ms of the shade and payload passes: " + "; ".join(bits) + "."]


def conclusions(data) -> list[str]:
    res, out = data["results"], []
    tess = _sel(res, block="tessellation")
    for surface in dict.fromkeys(r["surface"] for r in tess):
        for setup in dict.fromkeys(r["setup"] for r in tess):
            s = _need_sentence(res, surface, setup)
            if s:
                out.append(s)

    # Phong against Gouraud at equal tessellation: the highlight
    hl = []
    for r in _sel(tess, mode="gouraud"):
        p = _one(tess, mode="phong", surface=r["surface"], setup=r["setup"], level=r["level"])
        if p and r["highlight"]["peak_error"] is not None and p["highlight"]["peak_error"] is not None:
            hl.append((r, p))
    if hl:
        wins = sum(abs(p["highlight"]["peak_error"]) < abs(g["highlight"]["peak_error"]) for g, p in hl)
        out.append(f"At equal tessellation Phong's highlight peak error is below Gouraud's in {wins} of {len(hl)} "
                   f"surface/light/level points.")
        for setup in ("between", "vertex"):
            g = _one(tess, mode="gouraud", surface="sphere", setup=setup, level=3)
            p = _one(tess, mode="phong", surface="sphere", setup=setup, level=3)
            if g and p and g["highlight"]["peak_error"] is not None:
                tp = g["highlight"]["truth_peak"]
                out.append(
                    f"On the icosphere of {g['facets']} facets with the highlight {'between vertices' if setup == 'between' else 'on a vertex'}, "
                    f"the truth's specular peak is {tp:.3f}; Gouraud's is off by {g['highlight']['peak_error']:+.3f} "
                    f"({100 * abs(g['highlight']['peak_error']) / tp:.0f}%), sits {g['highlight']['position_error']:.1f} px away "
                    f"and loses {100 * g['highlight']['area_lost']:.0f}% of the highlight area; Phong is off by "
                    f"{p['highlight']['peak_error']:+.3f}, {p['highlight']['position_error']:.1f} px away, "
                    f"loses {100 * p['highlight']['area_lost']:.0f}%.")

    # silhouettes do not depend on the shading mode
    sph = _sel(tess, surface="sphere", setup="between")
    if sph:
        levels = sorted({r["level"] for r in sph})
        spread = max(max(r["silhouette"]["pixels"] for r in _sel(sph, level=lv))
                     - min(r["silhouette"]["pixels"] for r in _sel(sph, level=lv)) for lv in levels)
        lo, hi = _one(sph, level=levels[0], mode="phong"), _one(sph, level=levels[-1], mode="phong")
        out.append(f"Polygonal silhouettes remain whatever the mode (the three modes' silhouette errors differ by at "
                   f"most {spread:.0f} px at any level): on the sphere at {lo['size']} px the silhouette error falls "
                   f"from {lo['silhouette']['pixels']:.0f} px at {lo['facets']} facets to "
                   f"{hi['silhouette']['pixels']:.0f} px at {hi['facets']} facets.")
    ss = _sel(res, block="supersampling", mode="phong", setup="between")
    for r in ss:
        base = _one(res, block="tessellation", surface="sphere", setup="between", level=r["level"], mode="phong",
                    size=r["size"])
        if base and r["samples"] == max(x["samples"] for x in ss) and r["level"] == max(x["level"] for x in ss):
            out.append(f"Supersampling {r['samples']}x{r['samples']} (Phong, {r['facets']} facets) brings the "
                       f"silhouette error from {base['silhouette']['pixels']:.1f} to {r['silhouette']['pixels']:.1f} px "
                       f"and the RMSE from {_f(_rmse(base), 5)} to {_f(_rmse(r), 5)}, for {r['gpu_ms']:.1f} ms "
                       f"instead of {base['gpu_ms']:.1f} ms of GPU time.")

    # precision: the shading term against the float64 reference of the same mesh
    prec = [r for r in _sel(res, block="precision", setup="between") if r.get("vs_reference")]
    if prec:
        lv = max(r["level"] for r in prec)
        bits = []
        for m in MODES:
            e = {p: (_one(prec, mode=m, level=lv, precision=p) or {}).get("vs_reference", {}).get("rmse")
                 for p in ("fp16", "fp32", "fp64")}
            if all(v is not None for v in e.values()):
                bits.append(f"{LABEL[m]} {e['fp16']:.2e} / {e['fp32']:.2e} / {e['fp64']:.2e}")
        if bits:
            g = _one(prec, mode="phong", level=lv, precision="fp32")
            h = _one(prec, mode="phong", level=lv, precision="fp16")
            tess_err = _rmse(g)
            p16 = h["vs_reference"]["rmse"]
            verdict = (f"fp16 alone ({p16:.2e}) is {p16 / tess_err:.1f} times the tessellation error there, "
                       f"fp32 {g['vs_reference']['rmse'] / tess_err:.1e} times")
            out.append(f"Against the float64 reference of the same {g['facets']}-facet mesh the RMSE of fp16 / fp32 / "
                       f"fp64 is " + "; ".join(bits) + f"; the fp32 Phong image is {tess_err:.2e} from the truth, "
                       f"so {verdict}.")

    s = _arithmetic_sentence(res)
    if s:
        out.append(s)
    out += _interpolants_sentence(res)

    # Mach bands
    for lv in (2, 3):
        g = _one(tess, mode="gouraud", surface="sphere", setup="between", level=lv)
        p = _one(tess, mode="phong", surface="sphere", setup="between", level=lv)
        if g and p and g["mach"]["slope_jump"] is not None:
            out.append(f"Mach bands: across the triangle edges of the {g['facets']}-facet icosphere the intensity slope "
                       f"jumps by {g['mach']['slope_jump']:.2e} per px on average in Gouraud shading, "
                       f"{p['mach']['slope_jump']:.2e} in Phong shading, and {g['mach']['truth_slope_jump']:.2e} on "
                       f"the true sphere at the same pixels ({g['mach']['crossings']} edge crossings).")
            break

    # cost
    big = _sel(res, block="resolution")
    if big:
        size = max(r["size"] for r in big)
        lv = max(r["level"] for r in big if r["size"] == size)
        row = {m: _one(big, size=size, level=lv, mode=m, setup="between") for m in MODES}
        if all(row.values()):
            out.append(f"At {size}x{size} on {row['phong']['facets']} facets a frame costs "
                       + ", ".join(f"{LABEL[m]} {row[m]['gpu_ms']:.1f} ms (shade pass {row[m]['passes_ms'].get('shade', 0):.1f} ms)"
                                   for m in MODES) + " of GPU time.")
    out += _front_sentences(res)
    return out


def _config(r) -> str:
    """A point of the Pareto plot in words: mode, the options away from the central setting, facets."""
    opts = [o for o, on in (("fast arithmetic", r.get("arithmetic") == "fast"),
                            ("plane equations", r.get("interpolants", "weights") == "planes")) if on]
    return f"{LABEL[r['mode']]}{' with ' + ' and '.join(opts) if opts else ''} on {r['facets']} facets"


def _front_sentences(res, surface: str = "sphere", setup: str = "between") -> list[str]:
    """The sphere panel's Pareto front (``front_of``: every point drawn, fast arithmetic and plane
    equations included), its fastest point under 1/255, and how far apart the blocks' timings lie."""
    points = front_candidates(res, surface, setup)
    if not points:
        return []
    front = front_of(res, surface, setup)
    out = []
    under = [r for r in points if r["shading"]["rmse"] < TARGET]
    if under:
        fastest = min(under, key=lambda r: (r["gpu_ms"], r["shading"]["rmse"]))
        out.append(f"The fastest {surface.replace('_', ' ')} configuration under 1/255 at {fastest['size']} px "
                   f"(light {setup}), of the {len(points)} the Pareto plot draws, is {_config(fastest)}, "
                   f"{fastest['gpu_ms']:.2f} ms (RMSE {fastest['shading']['rmse']:.5f}).")
    n_fast = sum(r.get("arithmetic") == "fast" for r in front)
    n_planes = sum(r.get("interpolants", "weights") == "planes" for r in front)
    out.append(f"The Pareto front of GPU time against RMSE on the {surface.replace('_', ' ')} (light {setup}), "
               f"across the modes and over every point of the plot, fast arithmetic and plane equations included: "
               + "; ".join(f"{_config(r)}, {r['gpu_ms']:.2f} ms, RMSE {_f(r['shading']['rmse'], 5)}" for r in front)
               + f" ({len(front)} points, {n_fast} with fast arithmetic, {n_planes} with plane equations).")
    # the same configurations timed in two blocks: how much of a point's place is when it was timed
    ratios = sorted(a["gpu_ms"] / t["gpu_ms"] for a in _sel(res, block="arithmetic", arithmetic="exact",
                                                               surface=surface, setup=setup)
                    for t in [_one(res, block="tessellation", surface=surface, setup=setup, mode=a["mode"],
                                   level=a["level"], size=a["size"])] if t and t["gpu_ms"])
    if (n_fast or n_planes) and ratios:
        out.append(f"The blocks were timed at different moments on a shared machine: the arithmetic block's exact "
                   f"renders took a median {ratios[len(ratios) // 2]:.2f} times the tessellation block's GPU time for "
                   f"the same {len(ratios)} configurations, so where a fast-arithmetic or plane-equation point "
                   f"lies against the curves is partly the machine's; within a block (the exact / fast shade pass "
                   f"above) the options compare like with like.")
    return out


def _arithmetic_sentence(res) -> str:
    """Fast against exact arithmetic: error against the float64 reference and the truth, and time."""
    ar = [r for r in _sel(res, block="arithmetic", setup="between") if r.get("vs_reference")]
    pairs = [(e, f) for e in _sel(ar, arithmetic="exact")
             for f in [_one(ar, arithmetic="fast", mode=e["mode"], level=e["level"])] if f]
    if not pairs:
        return ""
    lv = max(e["level"] for e, _ in pairs)
    at = {e["mode"]: (e, f) for e, f in pairs if e["level"] == lv}
    errors = "; ".join(f"{LABEL[m]} {at[m][0]['vs_reference']['rmse']:.2e} / {at[m][1]['vs_reference']['rmse']:.2e} "
                       f"(max {at[m][0]['vs_reference']['max']:.1e} / {at[m][1]['vs_reference']['max']:.1e})"
                       for m in MODES if m in at)
    times = "; ".join(f"{LABEL[m]} {at[m][0]['passes_ms'].get('shade', 0):.2f} / "
                      f"{at[m][1]['passes_ms'].get('shade', 0):.2f} ms" for m in MODES if m in at)
    ratios = sorted(e["passes_ms"]["shade"] / f["passes_ms"]["shade"] for e, f in pairs
                    if e["passes_ms"].get("shade") and f["passes_ms"].get("shade"))
    median = ratios[len(ratios) // 2] if ratios else float("nan")
    s = (f"Fast arithmetic (`[render] arithmetic = \"fast\"`, {pairs[0][0]['precision']}) against exact on the "
         f"{next(iter(at.values()))[0]['facets']}-facet icosphere (light between): RMSE against the float64 reference "
         f"exact / fast {errors}")
    if "phong" in at:
        e, f = at["phong"]
        te, tf = _rmse(e), _rmse(f)
        s += (f"; against the truth the Phong image's RMSE is {te:.5f} exact and {tf:.5f} fast, so the approximation's "
              f"own error ({f['vs_reference']['rmse']:.1e}) is {f['vs_reference']['rmse'] / te:.1e} times the "
              f"tessellation error there")
    return (s + f"; shade pass exact / fast {times}; over the block's {len(pairs)} pairs at {pairs[0][0]['size']} px "
            f"the shade pass's time exact / fast has median {median:.2f} (the 1024-pixel figures are in "
            f"docs/benchmarks.md, \"Fast arithmetic\").")


def report(data, pictures) -> str:
    meta, res = data["meta"], data["results"]
    lines = ["# The speed / accuracy trade of flat, Gouraud and Phong shading", "",
             "Generated by `polyshade tradeoff" + (" --quick" if meta["quick"] else "") + "`; every number is in "
             "`tradeoff.json`, and every sentence below is computed from it.", "",
             f"Machine: {meta['machine']}.", f"Device: {meta['device']}, driver {meta['driver']}.",
             f"{len(res)} configurations, {meta['frames']} timed frames each after a warm-up frame (medians), "
             f"{meta['sweep_seconds']:.0f} s in all. Times are medians over frames on a CPU device shared with "
             "other work, so single timings can be off by a factor of a few; `gpu_ms_min` in the JSON is each "
             "configuration's least disturbed frame.", "",
             f"Rasterization path `scanline`: {meta['raster_scanline']}.", "",
             "## Conclusions", ""]
    lines += [f"- {c}" for c in conclusions(data)]
    lines += ["", "## How it is measured", "",
              "The truth is the analytic surface ray-cast in float64 with exact normals, same camera, lights and "
              "material (`polyshade.science.truth`). Shading error (RMSE, max, PSNR, all channels of linear colour) is taken "
              "on the pixels both images cover fully; silhouette error is the coverage one has and the other lacks, "
              "in pixels, against the true surface's share of each pixel (8 x 8 rays a pixel, whatever the render's "
              "own samples: a render of one sample a pixel pays for its staircase). The highlight is the set of pixels whose specular intensity (luminance of colour minus the "
              "colour rendered with ks = 0) is at least half the truth's specular peak; its peak error is "
              "render peak minus truth peak, its position error the distance between the peaks (plateau centroids), "
              "area lost the fraction of the truth's highlight the render does not reach. Mach banding is the mean "
              "jump of the intensity slope across triangle edges, each slope measured inside one triangle, with the "
              "same measure on the truth at the same pixels (`polyshade.science.metrics`).", "",
              "Sweep design: the tessellation block runs every surface, lighting set-up, mode and tessellation level "
              f"at the central setting {meta['central']}; the other blocks move one axis at a time away from it on the "
              "icosphere (see `polyshade.cli.tradeoff`). GPU ms is the sum of the passes' timestamps; wall ms is the "
              "host's time for the whole render call, readback included.", ""]
    if pictures:
        lines += ["## Pictures", ""] + [f"![{p}]({p})" for p in pictures] + [""]
    lines += ["![Pareto plot: GPU time against RMSE](tradeoff_pareto.png)", ""]

    lines += ["## Tessellation", ""]
    tess = _sel(res, block="tessellation")
    for surface in dict.fromkeys(r["surface"] for r in tess):
        for setup in dict.fromkeys(r["setup"] for r in tess):
            rows = []
            for lv in sorted({r["level"] for r in _sel(tess, surface=surface, setup=setup)}):
                m = {k: _one(tess, surface=surface, setup=setup, level=lv, mode=k) for k in MODES}
                if not all(m.values()):
                    continue
                g, p = m["gouraud"], m["phong"]
                rows.append([lv, p["facets"]] + [_rmse(m[k]) for k in MODES] + [m[k]["gpu_ms"] for k in MODES]
                            + [p["silhouette"]["pixels"], g["highlight"]["peak_error"], p["highlight"]["peak_error"],
                               g["highlight"]["area_lost"], p["highlight"]["area_lost"],
                               g["mach"]["slope_jump"], p["mach"]["slope_jump"], g["mach"]["truth_slope_jump"]])
            if rows:
                lines += [f"### {surface}, light {setup}", "",
                          _table(["level", "facets", "RMSE flat", "RMSE Gouraud", "RMSE Phong", "ms flat", "ms Gouraud",
                                  "ms Phong", "silhouette px", "peak err G", "peak err P", "area lost G", "area lost P",
                                  "Mach G", "Mach P", "Mach truth"], rows), ""]

    lines += ["## Around the central setting (icosphere)", ""]
    for block in ("precision", "arithmetic", "interpolation", "raster", "supersampling", "resolution", "interpolants"):
        rows = []
        for r in _sel(res, block=block):
            vr = (r.get("vs_reference") or {}).get("rmse")
            rows.append([r["setup"], r["level"], r["facets"], LABEL[r["mode"]], r["precision"],
                         r.get("arithmetic", "exact"), r["interpolation"],
                         r["raster"], f"{r['samples']}x", r["size"], _rmse(r), vr, r["shading"]["max"],
                         r["silhouette"]["pixels"], r["highlight"]["peak_error"], r["gpu_ms"], r["wall_ms"]])
        if rows:
            lines += [f"### {block}", "",
                      _table(["light", "level", "facets", "mode", "precision", "arithmetic", "interp.", "raster",
                              "samples", "px",
                              "RMSE", "RMSE vs fp64 ref.", "max", "silhouette px", "peak err", "GPU ms", "wall ms"],
                             rows), ""]
        elif block == "raster":
            lines += ["### raster", "", f"Skipped: {meta['raster_scanline']}.", ""]

    if data.get("failed"):
        lines += ["## Configurations the renderer failed", ""]
        lines += [f"- {f['block']} {f['surface']} level {f['level']} {f['setup']} {f['mode']}: {f['error'][:300]}"
                  for f in data["failed"]] + [""]
    lines += ["## Work done and memory uploaded (icosphere, light between, central setting)", ""]
    rows = []
    for r in _sel(res, block="tessellation", surface="sphere", setup="between"):
        w = r["work"]
        rows.append([r["level"], r["facets"], LABEL[r["mode"]], w["vertices_lit"], w["facets_lit"], w["pixels_lit"],
                     w["pixels_covered"], (r["bytes"]["uploaded"] or 0) / 1024, (r["bytes"]["allocated"] or 0) / 1024,
                     " ".join(f"{k} {v:.2f}" for k, v in r["passes_ms"].items())])
    lines += [_table(["level", "facets", "mode", "vertices lit", "facets lit", "pixels lit", "pixels covered",
                      "KiB uploaded", "KiB allocated", "GPU ms per pass"], rows), ""]
    return "\n".join(lines)


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats in both time and error (smaller is better)."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def front_candidates(results, surface: str, setup: str = "between") -> list[dict]:
    """The configurations a surface's panel of the Pareto plot draws, every one a candidate for its front:
    the tessellation block (every mode and level), the interpolants block (plane equations, drawn +) and
    the arithmetic block's fast renders (x), on ``surface`` under ``setup``, where the RMSE was measured.
    (The arithmetic block's exact renders are configurations of the tessellation block timed again
    beside the fast ones; they are not drawn.)"""
    return [r for r in results if r["surface"] == surface and r["setup"] == setup and r["shading"]["rmse"]
            and (r["block"] in ("tessellation", "interpolants")
                 or (r["block"] == "arithmetic" and r.get("arithmetic") == "fast"))]


def front_of(results, surface: str, setup: str = "between") -> list[dict]:
    """The Pareto front of GPU time against RMSE across every mode of a panel (``front_candidates``),
    fastest first."""
    points = front_candidates(results, surface, setup)
    return [points[i] for i in pareto_front([(r["gpu_ms"], r["shading"]["rmse"]) for r in points])]


def pareto_plot(data, dpi: int = 72) -> bytes:
    """GPU ms against RMSE, one curve per mode (tessellation rising along it), one panel per surface: PNG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tess = _sel(data["results"], block="tessellation", setup="between")
    surfaces = list(dict.fromkeys(r["surface"] for r in tess))
    # precision and arithmetic, away from the central setting: their own panel, against the float64 reference
    vs_ref = [r for r in data["results"] if r["block"] in ("precision", "arithmetic") and r["setup"] == "between"
              and (r.get("vs_reference") or {}).get("rmse")]
    n = len(surfaces) + bool(vs_ref)
    cols = min(2, n)
    rows_ = -(-n // cols)
    fig, axes = plt.subplots(rows_, cols, figsize=(5.2 * cols, 4.0 * rows_), dpi=dpi, squeeze=False)
    colors = dict(zip(MODES, ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")))
    for ax, surface in zip(axes.ravel(), surfaces):
        points = front_candidates(data["results"], surface)
        for m in MODES:
            rs = sorted((r for r in _sel(points, block="tessellation", mode=m)), key=lambda r: r["facets"])
            ax.plot([r["gpu_ms"] for r in rs], [r["shading"]["rmse"] for r in rs], "o-", color=colors[m],
                    label=LABEL[m], ms=4, lw=1.2)
            # the interpolants block (plane equations) as +, the arithmetic block's fast renders as x
            for block, marker, ms, label in (("interpolants", "+", 8, "planes"), ("arithmetic", "x", 7,
                                                                                 "arithmetic fast")):
                rs = _sel(points, block=block, mode=m)
                if rs:
                    ax.plot([r["gpu_ms"] for r in rs], [r["shading"]["rmse"] for r in rs], marker, color=colors[m],
                            ms=ms, label=f"{LABEL[m]}, {label}")
        # one front across every mode and every point drawn
        front = front_of(data["results"], surface)
        ax.plot([r["gpu_ms"] for r in front], [r["shading"]["rmse"] for r in front], "k:", lw=1,
                label="Pareto front (every point)")
        ax.axhline(TARGET, color="gray", lw=0.8, ls="--")
        ax.text(min(r["gpu_ms"] for r in points), TARGET * 1.1, "1/255", fontsize=7, color="gray")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("GPU ms per frame (median)")
        ax.set_ylabel("RMSE against the truth")
        ax.set_title(f"{surface}, light between vertices (tessellation rises along each curve)", fontsize=8)
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=7)
    if vs_ref:
        ax = axes.ravel()[len(surfaces)]
        markers = {("fp16", "exact"): "s", ("fp32", "exact"): "o", ("fp64", "exact"): "^", ("fp32", "fast"): "x"}
        seen = set()
        for r in vs_ref:
            key = (r["precision"], r.get("arithmetic", "exact"))
            label = f"{key[0]}{' fast' if key[1] == 'fast' else ''}"
            ax.plot(r["gpu_ms"], r["vs_reference"]["rmse"], markers.get(key, "+"), color=colors[r["mode"]],
                    ms=6, mfc="none" if key[1] == "exact" else None,
                    label=None if (r["mode"], key) in seen else f"{LABEL[r['mode']]} {label}")
            seen.add((r["mode"], key))
        ax.axhline(TARGET, color="gray", lw=0.8, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("GPU ms per frame (median)")
        ax.set_ylabel("RMSE against the float64 reference, same mesh")
        levels = ", ".join(str(lv) for lv in sorted({r["level"] for r in vs_ref}))
        ax.set_title(f"icosphere, light between: precision and arithmetic (levels {levels})", fontsize=8)
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=6, ncol=2)
    for ax in axes.ravel()[n:]:
        ax.set_axis_off()
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return buf.getvalue()

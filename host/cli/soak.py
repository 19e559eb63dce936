"""``polyshade soak``: render a rotating mix for minutes and show that nothing drifts or leaks.

Every round renders each case of a fixed mix (the example scenes, the
primitives, the test meshes where the repository has them; flat, Gouraud and
Phong; three sizes; both backends; float and 8-bit output) twice, from 1, 2
or 4 threads sharing one Renderer, and checks each frame against the first
render of its case, bit for bit (colour, visibility keys, 8-bit image). Then
it frees the Renderer's scenes and makes, uses and closes a second Renderer,
so uploads, pipeline creation and teardown are soaked too.

After each round it samples the resident memory (RSS), the open file
descriptors and the live Vulkan objects (polyshade.gpu.objects). It fails
(exit 1) on any mismatch or render error, on Vulkan objects left alive once a
round's scenes are freed or a Renderer is closed, on open file descriptors
above the warm-up's peak plus FD_SLACK, or on RSS above the warm-up's peak plus
RSS_SLACK_MIB (the warm-up: WARMUP_ROUNDS rounds or the first tenth of the
run, whichever is longer; the caches, the driver's threads and the
allocator's arenas settle in it).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import threading
import time
from pathlib import Path

from polyshade.cli.progress import Progress
from polyshade.errors import InputError
from polyshade.shading.modes import MODES as _MODE_TABLE

MODES = tuple(sorted(_MODE_TABLE, key=lambda m: _MODE_TABLE[m].cost))  # flat, gouraud, phong

RSS_SLACK_MIB = 64.0  # growth of resident memory past the warm-up's peak that is still allowed
WARMUP_ROUNDS = 3  # rounds (or a tenth of the run, if more) whose peak RSS and fds are the baseline
FD_SLACK = 4  # open file descriptors past the warm-up's peak that are still allowed
SIZES = ((48, 40), (96, 72), (160, 120))
BACKENDS = ("compute", "graphics")
THREADS = (1, 2, 4)
PRIMITIVES = (("icosphere", {"subdivisions": 3}), ("uv_sphere", {"rings": 12, "segments": 24}),
              ("torus", {"minor": 0.35}), ("box", {}), ("cylinder", {"sections": 24}))


def add_parser(sub):
    p = sub.add_parser("soak", help="render a rotating mix of scenes for a while, checking every frame and "
                                    "watching memory, file descriptors and Vulkan objects")
    p.add_argument("--minutes", type=float, help="how long to run (default 1)")
    p.add_argument("--frames", type=int, help="stop after about this many frames instead (whole rounds)")
    p.add_argument("--cases", type=int, help="use only the first N cases of the mix (short runs)")
    p.add_argument("--validation", action="store_true", help="with the Khronos validation layer: any message "
                                                             "is a failure")
    p.add_argument("--json", help="also write the figures to this JSON file")
    p.add_argument("--device", help="substring of the Vulkan device name (default: lavapipe)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("-f", "--force", action="store_true", help="overwrite the --json file")


def _slope(x, y) -> float:
    """Least-squares slope of y over x (0 for fewer than two distinct x)."""
    n = len(x)
    if n < 2:
        return 0.0
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / sxx if sxx > 0 else 0.0


def rss_mib() -> float:
    """Resident memory of this process now, MiB (/proc/self/status)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def open_fds() -> int:
    try:
        return len(os.listdir("/proc/self/fd"))
    except OSError:
        return -1


def cases() -> list:
    """(name, Scene, overrides) of the mix: every source in every mode; size, backend and output rotate."""
    from polyshade.scene.demo import SCENES_DIR
    from polyshade.scene.format import Object, Scene

    sources = [(p.stem, Scene.load(p)) for p in sorted(SCENES_DIR.glob("*.toml"))]
    sources += [(name, Scene(objects=[Object(primitive=name, params=params, rotate=(20.0, 30.0, 0.0))]))
                for name, params in PRIMITIVES]
    meshes = Path(__file__).resolve().parents[2] / "tests" / "meshes"
    for mesh in ("spot.obj", "teapot.obj"):
        if (meshes / mesh).is_file():  # in a checkout of the repository, not in an installed package
            sources.append((mesh, Scene(objects=[Object(mesh=str(meshes / mesh), cull="none")])))
    out = []
    i = 0
    for name, scene in sources:
        for mode in MODES:
            w, h = SIZES[i % len(SIZES)]
            backend = BACKENDS[(i // 2) % len(BACKENDS)]
            over = dict(mode=mode, width=w, height=h, backend=backend)
            if i % 5 == 4 and backend == "compute":
                over["output"] = "rgba8"
            out.append((f"{name} {mode} {w}x{h} {backend}{' rgba8' if 'output' in over else ''}", scene, over))
            i += 1
    # dealt with a stride prime to the count, so that any first few cases differ in source, mode and size
    stride = next(k for k in (7, 11, 13, 5, 1) if len(out) % k)
    return [out[(j * stride) % len(out)] for j in range(len(out))]


def digest(frame) -> str:
    """A hash of everything a frame holds: its 8-bit image, and its float colour and visibility keys if any."""
    h = hashlib.sha256(frame.image.tobytes())
    if frame.color is not None:
        h.update(frame.color.tobytes())
        h.update(frame.visibility.tobytes())
    return h.hexdigest()


class Soak:
    def __init__(self, device=None, validation=False):
        self.device, self.validation = device, validation
        self.first: dict = {}  # case name -> digest of its first render
        self.frames = self.mismatches = self.errors = 0
        self.mismatched: list = []
        self.error_lines: list = []
        self._lock = threading.Lock()

    def check(self, name, frame):
        d = digest(frame)
        with self._lock:
            self.frames += 1
            first = self.first.setdefault(name, d)
            if d != first:
                self.mismatches += 1
                if len(self.mismatched) < 10:
                    self.mismatched.append(name)

    def error(self, name, exc):
        with self._lock:
            self.errors += 1
            if len(self.error_lines) < 10:
                self.error_lines.append(f"{name}: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}")

    def render(self, renderer, case):
        name, scene, over = case
        try:
            self.check(name, renderer.render(scene, **over))
        except Exception as exc:  # counted and reported; the soak goes on
            self.error(name, exc)

    def round(self, renderer, mix, threads: int, repeat: int = 2):
        """Every case ``repeat`` times, its cases dealt to ``threads`` threads sharing ``renderer``."""
        def work(j):
            for case in mix[j::threads]:
                for _ in range(repeat):
                    self.render(renderer, case)

        if threads == 1:
            work(0)
            return
        pool = [threading.Thread(target=work, args=(j,)) for j in range(threads)]
        for t in pool:
            t.start()
        for t in pool:
            t.join()


def run(args) -> int:
    from polyshade.gpu import objects
    from polyshade.render.renderer import Renderer

    if args.minutes is not None and not (args.minutes > 0):
        raise InputError("--minutes: must be a positive number")
    if args.frames is not None and args.frames < 1:
        raise InputError("--frames: must be at least 1")
    if args.json and os.path.lexists(args.json) and not args.force:  # said now, not after the soak
        raise InputError(f"--json {args.json}: file exists; pass --force to overwrite it")
    minutes = args.minutes if args.minutes is not None else (None if args.frames else 1.0)
    mix = cases()
    if args.cases is not None:
        if args.cases < 1:
            raise InputError("--cases: must be at least 1")
        mix = mix[: args.cases]
    per_round = 2 * len(mix) + 2  # each case twice, and two frames of a fresh Renderer
    soak = Soak(args.device, args.validation)
    t0 = time.perf_counter()
    deadline = t0 + 60.0 * minutes if minutes is not None else None
    total = int(60 * minutes) if minutes is not None else args.frames
    unit = "s" if minutes is not None else "frames"
    samples = []  # (round, seconds, frames, rss MiB, fds, live Vulkan objects)
    leaks = []
    base_objects = objects.live()
    rss0, fds0 = rss_mib(), open_fds()
    with Progress(total, f"soak ({unit})", args.quiet) as progress:
        shared = Renderer(device=args.device, validation=args.validation)
        own = sum(objects.live().values()) - sum(base_objects.values())  # the Renderer's own objects
        r = 0
        try:
            while True:
                threads = THREADS[r % len(THREADS)]
                soak.round(shared, mix, threads)
                shared.forget()
                live_shared = sum(objects.live().values()) - sum(base_objects.values())
                if live_shared != own:
                    leaks.append(f"round {r}: {live_shared - own} Vulkan objects alive after freeing every scene")
                # a fresh Renderer each round: made, two frames, closed; every object it made must go with it
                with Renderer(device=args.device, validation=args.validation) as fresh:
                    for case in (mix[r % len(mix)], mix[(r * 7 + 3) % len(mix)]):
                        soak.render(fresh, case)
                r += 1
                now = time.perf_counter()
                samples.append((r, now - t0, soak.frames, rss_mib(), open_fds(),
                                sum(objects.live().values()) - sum(base_objects.values())))
                if samples[-1][5] != own:
                    leaks.append(f"round {r}: {samples[-1][5] - own} Vulkan objects alive after a Renderer closed")
                if minutes is not None:
                    progress.update(max(0, min(total, int(now - t0)) - progress.done))
                    if now >= deadline:
                        break
                else:
                    progress.update(min(per_round, total - progress.done))
                    if soak.frames >= args.frames:
                        break
        finally:
            shared.close()
    elapsed = time.perf_counter() - t0
    end_objects = {k: v - base_objects.get(k, 0) for k, v in objects.live().items() if v != base_objects.get(k, 0)}
    made, destroyed = objects.totals()
    first = samples[0]
    # warm-up: the first WARMUP_ROUNDS rounds, or the first tenth of the run if longer; what the caches,
    # the driver's threads and the allocator take then is the baseline, and growth past it is the leak
    warm = samples[: max(WARMUP_ROUNDS, len(samples) // 10)]
    rss_warm = max(s[3] for s in warm)
    fds_warm = max(s[4] for s in warm)
    rss_bound = rss_warm + RSS_SLACK_MIB
    fd_bound = fds_warm + FD_SLACK
    rss_max = max(s[3] for s in samples)
    fds_max = max(s[4] for s in samples)
    after = samples[len(warm):]
    slope = _slope([s[1] for s in after], [s[3] for s in after]) * 3600 if len(after) > 2 else 0.0
    problems = list(leaks[:5])
    if rss_max > rss_bound:
        problems.append(f"RSS grew to {rss_max:.0f} MiB, past the warm-up's {rss_warm:.0f} + {RSS_SLACK_MIB:.0f}")
    if fds_max > fd_bound:
        problems.append(f"open file descriptors grew to {fds_max}, past the warm-up's {fds_warm} + {FD_SLACK}")
    if end_objects:
        problems.append(f"Vulkan objects alive after every Renderer closed: {end_objects}")
    figures = {
        "minutes": round(elapsed / 60, 2), "rounds": len(samples), "cases": len(mix), "frames": soak.frames,
        "mismatches": soak.mismatches, "errors": soak.errors, "validation": bool(args.validation),
        "warmup_rounds": len(warm),
        "rss_mib": {"start": round(rss0, 1), "after_first_round": round(first[3], 1),
                    "warmup_max": round(rss_warm, 1), "end": round(samples[-1][3], 1), "max": round(rss_max, 1),
                    "bound": round(rss_bound, 1), "slope_after_warmup_mib_per_hour": round(slope, 1)},
        "fds": {"start": fds0, "after_first_round": first[4], "warmup_max": fds_warm, "end": samples[-1][4],
                "max": fds_max, "bound": fd_bound},
        "vulkan_objects": {"renderer_own": own, "max_live_after_round": max(s[5] for s in samples),
                           "made": made, "destroyed": destroyed, "alive_at_end": sum(end_objects.values())},
        # (round, seconds, frames, RSS MiB, fds, live Vulkan objects) after each round, at most 200 of them
        "samples": [[a, round(b, 1), c, round(d, 1), e, f] for a, b, c, d, e, f in samples[:: max(1, len(samples) // 200)]],
        "mismatched": soak.mismatched, "error_lines": soak.error_lines, "problems": problems,
    }
    print(f"soak: {figures['frames']} frames in {figures['rounds']} rounds of {len(mix)} cases, "
          f"{elapsed / 60:.1f} min; mismatches {soak.mismatches}, errors {soak.errors}")
    print(f"  RSS MiB: start {rss0:.0f}, after round 1 {first[3]:.0f}, warm-up max {rss_warm:.0f} "
          f"({len(warm)} rounds), end {samples[-1][3]:.0f}, max {rss_max:.0f} (bound {rss_bound:.0f}), "
          f"after warm-up {slope:+.0f} MiB/h")
    print(f"  open fds: start {fds0}, after round 1 {first[4]}, end {samples[-1][4]}, max {fds_max} (bound {fd_bound})")
    print(f"  Vulkan objects: {made} made, {destroyed} destroyed, {own} held by an idle Renderer, "
          f"{sum(end_objects.values())} alive at the end")
    for line in soak.mismatched[:3]:
        print(f"  mismatch: {line}")
    for line in soak.error_lines[:3]:
        print(f"  error: {line}")
    for line in problems:
        print(f"  problem: {line}")
    if args.json:
        from polyshade.files import publish

        publish(args.json, json.dumps(figures, indent=2) + "\n", force=args.force, flag="--json")
    sys.stdout.flush()
    return 1 if (soak.mismatches or soak.errors or problems) else 0

"""Time to the first image: `polyshade render` (the demo, three modes) on an empty cache and a warm one.

    python bench/cold_start.py [--runs 3] [--also DIR ...]

Each run is a fresh process with its own POLYSHADE_CACHE_DIR: "cold" starts
from an empty folder (no SPIR-V, no Vulkan pipeline cache, no Mesa shader
cache), "warm" reuses the folder of the cold run before it. ``--also DIR``
times another checkout's host/ the same way, alternating with this one in
the same run (the machine's speed swings; compare within one run only).
Prints a table and writes the "cold-start" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

import report  # noqa: E402  (bench/report.py: the machine line and the Markdown section)


def one(package_root: Path | None, cache: str, out: str) -> float:
    env = dict(os.environ, POLYSHADE_CACHE_DIR=cache)
    env.pop("POLYSHADE_VALIDATION", None)
    if package_root is not None:  # another checkout: its host/ as the package polyshade
        link = Path(cache).parent / "pp"
        link.mkdir(exist_ok=True)
        target = link / "polyshade"
        if not target.exists():
            target.symlink_to(package_root / "host")
        env["PYTHONPATH"] = str(link)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "polyshade", "render", "-o", out, "--force"], env=env, check=True,
                   capture_output=True)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--also", action="append", default=[], help="another checkout to time beside this one")
    args = ap.parse_args(argv)
    def label(d) -> str:
        rev = subprocess.run(["git", "-C", str(d), "log", "-1", "--format=%h %s"], capture_output=True, text=True)
        return f"commit {rev.stdout.strip()[:60]}" if rev.returncode == 0 else f"checkout {Path(d).name}"

    roots = {label(ROOT): None, **{label(d): Path(d).resolve() for d in args.also}}
    times = {k: {"cold": [], "warm": []} for k in roots}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.runs):
            for label, root in roots.items():
                cache = os.path.join(tmp, f"{len(times[label]['cold'])}-{abs(hash(label))}", "cache")
                os.makedirs(cache)
                out = os.path.join(tmp, "demo.png")
                times[label]["cold"].append(one(root, cache, out))
                times[label]["warm"].append(one(root, cache, out))
    rows = [[label, statistics.median(t["cold"]), min(t["cold"]), statistics.median(t["warm"])]
            for label, t in times.items()]
    header = ["code", "cold s (median)", "cold s (best)", "warm s (median)"]
    print(report.markdown_table(header, rows))
    from polyshade import Renderer

    with Renderer() as r:
        machine = report.machine(r.device_info)
    body = "\n".join([
        "## Time to the first image",
        "",
        f"`python bench/cold_start.py --runs {args.runs}`: `polyshade render` of the built-in demo (flat, Gouraud",
        "and Phong, 320x320), each a fresh process; cold: an empty POLYSHADE_CACHE_DIR (no SPIR-V, pipeline",
        "or Mesa shader cache); warm: the same folder again. Wall seconds of the whole command.",
        "",
        report.markdown_table(header, rows),
        "",
        f"Measured {machine}.",
    ])
    report.write_section(ROOT / "docs" / "benchmarks.md", "cold-start", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())

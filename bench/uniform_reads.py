"""What a read costs a lane: storage buffer against uniform buffer, at one address or at many.

    python bench/uniform_reads.py [--repeats 5] [--json bench/uniform_reads.json]

glsl/bench/uload.comp runs, in each of 65,536 lanes, a loop of 4 x 48
steps of two dependent vec4 reads and a multiply-add (96 reads a pass of
the inner loop), from a 1 KiB buffer bound as a storage buffer
(FROM_UBO 0) or a uniform buffer (FROM_UBO 1), at an address every lane
shares (DIVERGENT 0) or one of 8 that differ between neighbouring lanes
(DIVERGENT 1). GPU time from timestamps, the best of ``--repeats`` runs
after one that compiles; ns a lane-read = time / (lanes x 384). The four
variants run one after the other in one process: compare within a run.
This is the measurement behind the uniform rows (polyshade.render.uniform_rows,
docs/benchmarks.md "Uniform rows").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

LANES = 1 << 16
REPS = 4
READS = REPS * 96


def measure(repeats: int) -> dict:
    from polyshade.gpu.commands import Recording
    from polyshade.gpu.memory import STORAGE, UNIFORM, Buffer
    from polyshade.gpu.pipeline import ComputePass
    import report  # bench/report.py

    out = {}
    with report.device_objects() as (ctx, pool, made):
        src = Buffer(ctx, 64 * 16, usage=(STORAGE, UNIFORM), name="src")
        src.write(np.full(256, 0.5, np.float32))
        dst = Buffer(ctx, 16 * LANES, name="dst")
        made += [src, dst]
        expected = np.float32(0.0)
        for _ in range(READS // 2):
            expected = np.float32(expected * np.float32(0.5) + np.float32(0.5))
        for divergent in (0, 1):
            for ubo in (0, 1):
                p = ComputePass(ctx, "bench/uload.comp", bindings={0: "uniform" if ubo else "storage", 1: "storage"},
                                defines={"FROM_UBO": ubo, "REPS": REPS, "DIVERGENT": divergent}, name="uload")
                p.bind({0: src, 1: dst})
                rec = Recording(ctx, pool)
                made += [p, rec]
                rec.begin()
                rec.mark("start")
                rec.dispatch(p, (LANES // 64,))
                rec.mark("reads")
                rec.end()
                times = []
                for _ in range(repeats + 1):  # the first run compiles: not counted
                    rec.submit()
                    times.append(rec.timings()["reads"])
                # every lane ran the chain s = s * 0.5 + 0.5 from 0 (all the buffer's values are 0.5)
                if not np.allclose(dst.array(np.float32, 4 * LANES), expected):
                    raise SystemExit("uload.comp: the lanes did not read the buffer")
                best = min(times[1:])
                key = f"{'uniform' if ubo else 'storage'} buffer, {'differing' if divergent else 'one'} address"
                out[key] = {"ms": best, "ns_per_lane_read": best * 1e6 / (LANES * READS)}
        out["_machine"] = report.machine(ctx.info)
        return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None, help="write the figures, with the machine, to this file")
    args = ap.parse_args(argv)
    import report  # bench/report.py

    res = measure(args.repeats)
    machine = res.pop("_machine")
    rows = [[k, f"{v['ms']:.2f}", f"{v['ns_per_lane_read']:.2f}"] for k, v in res.items()]
    report.print_and_save(machine, ["read", "GPU ms (best)", "ns a lane-read"], rows,
                          {"machine": machine, "lanes": LANES, "reads_a_lane": READS, "repeats": args.repeats,
                           "rows": res}, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

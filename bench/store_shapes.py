"""What a storage-buffer write costs a lane on this device, by its shape.

    python bench/store_shapes.py [--rounds 7] [--json bench/store_shapes.json]

glsl/bench/stores.comp: 2^20 keys (8 MiB) or 2^20 colours (16 MiB), each
lane writing 8 consecutive ones (as a raster_large lane writes a row of its
block, or a shade lane its run): one 64-bit key a store, two or four keys
a store (one vector of 64-bit words), one key an atomicMin, one 16-byte
colour a store (two 64-bit words, as the shade passes write it), two
colours a store. On lavapipe every storage-buffer write whose address
differs between lanes is a loop over the lanes with one scalar store a
64-bit word, so the shapes differ in trips and words per trip. The kinds
alternate round by round in one process (this machine's speed swings);
the figure is the median over rounds, in ns a key or a colour, and each
kind's result is checked. Behind docs/benchmarks.md "Stores: their shapes, and moving them".
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

N = 1 << 20
RUN = 8
KINDS = {  # KIND: (what, bytes an item)
    0: ("one key a store (uint64_t)", 8),
    1: ("two keys a store (u64vec2)", 8),
    2: ("four keys a store (u64vec4)", 8),
    3: ("one key an atomicMin", 8),
    4: ("one colour a store (u64vec2)", 16),
    5: ("two colours a store (u64vec4)", 16),
}


def expected(kind: int) -> np.ndarray:
    v = np.arange(N, dtype=np.uint64) * np.uint64(2654435761)
    if KINDS[kind][1] == 16:
        return np.stack([v, v + np.uint64(1)], axis=1).reshape(-1)
    return v


def measure(rounds: int) -> dict:
    from polyshade.gpu.commands import Recording
    from polyshade.gpu.memory import Buffer
    from polyshade.gpu.pipeline import ComputePass
    import report  # bench/report.py

    with report.device_objects() as (ctx, pool, made):
        buf = Buffer(ctx, 16 * N, name="words")
        made.append(buf)
        recs = {}
        for kind in KINDS:
            p = ComputePass(ctx, "bench/stores.comp", bindings={0: "storage"}, defines={"KIND": kind, "RUN": RUN},
                            name=f"stores{kind}")
            p.bind({0: buf})
            rec = Recording(ctx, pool)
            made += [p, rec]
            rec.begin()
            rec.mark("start")
            rec.dispatch(p, (N // RUN // 64,))
            rec.mark("stores")
            rec.end()
            recs[kind] = rec
        times = {k: [] for k in KINDS}
        for r in range(rounds + 1):  # the first round compiles: not counted
            for kind, rec in recs.items():
                words = expected(kind).size
                buf.array(np.uint64, words)[:] = np.uint64(0xFFFFFFFFFFFFFFFF)  # atomicMin keeps the value
                rec.submit()
                if r:
                    times[kind].append(rec.timings()["stores"])
                if not np.array_equal(buf.array(np.uint64, words), expected(kind)):
                    raise SystemExit(f"stores.comp KIND {kind}: the buffer does not hold the values written")
        rows = {}
        for kind, (what, _) in KINDS.items():
            ms = statistics.median(times[kind])
            rows[what] = {"ms": ms, "ns_an_item": ms * 1e6 / N, "rounds_ms": times[kind]}
        return {"rows": rows, "machine": report.machine(ctx.info)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--json", default=None, help="write the figures, with the machine, to this file")
    args = ap.parse_args(argv)
    import report  # bench/report.py

    res = measure(args.rounds)
    rows = res["rows"]
    one_key = rows[KINDS[0][0]]["ns_an_item"]
    one_colour = rows[KINDS[4][0]]["ns_an_item"]
    table = []
    for kind, (what, size) in KINDS.items():
        ns = rows[what]["ns_an_item"]
        base = one_key if size == 8 else one_colour
        table.append([what, f"{rows[what]['ms']:.2f}", f"{ns:.2f}", f"{base / ns:.2f}"])
    report.print_and_save(res["machine"], ["write", "GPU ms (median)", "ns a key or colour",
                                           "speed-up against one a store"], table,
                          {"machine": res["machine"], "items": N, "run": RUN, "rounds": args.rounds, "rows": rows},
                          args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

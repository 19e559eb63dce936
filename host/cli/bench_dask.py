"""``polyshade bench --workers N`` / ``--scheduler ADDRESS``: the bench's rows as Dask tasks.

A row (one scene at one size, all its modes, the compute backend and its
peers, their frames alternating) runs whole on one worker, so its ratios
come from one process (polyshade.cli.bench.bench_row). A row holds a
``distributed.Lock`` named after its worker's host while it runs: no two
timed rows overlap on one machine, while rows on different machines run at
once. Each worker opens the bench's three renderers (compute, graphics,
OpenGL) at its first row and keeps them. The caller measures the roofline
on its own machine before any row is sent, puts the rows back in the
bench's order, and reports the machine of each host with the rows it ran.

The bench stays in this process by default: on one machine the host lock
runs the rows one after the other anyway, so a local cluster only adds its
start-up.
"""

from __future__ import annotations

import socket
import sys
import time

_PEERS: dict = {}  # on a worker: (device, opengl) -> the bench's renderers, held for the process's life


def add_options(p) -> None:
    p.add_argument("--workers", type=int, metavar="N",
                   help="run the rows as tasks on a Dask LocalCluster of N worker processes (default: in this "
                        "process; on one machine a per-host lock runs the rows one at a time anyway, so a "
                        "LocalCluster only adds its start-up)")
    p.add_argument("--scheduler", help="run the rows as tasks on a running Dask scheduler; rows on the same host "
                                       "take turns, rows on different hosts run at once; the report names each "
                                       "row's host")
    p.add_argument("--threads", type=int, help="lavapipe threads per LocalCluster worker (default: every core, as "
                                               "rows take turns on a host)")


def _renderers(device, opengl_wanted: bool) -> tuple[dict, str | None, str | None]:
    """This worker's {backend: renderer}, its OpenGL peer's name, and why there is none."""
    import atexit

    key = (device, opengl_wanted)
    if key not in _PEERS:
        from polyshade.render.renderer import Renderer
        from polyshade.science import opengl

        reason = "left out (--no-opengl)" if not opengl_wanted else opengl.available()
        gl = opengl.GLPeer(keep_scenes=1) if reason is None else None
        peers = {"compute": Renderer(device=device, keep_scenes=2), "graphics": Renderer(device=device, keep_scenes=1),
                 "opengl": gl}
        if not _PEERS:
            atexit.register(_close)
        _PEERS[key] = (peers, f"{gl.renderer}, OpenGL {gl.version}" if gl else None, reason)
    return _PEERS[key]


def _close() -> None:
    for peers, _, _ in _PEERS.values():
        for r in peers.values():
            if r is not None:
                r.close()
    _PEERS.clear()


def row_task(bench_row, index: int, name: str, size, s, device, opengl_wanted: bool) -> dict:
    """On a worker: bench row ``index`` (polyshade.cli.bench.bench_row, passed in: that module imports this
    one) under its host's lock; the row's results and where and when it ran."""
    import os

    from distributed import Lock

    from polyshade.science.report import machine

    host = socket.gethostname()
    with Lock(f"polyshade-bench-{host}"):
        start = time.time()
        peers, gl_name, reason = _renderers(device, opengl_wanted)
        results, reference_ms, notes = bench_row(peers, name, size, s)
        end = time.time()
    for m in results:
        m.update(hostname=host, worker_pid=os.getpid(), row_start=start, row_end=end)
    return {"index": index, "host": host, "results": results, "reference_ms": reference_ms, "notes": notes,
            "machine": machine(peers["compute"].ctx.info), "gl_name": gl_name, "gl_reason": reason,
            "start": start, "end": end}


def run_rows(args, s, row_keys: list, progress, say, bench_row):
    """Every row of ``row_keys`` [(scene, size)] as a task running ``bench_row``; (results, reference ms,
    notes, machine lines, OpenGL peer name) as the in-process bench gathers them, rows in the bench's order."""
    from distributed import as_completed

    from polyshade.cli.output import cluster

    from polyshade.batch.cluster import cores

    args.dask_workers = args.workers if args.workers else "scheduler"
    if args.threads is None:  # rows take turns on a host: each may use all its cores while it runs
        args.threads = cores()
    done = {}
    with cluster(args) as client:
        futures = [client.submit(row_task, bench_row, i, name, size, s, args.device, not args.no_opengl, pure=False)
                   for i, (name, size) in enumerate(row_keys)]
        for future in as_completed(futures):
            row = future.result()
            done[row["index"]] = row
            progress.update(len(s.modes))
            if say is not None:
                for m in row["results"]:
                    say(m["scene"], m["triangles"], m["size"], m["mode"], m["backend"], m)
                print(f"bench: {row_keys[row['index']][0]} {row_keys[row['index']][1]}² on {row['host']}: "
                      f"{row['end'] - row['start']:.1f} s", file=sys.stderr, flush=True)
    results, reference_ms, notes, hosts, gl_name = [], {}, [], {}, None
    for i in sorted(done):
        row = done[i]
        results += row["results"]
        reference_ms.update(row["reference_ms"])
        notes += row["notes"]
        gl_name = gl_name or row["gl_name"]
        if row["gl_reason"] and not args.no_opengl:
            notes.append(f"OpenGL peer on {row['host']}: {row['gl_reason']}")
        name, size = row_keys[i]
        hosts.setdefault(row["host"], [row["machine"], []])[1].append(f"{name} {size}²")
    machines = [f"Machine {host} (rows {', '.join(rows)}): {m}" for host, (m, rows) in hosts.items()]
    return results, reference_ms, list(dict.fromkeys(notes)), machines, gl_name

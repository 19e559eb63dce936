"""Where the work runs by default (--workers auto), workers writing their own frames (--write-on-workers),
and bench rows as Dask tasks under a per-host lock.

The expected decisions are worked out by hand from the rule in docs/batch.md: a LocalCluster of
min(cores // threads, tasks) workers when that is 2 or more (and, for a render batch, at least
AUTO_MIN_FRAMES frames); this process otherwise.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap

import pytest

from polyshade.batch import cluster as C
from polyshade.batch import worker
from polyshade.batch.manifest import Manifest
from polyshade.batch.run import run
from polyshade.batch.worker import write_frame
from polyshade.errors import InputError
from polyshade.files import OutputError
from dask_cluster import batch_here, client  # noqa: F401  (a module's 2-worker LocalCluster)

SCENE = """
[image]
width = {w}
height = {h}
[[light]]
type = "point"
position = [1.5, 1.0, 2.5]
[[object]]
primitive = "icosphere"
subdivisions = 1
"""
ANIMATION = """
[animation]
frames = {n}
orbit = 120.0
[[animation.track]]
key = "light[0].position"
keys = [[0, [-2.0, 1.0, 2.5]], [{last}, [2.0, 1.0, 2.5]]]
"""


def anim(path, n, w=16, h=12):
    path.write_text(textwrap.dedent(SCENE.format(w=w, h=h)) + textwrap.dedent(ANIMATION.format(n=n, last=n - 1)))
    return path


def polyshade(*args, env_extra=None, cwd=None):
    env = {k: v for k, v in os.environ.items() if k not in ("POLYSHADE_WORKERS", "POLYSHADE_SCHEDULER")}
    env.update(POLYSHADE_VALIDATION="1", **(env_extra or {}))
    return subprocess.run([sys.executable, "-m", "polyshade", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=300)


def test_auto_decides_by_tasks_frames_and_cores(monkeypatch):
    monkeypatch.delenv("POLYSHADE_WORKERS", raising=False)
    monkeypatch.delenv("POLYSHADE_SCHEDULER", raising=False)
    monkeypatch.setattr(C, "cores", lambda: 2)
    assert C.requested_workers(None) == "auto"
    assert C.workers_for("auto", tasks=1) == 0  # one task: this process
    assert C.workers_for("auto", tasks=5) == 2  # a sweep of 5 tasks on 2 cores: 2 workers
    assert C.workers_for("auto", tasks=5, threads=2) == 0  # 2 // 2 = one worker: this process
    assert C.workers_for("auto", tasks=16, frames=C.AUTO_MIN_FRAMES) == 2
    assert C.workers_for("auto", tasks=16, frames=C.AUTO_MIN_FRAMES - 1) == 0  # too short a batch
    assert C.workers_for(0, tasks=16, frames=1000) == 0 and C.workers_for(3, tasks=1) == 3  # forced
    monkeypatch.setattr(C, "cores", lambda: 8)
    assert C.workers_for("auto", tasks=3) == 3 and C.workers_for("auto", tasks=40, threads=2) == 4
    monkeypatch.setattr(C, "cores", lambda: 1)
    assert C.workers_for("auto", tasks=40, frames=1000) == 0  # one core
    # the environment: POLYSHADE_WORKERS is the default; a scheduler takes the work unless --workers 0
    monkeypatch.setenv("POLYSHADE_WORKERS", "0")
    assert C.requested_workers(None) == 0 and C.requested_workers(2) == 2
    monkeypatch.setenv("POLYSHADE_WORKERS", "many")
    with pytest.raises(InputError, match="POLYSHADE_WORKERS=many"):
        C.requested_workers(None)
    monkeypatch.delenv("POLYSHADE_WORKERS")
    monkeypatch.setenv("POLYSHADE_SCHEDULER", "tcp://example:8786")
    assert C.requested_workers(None) == "scheduler" and C.requested_workers(0) == 0


def test_default_a_long_batch_on_a_cluster_a_frame_and_a_short_batch_here(tmp_path):
    """Without --workers: a batch of AUTO_MIN_FRAMES frames starts a LocalCluster (on 2 or more cores) and
    gives the bytes of --workers 0; a single frame and a two-frame batch render in this process."""
    n = C.AUTO_MIN_FRAMES
    anim(tmp_path / "a.toml", n)
    (tmp_path / "auto").mkdir()
    (tmp_path / "here").mkdir()
    auto = polyshade("render", tmp_path / "a.toml", "-o", tmp_path / "auto" / "{frame:03d}.png")
    here = polyshade("render", tmp_path / "a.toml", "-o", tmp_path / "here" / "{frame:03d}.png", "--workers", "0")
    assert auto.returncode == 0 and here.returncode == 0, auto.stderr[-2000:] + here.stderr[-2000:]
    if C.cores() >= 2:  # n frames of one variant in tasks of 8: min(cores, n / 8) workers
        first = auto.stderr.splitlines()[0]
        assert first.startswith(f"dask: LocalCluster of {min(C.cores(), n // 8)} worker process(es)"), auto.stderr
        assert "started in" in first and "dashboard http://" in first
        assert f"rendered {n} frame(s)" in auto.stdout and "on Dask (LocalCluster of" in auto.stdout
    else:
        assert "dask:" not in auto.stderr and "in this process" in auto.stdout
    assert "dask:" not in here.stderr and "in this process" in here.stdout
    for i in range(n):
        assert (tmp_path / "auto" / f"{i:03d}.png").read_bytes() == (tmp_path / "here" / f"{i:03d}.png").read_bytes()
    a, h = hashes(tmp_path / "auto"), hashes(tmp_path / "here")
    assert a == h and len(a) == n

    # one frame: the single render, no batch, no cluster
    (tmp_path / "one.toml").write_text(textwrap.dedent(SCENE.format(w=16, h=12)))
    one = polyshade("render", "one.toml", "-o", "one.png", cwd=tmp_path)
    assert one.returncode == 0, one.stderr
    assert "dask" not in (one.stderr + one.stdout).lower() and "wrote one.png" in one.stdout
    assert not (tmp_path / "manifest.jsonl").exists()
    # two frames (one scene, two modes): a batch, in this process
    two = polyshade("render", "one.toml", "--mode", "all", "-o", "b_{mode}.png", cwd=tmp_path)
    assert two.returncode == 0, two.stderr
    assert "dask:" not in two.stderr and "rendered 3 frame(s)" in two.stdout and "in this process" in two.stdout


def test_write_frame_accepts_the_same_bytes_and_refuses_others(tmp_path):
    path = tmp_path / "f.png"
    digest, _ = write_frame(path, b"frame one", overwrite=False)
    assert digest == hashlib.sha256(b"frame one").hexdigest() and path.read_bytes() == b"frame one"
    assert write_frame(path, b"frame one", overwrite=False)[0] == digest  # rendered again: the same bytes
    with pytest.raises(OutputError, match="exists with other bytes"):
        write_frame(path, b"frame two", overwrite=False)
    assert path.read_bytes() == b"frame one"
    write_frame(path, b"frame two", overwrite=True)  # --force / --resume
    assert path.read_bytes() == b"frame two"


def test_write_on_workers_refuses_a_movie_in_one_line(tmp_path):
    anim(tmp_path / "a.toml", 4)
    r = polyshade("render", tmp_path / "a.toml", "-o", tmp_path / "a.gif", "--workers", "2", "--write-on-workers")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "--write-on-workers" in r.stderr and "--movie" in r.stderr
    assert not (tmp_path / "a.gif").exists()


@pytest.fixture(scope="module")
def batch(tmp_path_factory, renderer):
    tmp = tmp_path_factory.mktemp("onworkers")
    return batch_here(tmp, anim(tmp / "anim.toml", 10, 40, 32), renderer)


def hashes(folder):
    return {r["output"]: r["sha256"] for r in Manifest(folder / "manifest.jsonl").load().records.values()}


def test_two_workers_writing_their_frames_give_the_single_process_files(client, batch):
    jobs, outputs, here = batch
    there = outputs("there")
    manifest = Manifest(there[0].parent / "manifest.jsonl")
    summary = run(jobs, there, manifest, executor=client, group_size=4, write_on_workers=True)
    assert summary.rendered == 20
    assert all(r.png == b"" and r.nbytes > 0 for r in summary.results.values())  # no bytes came back
    assert {r["written_by"] for r in manifest.load().records.values()} == {"worker"}
    assert len({r.worker for r in summary.results.values()}) == 2
    for a, b in zip(here, there):
        assert a.read_bytes() == b.read_bytes(), b.name
    assert hashes(there[0].parent) == hashes(here[0].parent)
    for rec in manifest.records.values():  # each recorded hash is the file's
        assert hashlib.sha256((there[0].parent / rec["output"]).read_bytes()).hexdigest() == rec["sha256"]


def test_a_worker_killed_while_writing_its_frames_loses_and_repeats_nothing(client, batch, capfd):
    jobs, outputs, here = batch
    pids = client.run(worker.pid)
    killed, seen = [], []

    def kill_the_other(job, result):
        if not killed and len(seen) >= 2:
            address, other = next((a, p) for a, p in pids.items() if p != int(result.worker.split(":")[1]))
            busy = client.processing(workers=[address])[address]
            os.kill(other, signal.SIGKILL)
            killed.append((other, busy))
        seen.append(job.index)

    there = outputs("killed")
    manifest = Manifest(there[0].parent / "manifest.jsonl")
    summary = run(jobs, there, manifest, executor=client, group_size=2, on_result=kill_the_other,
                  write_on_workers=True)
    assert killed and killed[0][1], killed  # the killed worker had a task of frames in hand
    assert sorted(seen) == list(range(20))  # every frame recorded exactly once
    assert summary.rendered == 20 and len(manifest.load().records) == 20
    assert sorted(p.name for p in there[0].parent.glob("*.png")) == sorted(p.name for p in here)  # no stray file
    for a, b in zip(here, there):
        assert a.read_bytes() == b.read_bytes(), b.name
    assert hashes(there[0].parent) == hashes(here[0].parent)
    err = capfd.readouterr().err
    assert "Traceback" not in err, err[-2000:]


def test_bench_rows_on_two_workers_take_turns_on_one_host(tmp_path):
    r = polyshade("bench", "--quick", "--workers", "2", "--no-roofline", "--scenes", "ico4", "soup2k", "--modes",
                  "flat", "--data", tmp_path / "data", "--out", tmp_path / "b.md", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "dask: LocalCluster of 2 worker process(es)" in r.stderr
    rows = json.loads((tmp_path / "b.json").read_text())["rows"]
    backends = {"compute", "compute rgba8", "graphics"} | ({"opengl"} if "OpenGL peer: " not in r.stdout else set())
    assert {(x["scene"], x["backend"]) for x in rows} == {(s, b) for s in ("ico4", "soup2k") for b in backends}
    host = socket.gethostname()
    assert {x["hostname"] for x in rows} == {host}
    assert f"Machine {host} (rows ico4 96², soup2k 96²): " in r.stdout
    spans = sorted({(x["row_start"], x["row_end"]) for x in rows})
    assert len(spans) == 2 and all(a < b for a, b in spans)
    assert len({x["worker_pid"] for x in rows}) == 2  # on two workers: the lock, not one worker's queue
    assert spans[0][1] <= spans[1][0], spans  # one host: the second row started after the first ended
    assert f"one row at a time per host: {host} (rows ico4 96², soup2k 96²): " in (tmp_path / "b.md").read_text()


def test_default_a_sweep_of_two_cases_on_a_cluster_gives_the_rows_of_one_process(tmp_path):
    """stability with two cases: two tasks, so --workers auto starts a cluster (on 2 or more cores) and
    gives the rows of --workers 0, the times apart."""
    args = ("stability", "--quick", "--case", "zero_area", "--case", "light_on_surface", "--json")
    auto, here = polyshade(*args, cwd=tmp_path), polyshade(*args, "--workers", "0", cwd=tmp_path)
    assert auto.returncode == 0 and here.returncode == 0, auto.stderr[-2000:] + here.stderr[-2000:]
    assert ("dask: LocalCluster of 2 worker process(es)" in auto.stderr) == (C.cores() >= 2), auto.stderr
    assert "dask:" not in here.stderr
    a, h = json.loads(auto.stdout), json.loads(here.stdout)
    keys = ("case", "mode", "precision", "max_error", "nonfinite", "coverage_mismatches")
    assert len(h) > 2 and [[r[k] for k in keys] for r in a] == [[r[k] for k in keys] for r in h]


def _write_then_die(jobs, paths, marker):
    """On a worker: render and write ``jobs``, then, the first time only, die before returning (SIGKILL)."""
    from polyshade.batch.worker import render_group_write

    out = render_group_write(jobs, paths, {}, False)
    if not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return out


def test_frames_a_killed_worker_wrote_are_accepted_when_rendered_again_the_same(client, batch, tmp_path):
    """The task's frames are on disk when its worker dies; Dask runs it again on the other worker, which
    finds them there with the same bytes and accepts them. Bytes that differ are refused in one line."""
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    jobs, _, here = batch
    paths = [str(tmp_path / f"{i}.png") for i in range(4)]
    marker = tmp_path / "died"
    results = client.submit(_write_then_die, jobs[:4], paths, str(marker), pure=False).result(timeout=120)
    assert marker.exists()  # the first run wrote the frames and died
    for r, path, want in zip(results, paths, here[:4]):
        data = open(path, "rb").read()
        assert data == want.read_bytes() and r.sha256 == hashlib.sha256(data).hexdigest() and r.png == b""
    # a frame file with other bytes than the render: refused, and left as it was
    other = tmp_path / "other"
    other.mkdir()
    (other / "0.png").write_bytes(b"not this frame")
    from polyshade.batch.worker import render_group_write

    with pytest.raises(OutputError, match=r"exists with other bytes") as err:
        client.submit(render_group_write, jobs[:1], [str(other / "0.png")], {}, False, pure=False).result(timeout=120)
    assert "\n" not in str(err.value)
    assert (other / "0.png").read_bytes() == b"not this frame"

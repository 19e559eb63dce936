"""Batches on Dask distributed: a 2-worker LocalCluster gives the single process's bytes, and a worker killed
mid-batch loses no frame and writes none twice."""

from __future__ import annotations

import os
import signal
import textwrap

import pytest

from polyshade.batch import worker
from polyshade.batch.manifest import Manifest
from polyshade.batch.run import groups, run
from polyshade.scene.format import Scene
from dask_cluster import batch_here, client  # noqa: F401  (a module's 2-worker LocalCluster)

SCENE = """
[image]
width = 40
height = 32
[[light]]
type = "point"
position = [1.5, 1.0, 2.5]
[[object]]
primitive = "icosphere"
subdivisions = 2
[animation]
frames = 10
orbit = 120.0
[[animation.track]]
key = "light[0].position"
keys = [[0, [-2.0, 1.0, 2.5]], [9, [2.0, 1.0, 2.5]]]
"""


@pytest.fixture(scope="module")
def batch(tmp_path_factory, renderer):
    """The jobs, a function making a folder's outputs, and the batch rendered in this process."""
    tmp = tmp_path_factory.mktemp("dask")
    path = tmp / "anim.toml"
    path.write_text(textwrap.dedent(SCENE))
    return batch_here(tmp, path, renderer)


def test_groups_keep_a_variants_frames_together():
    class J:
        def __init__(self, v, i):
            self.variant, self.index = v, i
    jobs = [J("a", i) for i in range(5)] + [J("b", i) for i in range(5, 8)]
    got = [[j.index for j in g] for g in groups(jobs, workers=2, size=8)]
    assert got == [[0, 1, 2], [3, 4], [5, 6], [7]]


def test_two_workers_give_the_single_process_bytes(client, batch):
    jobs, outputs, here = batch
    there = outputs("there")
    summary = run(jobs, there, Manifest(there[0].parent / "manifest.jsonl"), executor=client, group_size=4)
    assert summary.rendered == 20
    for a, b in zip(here, there):
        assert a.read_bytes() == b.read_bytes(), b.name
    used = {r.worker for r in summary.results.values()}
    assert len(used) == 2  # both workers rendered
    assert os.getpid() not in {int(w.split(":")[1]) for w in used}


def test_a_worker_killed_mid_batch_loses_and_repeats_nothing(client, batch, capfd):
    jobs, outputs, here = batch
    pids = client.run(worker.pid)
    killed = []

    def kill_the_other(job, result):
        if not killed and len(seen) >= 3:
            address, other = next((a, p) for a, p in pids.items() if p != int(result.worker.split(":")[1]))
            busy = client.processing(workers=[address])[address]
            os.kill(other, signal.SIGKILL)
            killed.append((other, busy))
        seen.append(job.index)

    seen = []
    there = outputs("killed")
    manifest = Manifest(there[0].parent / "manifest.jsonl")
    summary = run(jobs, there, manifest, executor=client, group_size=2, on_result=kill_the_other)
    assert killed and killed[0][1], killed  # the killed worker had a task of frames in hand
    assert sorted(seen) == list(range(20))  # every frame exactly once
    assert summary.rendered == 20 and len(manifest.load().records) == 20
    for a, b in zip(here, there):
        assert a.read_bytes() == b.read_bytes(), b.name
    err = capfd.readouterr().err
    assert "Traceback" not in err and "WARNING" not in err.upper().replace("WARNINGS", ""), err[-2000:]


def test_the_command_line_on_two_workers_says_only_what_it_did(tmp_path, renderer):
    """`polyshade render A B --mode all --workers 2`: the dashboard's address and the progress on stderr,
    no Dask log line or warning; each file the image of its scene and mode rendered here."""
    import subprocess
    import sys

    import numpy as np
    from PIL import Image

    for name, sub in (("a", 1), ("b", 2)):
        (tmp_path / f"{name}.toml").write_text(textwrap.dedent(SCENE).split("[animation]")[0]
                                               .replace("subdivisions = 2", f"subdivisions = {sub}"))
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    (tmp_path / "out").mkdir()
    r = subprocess.run([sys.executable, "-m", "polyshade", "render", str(tmp_path / "a.toml"), str(tmp_path / "b.toml"),
                        "--mode", "all", "-o", str(tmp_path / "out" / "{scene}_{mode}.png"), "--workers", "2"],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert lines[0].startswith("dask: LocalCluster of 2 worker process(es)") and "dashboard http://" in lines[0]
    assert all(line.startswith("render: ") for line in lines[1:]), r.stderr[-3000:]
    assert "rendered 6 frame(s)" in r.stdout and "on Dask" in r.stdout
    for name in ("a", "b"):
        for mode in ("flat", "gouraud", "phong"):
            got = np.asarray(Image.open(tmp_path / "out" / f"{name}_{mode}.png").convert("RGB"))
            want = renderer.render(Scene.load(tmp_path / f"{name}.toml"), mode=mode).image
            assert np.array_equal(got, want), (name, mode)

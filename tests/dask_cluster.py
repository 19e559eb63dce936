"""A module's 2-worker Dask LocalCluster (1 lavapipe thread each, validation on in the workers):
``from dask_cluster import client``."""

from __future__ import annotations

import os

import pytest

from polyshade.batch.cluster import connect


@pytest.fixture(scope="module")
def client():
    os.environ["POLYSHADE_VALIDATION"] = "1"
    try:
        with connect(workers=2, threads=1, announce=lambda line: None) as c:
            yield c
    finally:
        os.environ.pop("POLYSHADE_VALIDATION", None)


def batch_here(tmp, scene_path, renderer):
    """The flat and Phong frames of the animation at ``scene_path``: its jobs, a function making a
    folder of ``tmp`` and the jobs' outputs in it, and the outputs of the batch rendered in this
    process with ``renderer``."""
    from polyshade.batch.jobs import plan
    from polyshade.batch.manifest import Manifest
    from polyshade.batch.run import run
    from polyshade.batch.template import expand
    from polyshade.scene.format import Scene

    jobs = plan([Scene.load(scene_path)], ["flat", "phong"], names=["anim"])

    def outputs(folder):
        (tmp / folder).mkdir()
        return expand(str(tmp / folder / "{mode}_{frame:02d}.png"), [j.fields for j in jobs])

    here = outputs("here")
    run(jobs, here, Manifest(here[0].parent / "manifest.jsonl"), renderer=renderer)
    return jobs, outputs, here

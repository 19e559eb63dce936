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

"""Shared fixtures for the GPU tests: one validating Renderer per test session (per worker
process where the files run on several, pyproject.toml's addopts).

``Renderer(validation=True)`` enables the Khronos validation layer and raises
``polyshade.errors.ValidationError`` at the end of any render that produced a
validation message, so a validation message fails the test that caused it.
"""

from __future__ import annotations

import os

import pytest

# the suite's commands run in the test's process unless a test asks for Dask (--workers N) or unsets
# this: --workers auto would start a LocalCluster for every sweep and long batch
os.environ["POLYSHADE_WORKERS"] = "0"

from polyshade.render.renderer import Renderer


@pytest.fixture(scope="session")
def renderer():
    r = Renderer(validation=True)
    try:
        yield r
    finally:
        r.close()


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: runs by default but takes tens of seconds (deselect with -m 'not slow')"
    )

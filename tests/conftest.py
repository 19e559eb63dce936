"""Shared fixtures for the GPU tests: one validating Renderer per test session.

``Renderer(validation=True)`` enables the Khronos validation layer and raises
``polyshade.errors.ValidationError`` at the end of any render that produced a
validation message, so a validation message fails the test that caused it.
"""

from __future__ import annotations

import pytest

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

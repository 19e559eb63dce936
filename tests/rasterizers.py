"""Run a test module's renders over both rasterizers: ``from rasterizers import renderer``.

The module's ``renderer`` fixture then wraps the session's validating
Renderer once per rasterizer ("atomic", "tiled"), passing
``rasterizer=...`` to every render, render_bands and upload that does not
name one, so each test of the module holds both to the same expectations.
"""

from __future__ import annotations

import pytest

from polyshade.shading.modes import RASTERIZERS


class Rasterizing:
    """The session Renderer, drawing with ``rasterizer`` unless a call names another."""

    def __init__(self, renderer, rasterizer: str):
        self._renderer, self.rasterizer = renderer, rasterizer

    def render(self, scene, *args, **kw):
        return self._renderer.render(scene, *args, **{"rasterizer": self.rasterizer, **kw})

    def render_bands(self, scene, **kw):
        return self._renderer.render_bands(scene, **{"rasterizer": self.rasterizer, **kw})

    def upload(self, scene, **kw):
        return self._renderer.upload(scene, **{"rasterizer": self.rasterizer, **kw})

    def __getattr__(self, name):
        return getattr(self._renderer, name)


@pytest.fixture(params=RASTERIZERS)
def renderer(renderer, request):
    return Rasterizing(renderer, request.param)

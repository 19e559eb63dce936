"""A module's Renderer with host switches or shader defines set: ``name = switched("name", {...})``.

Many test modules hold an image or a time against the same renderer with
one switch turned (the baseline a change must equal bit for bit, or a
variant forced on): one validating Renderer for the module, closed after it.
"""

from __future__ import annotations

import pytest

from polyshade.render.renderer import Renderer


def switched(name: str, shader_defines: dict, doc: str = ""):
    """A module-scoped fixture ``name``: a validating Renderer with ``shader_defines``."""

    def fixture():
        r = Renderer(validation=True, shader_defines=shader_defines)
        try:
            yield r
        finally:
            r.close()

    fixture.__doc__ = doc or f"A validating Renderer with shader_defines={shader_defines}."
    return pytest.fixture(scope="module", name=name)(fixture)

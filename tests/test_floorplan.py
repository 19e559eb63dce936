"""The floor plan holds: layers import only downward, no import cycles, and the
package carries no test machinery.

Layers, lowest first (README, "Design"): errors and files (atomic writes);
shading (the lighting models and shading modes as data); gpu and scene (side
by side: neither imports the other); render; science; batch and serve (many
frames, on Dask; the web page); cli. A module may import its own layer and those
below. Imports inside functions count too.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

HOST = Path(__file__).resolve().parent.parent / "host"
LAYER = {"errors": 0, "files": 0, "shading": 1, "gpu": 2, "scene": 2, "render": 3, "science": 4,
         "batch": 5, "serve": 5, "cli": 6}
SIBLINGS_APART = {("gpu", "scene"), ("scene", "gpu")}


def modules():
    for path in sorted(HOST.rglob("*.py")):
        rel = path.relative_to(HOST).with_suffix("")
        name = ".".join(("polyshade", *rel.parts)).removesuffix(".__init__")
        yield name, path


def imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("polyshade")}
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("polyshade"):
            assert node.level == 0, f"{path}: relative import"
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYER else None


ALL = dict(modules())


def test_every_module_is_in_a_layer():
    loose = [m for m in ALL if layer_of(m) is None and m not in ("polyshade", "polyshade.__main__")]
    assert loose == []


@pytest.mark.parametrize("module", sorted(ALL))
def test_imports_only_downward(module):
    mine = layer_of(module)
    if mine is None:
        return  # the package's front door and __main__ may import anything
    for target in imports(ALL[module]):
        theirs = layer_of(target)
        if theirs is None:  # the package itself imports every layer: only the top one may import it
            assert mine == "cli" and target in ("polyshade", "polyshade.__version__"), f"{module} imports {target}"
            continue
        assert LAYER[theirs] <= LAYER[mine], f"{module} ({mine}) imports {target} ({theirs}), a layer above"
        assert (mine, theirs) not in SIBLINGS_APART, f"{module} imports {target}: {mine} and {theirs} stay apart"


def test_no_import_cycles():
    graph = {m: {t for t in imports(p) if t in ALL} for m, p in ALL.items()}
    state: dict = {}

    def visit(m, stack):
        state[m] = "open"
        for t in graph[m]:
            if state.get(t) == "open":
                raise AssertionError(" -> ".join(stack + [m, t]))
            if t not in state:
                visit(t, stack + [m])
        state[m] = "done"

    for m in graph:
        if m not in state:
            visit(m, [])


def test_no_test_machinery_in_the_package():
    for module, path in ALL.items():
        text = path.read_text()
        assert "unittest" not in text, module
        assert "POLYSHADE_EXTRA_DEFINES" not in text, module
        assert not re.search(r"\._cache\b", text), module  # a library's private cache


def test_the_renderer_probes_no_backend():
    text = (HOST / "render" / "renderer.py").read_text()
    assert "getattr(" not in text and "isinstance(gs" not in text


def test_modes_are_listed_once():
    """Outside polyshade.shading.modes no module writes out the tuple of modes."""
    for module, path in ALL.items():
        if module == "polyshade.shading.modes":
            continue
        assert '("flat", "gouraud", "phong")' not in path.read_text(), module


def test_both_backends_are_backends(renderer):
    from polyshade.render.backend import Backend
    from polyshade.scene.format import Image, Light, Object, Scene

    scene = Scene(image=Image(width=8, height=8), lights=[Light(type="directional")],
                  objects=[Object(primitive="icosphere", params={"subdivisions": 0})])
    for backend in ("compute", "graphics"):
        gs = renderer.upload(scene, backend=backend)
        assert isinstance(gs, Backend), backend
        # what measurement reads, through the protocol: 20 faces of 16 bytes among the buffers
        assert gs.buffer_sizes["faces"] >= 16 * 20 and gs.allocated_bytes >= gs.uploaded_bytes > 0
        assert gs.pass_names and all(isinstance(n, str) for n in gs.pass_names)
    # the compute passes a sphere in the view needs: no clip pass (render.plan.clip_pass_needed);
    # "draw" is the facet pass's variant over the triangles it found to draw; "count_large" and
    # "raster_atomic" are raster_large's variants (a recording holds count_large and raster_large, or raster_atomic),
    # each made when a recording first holds it: at 8 x 8 no piece can span COUNT_MIN_BLOCKS (64) blocks of 8 x 8,
    # so the scene never records the count pass; at 64 x 64 (64 blocks) its first recording does (and there the
    # 20 triangles have pixels enough for the payload pass, render.plan.payload_for); flat at 8 x 8, which
    # has no shade tiles (render.plan.shade_tiles_pay: flat lists them from 1024 x 1024)
    assert renderer.upload(scene, mode="flat").pass_names == ["vertex", "facet", "draw", "setup", "raster_atomic",
                                                              "shade"]
    wide = Scene(image=Image(width=64, height=64), lights=[Light(type="directional")],
                 objects=[Object(primitive="icosphere", params={"subdivisions": 0})])
    # lit Phong and Gouraud in one chunk, where the device lists shade tiles (Mesa 22's lavapipe): the
    # list and its setup, the shade pass over the listed tiles and the background pass beside the plain
    # shade pass (glsl/shade/occupancy.comp)
    for mode in ("phong", "gouraud"):
        gs = renderer.upload(wide, mode=mode)
        tiles = ["occupancy_list", "occupancy_setup"] if gs.shade_tiles else []
        assert gs.pass_names == ["vertex", "facet", "draw", "setup", "count_large", "raster_large", "payload",
                                 *tiles, "shade", *(["shade_listed", "background"] if gs.shade_tiles else [])]
    assert renderer.upload(wide, mode="flat").pass_names == ["vertex", "facet", "draw", "setup", "count_large",
                                                             "raster_large", "shade"]

"""The shading modes as one table, and the other render-setting vocabularies.

A mode says where the lighting model runs and what the shade pass
interpolates; the passes, the plan, both backends, the scanline path and the
float64 reference read it from here. Each pass's shader branches on the
``LIGHT_AT_*`` defines a mode sets, never on its name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

# Where a lighting model can run; each mode picks one.
STAGES = ("facet", "vertex", "pixel")


@dataclass(frozen=True)
class ShadingMode:
    name: str
    label: str  # for people: tables, plot legends
    light_at: str  # "facet": once per triangle, at its centroid with the face normal;
    #                "vertex": once per vertex, clamped, colours interpolated;
    #                "pixel": normals and positions interpolated, lit per pixel
    shader: str  # the shade pass (relative to glsl/)
    interpolates: str  # what the shade pass interpolates across a triangle, in words
    binds: dict  # pass -> buffers it binds for this mode, beyond what it binds in every mode
    #             (the vertex, facet and shade passes; the scanline path's spans take the shade pass's)
    cost: int  # rank in the order of cost: the cheapest of the modes a plan proves equal wins
    # the per-triangle shade payload (glsl/passes/payload.comp), where the mode has one:
    # "rows": the buffers it writes (three rows a triangle each), "reads": what the payload pass
    # binds, "replaces": the shade pass's binds it makes unneeded (the corners' gathers)
    payload: dict = field(default_factory=dict)

    @property
    def weights(self) -> bool:
        """Whether the shade pass needs interpolation weights (only a per-facet colour needs none)."""
        return self.light_at != "facet"

    @property
    def defines(self) -> dict:
        """``LIGHT_AT_FACET``, ``LIGHT_AT_VERTEX``, ``LIGHT_AT_PIXEL``: where the passes light."""
        return {f"LIGHT_AT_{s.upper()}": int(self.light_at == s) for s in STAGES}


MODES = {
    m.name: m
    for m in (
        ShadingMode("flat", "flat", "facet", "shade/flat.comp", "nothing (the facet's colour)", {
            "facet": ("shade_positions", "materials", "lights", "facet_colors"),
            "shade": ("facet_colors",),
        }, 0),
        ShadingMode("gouraud", "Gouraud", "vertex", "shade/gouraud.comp", "the clamped vertex colours", {
            "vertex": ("normals", "colors", "materials", "lights"),
            "facet": ("tri_shade",),
            "shade": ("tri_shade", "faces", "colors"),
        }, 1, {"rows": ("tri_colors",), "reads": ("frame", "faces", "tri_flags", "colors"),
               "replaces": ("faces", "colors")}),
        ShadingMode("phong", "Phong", "pixel", "shade/phong.comp", "normal and position, renormalize the normal", {
            "facet": ("tri_shade",),
            "shade": ("tri_shade", "faces", "shade_positions", "normals", "materials", "lights"),
        }, 2, {"rows": ("tri_points", "tri_normals"),
               "reads": ("frame", "faces", "tri_flags", "shade_positions", "normals"),
               "replaces": ("faces", "shade_positions", "normals")}),
    )
}
# pixels per triangle from which a mode's shade payload is the default (polyshade.render.plan
# payload_for; docs/benchmarks.md, "Shade passes"), and the payload's bytes a triangle at most
# (fp64 Phong: two buffers of three dvec4 rows), which the memory estimate counts
PAYLOAD_MIN_PIXELS = 32
PAYLOAD_MAX_BYTES = 2 * 3 * 32
# interpolants = "planes": Phong in perspective interpolation, nine dvec4 rows a triangle at most (fp64)
PLANES_MAX_BYTES = 3 * 3 * 32
MODE_NAMES = tuple(sorted(MODES, key=lambda m: MODES[m].cost))  # cheapest first
LABELS = {m: MODES[m].label for m in MODE_NAMES}
AUTO = "auto"  # render.mode = "auto": the cheapest mode, precision and tessellation within a tolerance

PRECISION_BITS = {"fp16": 16, "fp32": 32, "fp64": 64}
PRECISIONS = tuple(PRECISION_BITS)
# render.arithmetic: "exact" (the default) or "fast", the lighting's costly operations (pow, the
# normalizations' divisions) swapped for cheaper ones of bounded error (docs/lighting-models.md)
ARITHMETICS = ("exact", "fast")
# the shader define a setting compiles in; "exact" adds none, so its variant is the code as it was
ARITHMETIC_DEFINES = {"exact": {}, "fast": {"FAST_ARITHMETIC": 1}}


def arithmetic_defines(arithmetic: str) -> dict:
    """The shader defines of a render.arithmetic setting; a bad one is an InputError (one line, exit 2)."""
    if arithmetic not in ARITHMETIC_DEFINES:
        from polyshade.errors import InputError

        raise InputError(f"arithmetic {arithmetic!r}: one of {', '.join(ARITHMETICS)}")
    return ARITHMETIC_DEFINES[arithmetic]
INTERPOLATIONS = ("perspective", "screen")
# how the shade pass evaluates the interpolated values: "weights" (barycentric weights from the
# facet pass's rows, then the corners' sum: the default) or "planes" (plane equations of the
# interpolants set up once a triangle by the payload pass; rounds differently: docs/rasterization.md)
INTERPOLANTS = ("weights", "planes")
RASTERS = ("barycentric", "scanline")
# how visibility is found: "atomic" (a 64-bit atomicMin per covered pixel, small triangles in the facet
# pass) or "tiled" (triangles binned to 8 x 8 tiles, one workgroup a tile, the nearest kept in registers)
RASTERIZERS = ("atomic", "tiled")
BACKENDS = ("compute", "graphics")


def mode(name: str) -> ShadingMode:
    """The mode called ``name``; a KeyError names the ones there are."""
    try:
        return MODES[name]
    except KeyError:
        raise KeyError(f"unknown shading mode {name!r} (one of {', '.join(MODES)})") from None

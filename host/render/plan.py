"""What a scene requires: the scene plan.

``make_plan(prepared)`` derives, from a prepared scene and its mode, what
each term of the lighting model depends on and where it is evaluated:

- which terms exist at all (ambient; diffuse; specular, absent when every
  ks or Cs is zero), the light kinds and counts;
- what varies across a facet: N (smooth vertex normals), L (point lights),
  V (a perspective camera, which matters only to the specular term), the
  attenuation (point lights);
- from that, which modes give the same image (exactness) and why;
- per stage, what is computed per vertex, per facet and per pixel;
- which buffers the GPU needs and their byte sizes, and which shader
  variant (defines and specialization constants) runs.

The renderer builds exactly the buffers and the variant the plan names, so
`polyshade plan` reports what a render really uploads and runs.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from polyshade.errors import InputError
from polyshade.gpu import layouts as L
from polyshade.render import tiles
from polyshade.render.chunks import split
from polyshade.scene.prepared import Prepared
from polyshade.shading.modes import INTERPOLANTS, MODES, PAYLOAD_MIN_PIXELS, PRECISION_BITS, arithmetic_defines
FAN_CAPACITY = 64  # fan-table entries to start with; the renderer grows it on overflow


def piece_capacity(n_faces: int) -> int:
    """Large-triangle pieces to make room for at first; the renderer grows it on overflow."""
    return max(256, min(n_faces, 4096))


GUARD_PX = 2097152.0  # glsl/include/geometry.glsl: the guard band's half-width, pixels


def _clip_odd(p: Prepared, margin: float, guard: float) -> np.ndarray:
    """(F,) bool: faces with a vertex closer than ``margin`` (relative) to near/far, or beyond them,
    or past ``guard`` pixels from the image centre (margin 0: strictly outside, as the GPU's test)."""
    with np.errstate(all="ignore"):
        c = np.c_[p.positions, np.ones(len(p.positions))] @ (p.projection @ p.view).T
        x, y, z, w = c.T
        m = margin * (np.abs(z) + np.abs(w))
        xs = (x / w * 0.5) * p.width
        ys = (y / w * 0.5) * p.height
        odd = (z + w < m) | (w - z < m) | ~(np.abs(xs) <= guard) | ~(np.abs(ys) <= guard)
    return odd[p.faces].any(axis=1)


def clip_candidates(p: Prepared) -> int:
    """Triangles that may need the clip pass: a vertex outside near/far or the guard band."""
    return int(_clip_odd(p, 0.0, GUARD_PX).sum()) if len(p.faces) else 0


def clip_pass_needed(p: Prepared) -> bool:
    """Whether any triangle can reach the clip pass: a vertex near or past near/far or the guard band.

    Conservative: the GPU decides from eye-relative float64 coordinates, a
    rounding away from these, so a vertex within a millionth of a plane (or
    past half the guard band) counts. A scene with none skips the clip pass,
    and with it a shader whose compilation costs lavapipe about 2 s cold.
    """
    return bool(_clip_odd(p, 1e-6, 0.5 * GUARD_PX).any()) if len(p.faces) else False


# vertex normals this close to the face normal (1 - dot) count as faceted
FACETED_TOLERANCE = 1e-12


@dataclass
class Plan:
    mode: str
    lighting: str  # the lighting model's name
    precision: str
    interpolation: str
    terms: dict  # {"ambient": bool, "diffuse": bool, "specular": bool}
    lights: dict  # {"directional": n, "point": n}
    constant_view: bool  # orthographic: V is one vector for the whole image
    constant_light: bool  # every light directional: L is one vector per light
    faceted: bool  # every face's vertex normals equal its face normal
    uniform_material: bool
    objects_outside_view: list  # indices of objects no part of which is in the view volume
    varies: list  # what varies across a facet, in words
    exact: list  # [{"modes": [...], "why": "..."}]
    stages: dict  # stage -> {"per_vertex": [...], "per_facet": [...], "per_pixel": [...]}
    buffers: dict  # name -> bytes
    defines: dict
    spec: dict
    counts: dict = field(default_factory=dict)  # vertices, faces, pixels
    chunks: list = field(default_factory=list)  # [{"first_face", "faces", "vertices", "buffers"}], one if unsplit
    shade_run: int = 1  # consecutive pixels of a row a shade lane colours (shade_run_for)
    clip_pass: bool = True  # some triangle may cross near/far or the guard band (clip_pass_needed)
    payload: bool = False  # per-triangle shade payload set up once a frame (payload_for)
    arithmetic: str = "exact"  # "fast": the lighting's cheaper operations (docs/lighting-models.md)
    planes: bool = False  # interpolants = "planes": the payload holds plane equations (plane_buffers)

    @property
    def upload_bytes(self) -> int:
        """Bytes of the buffers filled from the host (scene data), not the work buffers."""
        return int(sum(self.buffers[k] for k in UPLOADED if k in self.buffers))

    def equal_modes(self, mode: str) -> list:
        """Modes proven to give this scene the same image as ``mode`` (including itself)."""
        for e in self.exact:
            if mode in e["modes"]:
                return list(e["modes"])
        return [mode]

    def to_json(self) -> dict:
        d = asdict(self)
        d["upload_bytes"] = self.upload_bytes
        return d


UPLOADED = ("frame", "faces", "positions", "shade_positions", "normals", "materials", "lights")


def _lighting_terms(p: Prepared) -> dict:
    """Each term of the scene's lighting model: present (True) where some object's gates are all non-zero.

    A term lit by the lights also needs a light of non-zero intensity; one
    that is not (the ambient term) needs a non-zero ambient light.
    """
    has_dir = len(p.dir_to_light) and np.any(p.dir_intensity > 0)
    has_point = len(p.point_position) and np.any(p.point_intensity > 0)
    lit = bool(has_dir or has_point)
    terms = {}
    for t in p.lighting.terms:
        source = lit if t.per_light else bool(np.any(p.ambient > 0))
        gate = np.ones((p.n_objects, 3))
        for g in t.gates:
            v = np.asarray(getattr(p, g), np.float64)
            gate = gate * (v[:, None] if v.ndim == 1 else v)
        terms[t.name] = bool(source and p.n_objects and np.any(gate > 0))
    return terms


def _faceted(p: Prepared) -> bool:
    if not len(p.faces):
        return True
    tri = p.positions[p.faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    vn = p.normals[p.faces]  # (F, 3, 3)
    dots = np.einsum("fkc,fc->fk", vn, n)
    return bool(np.all(dots >= 1.0 - FACETED_TOLERANCE))


def _outside_view(p: Prepared) -> list:
    if not len(p.positions):
        return []
    h = np.c_[p.positions, np.ones(len(p.positions))]
    clip = h @ (p.projection @ p.view).T
    x, y, z, w = clip.T
    outside = np.stack([x < -w, x > w, y < -w, y > w, z < -w, z > w], axis=1)  # (V, 6)
    result = []
    for obj in range(p.n_objects):
        sel = p.vertex_object == obj
        if sel.any() and outside[sel].all(axis=0).any():
            result.append(obj)
    return result


def shade_run_for(pixels: int, faces: int) -> int:
    """Pixels a shade lane colours in a row, from the pixels there are per triangle.

    A lane reads a triangle's data once per run of pixels showing it
    (glsl/shade/run.glsl): long runs pay off where triangles are large, and
    cost divergence where they are a few pixels across. Measured at 1024²
    (docs/benchmarks.md): two full-screen triangles, Gouraud shade 15.8 ms
    with one pixel a lane, 10.5 with four, 9.0 with eight; Phong 41.8, 32.6,
    28.5. Where triangles are a few pixels (1 to 13 px each), two pixels a
    lane beat one (half the lanes to start, and the loads texel gathers
    since), and four gained nothing more ("Shade runs of two pixels").
    """
    per_triangle = pixels / max(faces, 1)
    return 2 if per_triangle < 32 else (4 if per_triangle < 1024 else 8)


# the longest run flat and Gouraud shade on lavapipe (polyshade.render.compute: Mesa 25's, and Mesa
# 22's where it stores two pixels at once), whose cheap per-triangle reads cost the short runs' one
# loop less than the long runs' nested loops save (docs/benchmarks.md "Two pixels a store")
SHORT_RUN = 4


def short_run_for(mode: str, run: int) -> int | None:
    """The run a lavapipe device shades in place of the plan's ``run``, or None where the plan's stands."""
    return SHORT_RUN if mode in ("flat", "gouraud") and run > SHORT_RUN else None


# below this many pixels, flat shading (and Phong without a lit term) costs a background pixel about
# what storing the background does, and the shade tiles' list does not pay (shade_tiles_pay)
SHADE_TILES_MIN_PIXELS = 1 << 20


def shade_tiles_pay(p: Prepared, lit: bool) -> bool:
    """Whether the shade tiles' list pays for the scene, where the device runs a SIMD group's
    branches under a lane mask (glsl/shade/occupancy.comp): the rasterizers flag the tiles where
    they draw (the atomic rasterizer on the barycentric path), and the list costs two small passes.
    Measured on Mesa 22's lavapipe (docs/benchmarks.md "Shade tiles"), frame GPU ms without / with
    on Spot and the Utah teapot: lit Phong 1.23-1.28x at 256², 1.68-1.75x at 1024²; Gouraud
    0.97-1.04x at 256², 1.18-1.22x at 512² and 1024²; flat 0.89-0.95x at 256², 0.95-1.01x at 512²,
    1.01-1.21x at 1024², 1.22-1.27x at 4096². So lit Phong and Gouraud (the light at the vertices:
    a pixel interpolates their colours) always, the others from SHADE_TILES_MIN_PIXELS."""
    if p.rasterizer == "tiled" or p.raster != "barycentric":
        return False
    mode = MODES[p.mode]
    costly = mode.light_at == "vertex" or (mode.light_at == "pixel" and lit)
    return costly or p.width * p.height >= SHADE_TILES_MIN_PIXELS


MAX_PAYLOAD_OBJECTS = 1 << 24  # the payload holds the object index as a float32 number


def payload_available(p: Prepared, lit: bool) -> bool:
    """Whether the scene's shade pass has a payload to read: Gouraud, or Phong with a lit term,
    drawn by the shade pass (not the scanline path), with fewer than 2^24 objects."""
    mode = MODES[p.mode]
    return bool(mode.payload) and (lit or mode.light_at != "pixel") and p.raster == "barycentric" \
        and p.n_objects < MAX_PAYLOAD_OBJECTS


def payload_for(p: Prepared, lit: bool) -> bool:
    """Whether the shade pass reads a per-triangle payload set up once a frame (the default).

    The payload pass (glsl/passes/payload.comp) stores, for every triangle
    the facet pass drew, what the shade pass would gather from its corners
    (faces, then three vertices' colours or positions and normals): the
    shade pass then loads a triangle with a few fetches indexed by it. The
    images are the same bits either way; the rule is the measured one of
    docs/benchmarks.md ("Shade passes"): the payload pays where triangles
    have pixels enough to share its setup.
    """
    if not payload_available(p, lit):
        return False
    return p.width * p.height / max(len(p.faces), 1) >= PAYLOAD_MIN_PIXELS


def plane_buffers(mode_name: str, screen: bool) -> tuple:
    """The payload buffers of interpolants = "planes" (glsl/shade/planes.glsl): the triangles'
    (three rows a triangle each) and, in screen interpolation, the fan pieces' (three rows a slot)."""
    vectors = 1 if MODES[mode_name].light_at == "vertex" else 2
    rows = 3 * vectors if screen else 4 * vectors + 1
    tri = tuple(f"tri_planes{i}" for i in range(-(-rows // 3)))
    fan = tuple(f"fan_planes{i}" for i in range(vectors)) if screen else ()
    return tri, fan


def chunk_buffers(p: Prepared, lit: bool, screen: bool, band_rows: int = 1, limit: int = 128 << 20,
                  payload: bool = False, planes: bool = False) -> dict:
    """Bytes of the buffers one chunk of faces owns (``p``: the chunk; the whole scene when unsplit)."""
    nv, nf = len(p.positions), len(p.faces)
    real = 8 if p.precision == "fp64" else 4
    mode = MODES[p.mode]
    two_sided = bool(p.two_sided.any()) if p.n_objects else False
    buffers = {
        "frame": 256,
        "faces": 16 * max(nf, 1),
        "positions": 32 * max(nv, 1),
        "clip": 32 * max(nv, 1),
        "snapped_vertices": 8 * max(nv, 1),  # snapped screen position and outcode, for the culling
    }
    if lit and real == 4 and mode.light_at != "vertex":
        # the face normal (flat, phong fallback), V and L; Gouraud's vertex pass rounds the float64
        # positions it reads anyway (glsl/passes/vertex.comp)
        buffers["shade_positions"] = 16 * max(nv, 1)
    if mode.light_at != "facet" and lit:  # vertex normals: lit at the vertices or the pixels
        buffers["normals"] = 4 * real * max(nv, 1)
    if mode.light_at == "vertex":
        buffers["colors"] = 4 * real * max(nv, 1) * (2 if two_sided else 1)
    if mode.weights:
        buffers["tri_shade"] = 12 * real * max(nf, 1)
    if planes:  # three rows a triangle (a fan slot) in each buffer of the planes
        tri, fan = plane_buffers(mode.name, screen)
        for name in tri:
            buffers[name] = 12 * real * max(nf, 1)
        for name in fan:
            buffers[name] = 12 * real * FAN_CAPACITY
    elif payload:  # three rows a triangle in each of the mode's payload buffers
        for name in mode.payload["rows"]:
            buffers[name] = 12 * real * max(nf, 1)
    buffers["tri_flags"] = 4 * max(nf, 1)
    if mode.light_at == "facet":
        buffers["facet_colors"] = 4 * real * max(nf, 1)
    buffers["counters"] = L.COUNTERS.itemsize  # the Counters struct of glsl/include/layouts.glsl
    buffers["clip_list"] = 4 * (clip_candidates(p) + 16)
    buffers["draw_list"] = 4 * max(nf, 1)  # the triangles that draw, for the facet pass's draw variant
    buffers["pieces"] = L.PIECE.itemsize * piece_capacity(nf)
    if screen:
        buffers["fan_shade"] = 12 * real * FAN_CAPACITY
    if p.rasterizer == "tiled":
        buffers.update(tiles.buffer_sizes(nf, p.width, band_rows, limit))
    return buffers


def grey_point_lights(p: Prepared) -> bool:
    """Whether the scene has point lights and each one's intensity has r = g = b."""
    i = np.asarray(p.point_intensity, np.float64).reshape(-1, 3)
    return bool(len(i)) and bool(np.all(i == i[:, :1]))


def make_plan(p: Prepared, band_rows: int | None = None, specialize: bool = True,
              color_image: bool = False, limit: int = 128 << 20, max_chunk_faces: int | None = None,
              rgba8: bool = False, quantize_table: bool | None = None, parts: list | None = None,
              payload: bool | None = None, shade_tiles: bool = False) -> Plan:
    """The plan for ``p`` in its own mode.

    ``band_rows``: rows per band (default: as many as keep the visibility
    buffer within ``limit``, the device's maxStorageBufferRange: 128 MiB on
    lavapipe). A scene whose per-face or per-vertex buffers would pass the
    limit is split into chunks of faces (``polyshade.render.chunks``;
    ``max_chunk_faces`` caps a chunk below that); ``buffers`` then sums
    every chunk's buffers and ``chunks`` lists each one's. ``rgba8``: the
    shade pass writes the packed 8-bit image (4 bytes a pixel read back;
    sRGB output, or a device without float64, also needs a 1 KiB table of
    quantization thresholds: ``quantize_table``, by default for sRGB).
    ``specialize=False``: the general variant, which assumes nothing about
    the scene (every term, every buffer, light counts and camera type read
    per frame): the baseline that specialization is measured against.
    ``payload``: the per-triangle shade payload on or off where the scene's
    mode has one (default: ``payload_for``). ``shade_tiles``: room for the
    list of the shade tiles that show a triangle (glsl/shade/occupancy.comp)
    where the faces are one chunk and the list pays for the scene
    (``shade_tiles_pay``); the compute backend asks for it on the devices
    where it pays.
    """
    mode = MODES[p.mode]
    real_bytes = 8 if p.precision == "fp64" else 4
    terms = _lighting_terms(p)
    n_dir, n_point = len(p.dir_to_light), len(p.point_position)
    lit = any(terms[t.name] for t in p.lighting.light_terms)
    view_terms = [t.name for t in p.lighting.terms if t.view]
    constant_view = bool(p.orthographic)
    constant_light = n_point == 0
    faceted = _faceted(p)
    uniform = p.n_objects <= 1 or all(
        np.array_equal(a, a[:1].repeat(len(a), axis=0))
        for a in (p.color, p.specular_color, p.ka[:, None], p.kd[:, None], p.ks[:, None], p.shininess[:, None])
    )

    varies = []
    if lit and not faceted:
        varies.append("N: vertex normals differ within a facet (smooth normals)")
    if lit and n_point:
        varies.append("L: point lights are seen from a different direction at every point")
        varies.append("attenuation: point-light distance changes across a facet")
    if any(terms[t] for t in view_terms) and not constant_view:
        varies.append("V: a perspective camera sees every point from a different direction")

    exact = []
    if not varies:
        if not lit:
            why = "no term lit by a light reaches the image: every pixel is the ambient term of its object"
        else:
            reasons = ["faceted normals (N constant per facet)"]
            reasons.append("directional lights only (L constant)")
            reasons.append("orthographic camera (V constant)" if constant_view
                           else f"no {' or '.join(view_terms) or 'view-dependent'} term (V unused)")
            why = "lighting is constant across every facet: " + ", ".join(reasons)
        exact.append({"modes": sorted(MODES, key=lambda m: MODES[m].cost), "why": why})

    # --- per-stage work -------------------------------------------------------
    per = {"vertex": [], "facet": [], "raster": [], "shade": []}
    per["vertex"].append(("per_vertex", "clip-space position (float64)"))
    per["facet"].append(("per_facet", "facing, near/far clip, snap, bounding box"))
    per["raster"].append(("per_pixel", "coverage and depth (facet pass for small triangles, tiles for large)"))
    lighting = (f"{p.lighting.name} lighting (" + ", ".join(t for t, on in terms.items() if on) + ")"
                if any(terms.values()) else "no light")
    if mode.light_at == "facet":
        per["facet"].append(("per_facet", f"{lighting} at the centroid with the face normal"))
        per["shade"].append(("per_pixel", "copy the facet colour"))
    elif mode.light_at == "vertex":
        sides = " (front and back)" if p.two_sided.any() else ""
        per["vertex"].append(("per_vertex", f"{lighting}{sides}, clamped"))
        per["facet"].append(("per_facet", "interpolation weights"))
        per["shade"].append(("per_pixel", f"interpolate {mode.interpolates}"))
    else:
        per["facet"].append(("per_facet", "interpolation weights"))
        what = f"interpolate {mode.interpolates}, " if lit else ""
        per["shade"].append(("per_pixel", f"{what}{lighting}"))
    stages = {s: {k: [w for kk, w in items if kk == k] for k in ("per_vertex", "per_facet", "per_pixel")}
              for s, items in per.items()}

    # --- buffers ----------------------------------------------------------------
    nv, nf = len(p.positions), len(p.faces)
    W, H = p.width, p.height
    if band_rows is None:
        band_rows = max(1, min(H, limit // (16 * W)))
    two_sided = bool(p.two_sided.any()) if p.n_objects else False
    screen = p.interpolation == "screen" and mode.weights
    if not specialize:
        lit = True
    if parts is None:
        parts = split(p, limit, max_chunk_faces)
    payload = payload_for(p, lit) if payload is None else bool(payload) and payload_available(p, lit)
    if p.interpolants not in INTERPOLANTS:
        raise InputError(f"interpolants {p.interpolants!r}: one of {', '.join(INTERPOLANTS)}")
    # interpolants = "planes": the payload pass sets up plane equations (where there is a payload)
    planes = p.interpolants == "planes" and payload_available(p, lit)
    payload = payload or planes
    chunks, buffers = [], {}
    for first, sub in parts:
        sizes = chunk_buffers(sub, lit, screen, band_rows, limit, payload, planes)
        chunks.append({"first_face": first, "faces": len(sub.faces), "vertices": len(sub.positions),
                       "buffers": sizes})
        for k, v in sizes.items():
            buffers[k] = buffers.get(k, 0) + v
    buffers["materials"] = 12 * real_bytes * max(p.n_objects, 1)
    if lit:
        buffers["lights"] = 12 * real_bytes * max(n_dir + n_point, 1)
    buffers["visibility"] = 8 * W * band_rows
    if p.rasterizer != "tiled":  # large pieces that may cover each 8x8 block (glsl/passes/raster_large.comp)
        buffers["block_counts"] = 4 * (-(-W // 8)) * (-(-band_rows // 8))
    if color_image:
        buffers["color_image"] = 16 * W * band_rows
    if rgba8 and (bool(p.srgb) if quantize_table is None else quantize_table):
        buffers["quantize"] = 4 * 256
    buffers["readback"] = (4 if rgba8 else 16) * W * band_rows
    if shade_tiles and len(chunks) == 1 and not color_image and shade_tiles_pay(p, lit):
        # the shade tiles of a band that show a triangle and those that do not (glsl/shade/occupancy.comp):
        # one a shade workgroup's pixels, at most one an 8 x 8 block (a run of one pixel a lane)
        buffers["shade_tiles"] = L.SHADE_TILES_HEADER + 8 * (-(-W // 8)) * (-(-band_rows // 8))  # list, flags

    defines = {
        "PRECISION": PRECISION_BITS[p.precision],
        **mode.defines,
        "TWO_SIDED": int(two_sided),
        "SCREEN_INTERPOLATION": int(screen),
        "NEED_WEIGHTS": int(mode.weights),
        "LIT": int(lit),
        "SPECIALIZED": int(specialize),
        **{t.define: int(terms[t.name] or not specialize) for t in p.lighting.light_terms},
        "ORTHOGRAPHIC": (1 if constant_view else 0) if specialize else -1,
        "UNIFORM_MATERIAL": int(bool(uniform) and specialize),
        **arithmetic_defines(p.arithmetic),  # none for "exact": its shaders are compiled as before
        "PLANES": int(planes),
        # every point light grey (r = g = b): its attenuated intensity is one division, not three
        # (glsl/include/lighting.glsl attenuated; the same bits)
        "GREY_POINT_LIGHTS": int(specialize and grey_point_lights(p)),
    }
    spec = {"N_DIR": n_dir, "N_POINT": n_point} if specialize else {}
    return Plan(
        mode=mode.name, lighting=p.lighting.name, precision=p.precision, interpolation=p.interpolation, terms=terms,
        lights={"directional": n_dir, "point": n_point}, constant_view=constant_view,
        constant_light=constant_light, faceted=faceted, uniform_material=bool(uniform),
        objects_outside_view=_outside_view(p), varies=varies, exact=exact, stages=stages,
        buffers=buffers, defines=defines, spec=spec,
        counts={"vertices": nv, "faces": nf, "pixels": W * H, "bands": -(-H // band_rows), "chunks": len(chunks)},
        chunks=chunks, shade_run=shade_run_for(W * H, nf), clip_pass=clip_pass_needed(p), payload=payload,
        arithmetic=p.arithmetic,
        planes=planes,
    )


def describe(plan: Plan, names: list | None = None) -> str:
    """The plan for people, as plain text."""
    out = [f"mode {plan.mode}, lighting {plan.lighting}, precision {plan.precision}, "
           f"interpolation {plan.interpolation}" + (f", arithmetic {plan.arithmetic}" if plan.arithmetic != "exact" else "")]
    c = plan.counts
    out.append(f"{c['vertices']} vertices, {c['faces']} faces, {c['pixels']} pixels in {c['bands']} band(s)")
    short = short_run_for(plan.mode, plan.shade_run)  # the compute backend's choice by device
    out.append(f"shade pass: {plan.shade_run} pixel(s) a lane"
               + (f" ({short} on lavapipe: Mesa 25's, and Mesa 22's where it stores two pixels at once: one "
                  "chunk, an even width)" if short else "") + "; clip pass: "
               + ("yes (a triangle may cross near, far or the guard band)" if plan.clip_pass else "not needed"))
    if plan.planes:
        out.append("shade payload: plane equations (interpolants planes: the payload pass sets up each drawn "
                   "triangle's planes once a frame)")
    elif plan.payload:
        out.append("shade payload: yes (the payload pass stores each drawn triangle's corner values once a frame)")
    if len(plan.chunks) > 1:
        out.append(f"{len(plan.chunks)} chunks of faces (each buffer within the storage-buffer limit):")
        for ch in plan.chunks:
            out.append(f"  faces {ch['first_face']:,d}..{ch['first_face'] + ch['faces'] - 1:,d}: "
                       f"{ch['vertices']:,d} vertices, {sum(ch['buffers'].values()):,d} bytes")
    out.append("terms: " + ", ".join(f"{t} {'yes' if on else 'no'}" for t, on in plan.terms.items()))
    out.append(f"lights: {plan.lights['directional']} directional, {plan.lights['point']} point")
    out.append(f"V constant: {'yes (orthographic)' if plan.constant_view else 'no (perspective)'}; "
               f"L constant: {'yes' if plan.constant_light else 'no (point lights)'}; "
               f"normals faceted: {'yes' if plan.faceted else 'no'}; "
               f"material uniform: {'yes' if plan.uniform_material else 'no'}")
    if plan.objects_outside_view:
        label = [names[i] if names and i < len(names) else f"object[{i}]" for i in plan.objects_outside_view]
        out.append("outside the view: " + ", ".join(label))
    out.append("stages:")
    for stage, work in plan.stages.items():
        for where, items in work.items():
            for item in items:
                out.append(f"  {stage:<8} {where.replace('_', ' '):<10} {item}")
    out.append("buffers:")
    for name, size in plan.buffers.items():
        out.append(f"  {name:<16} {size:>12,d} bytes")
    out.append(f"  uploaded from the host: {plan.upload_bytes:,d} bytes")
    out.append("variant: " + " ".join(f"{k}={v}" for k, v in plan.defines.items()) + "  "
               + " ".join(f"{k}={v}" for k, v in plan.spec.items()))
    if plan.exact:
        for e in plan.exact:
            out.append(f"exact: {' = '.join(e['modes'])}, because {e['why']}")
    else:
        out.append("exact: no cheaper mode gives the same image; across a facet these vary:")
    for v in plan.varies:
        out.append(f"  varies: {v}")
    return "\n".join(out)

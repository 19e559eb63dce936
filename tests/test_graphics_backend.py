"""The graphics backend (lavapipe's vertex + fragment pipeline) against the compute backend.

Two independent implementations of docs/rasterization.md: the compute
pipeline snaps float64 screen positions to 1/256 px and tests edges exactly;
the graphics pipeline hands float32 clip positions to lavapipe, which maps
them to the window in float32 and snaps to its own 8 sub-pixel bits with the
same top-left rule. The window positions differ by up to ~1e-4 px (float32
rounding of coordinates up to 4096), so once in a while a vertex snaps to the
neighbouring 1/256 px step, and a pixel centre lying within that sliver of a
shared edge changes triangle. Measured: 20 of 580k edge pixels (icosphere 6,
1024²), 60 of 836k (icosphere 8, 1024²), 56 of 888k (icosphere 4, 4096²),
0-2 on the scenes here; every mismatch checked lay on an edge between two
neighbouring triangles or on the silhouette. Bound:
``max(2, 2e-4 * edge pixels)``, edge pixels being those whose 3x3
neighbourhood shows more than one triangle id (about 3x the worst rate seen).

Colour: within 1/255 on interior pixels (imagecheck.compare), as for the
reference. One known difference is left out of that check and stated: with
``screen`` interpolation, a triangle crossing the near plane is
interpolated by lavapipe's clipper, which gives vertices made by clipping
noperspective attribute values linear in *screen* space, while
rasterization.md §8 takes them linear in clip space; the two agree for every
triangle the near plane does not cut.

What this cannot see: the fragment shader includes the same lighting GLSL
(glsl/lighting/*.glsl through glsl/include) as the compute shade passes, so a
wrong lighting formula is wrong the same way on both backends and these
agreement tests stay green. Lighting is checked against code that shares
nothing with the shaders: the float64 reference's twin
(polyshade.shading.phong via tests/test_render_vs_reference.py and
tests/test_independent_path.py), the ray-cast truth's own Phong evaluation
(polyshade.science.truth, tests/test_truth.py) and the hand-computed pixels of
tests/test_hand_values.py.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from imagecheck import compare, interior_mask
from palette import BLUE, DULL, GREEN, INTERPOLATIONS, LAMP, MODES, RED, SUN
from polyshade.scene.prepare import prepare
from polyshade.scene.format import Camera, Image, Light, Object, Scene



def coverage_bound(ids: np.ndarray) -> int:
    """Allowed triangle-id mismatches: see the module docstring."""
    edge = int((~interior_mask(ids)).sum())
    return max(2, int(np.ceil(2e-4 * edge)))


def icosphere():
    return Scene(image=Image(width=160, height=120), lights=[SUN, LAMP],
                 objects=[Object(primitive="icosphere", params={"subdivisions": 4}, rotate=(15, 20, 0), material=RED)])


def torus_orthographic():
    return Scene(image=Image(width=128, height=96), ambient=(0.6, 0.6, 0.7),
                 camera=Camera(type="orthographic", eye=(1.0, 2.0, 4.0), height=2.4), lights=[SUN, LAMP],
                 objects=[Object(primitive="torus", params={"major_sections": 32, "minor_sections": 16},
                                 rotate=(60, 0, 20), material=BLUE)])


def plane_from_behind():
    # one square with cull = "none" seen from behind: two-sided lighting
    return Scene(image=Image(width=96, height=72, background=(0.05, 0.05, 0.05)),
                 camera=Camera(eye=(0.7, 0.8, -3.0)),
                 lights=[Light(type="directional", direction=(0.3, -0.4, 1.0)),
                         Light(type="point", position=(-1.0, 1.0, -1.5), attenuation=(1.0, 0.0, 0.2))],
                 objects=[Object(primitive="plane", params={"size": 2.2}, rotate=(-20, 15, 10), cull="none",
                                 material=BLUE)])


def mixed_cull_overlapping():
    # interpenetrating objects, cull back / none / back: three draws, two pipelines, in face order
    return Scene(image=Image(width=160, height=120, background=(0.1, 0.1, 0.15), srgb=True),
                 camera=Camera(eye=(0.3, 0.6, 4.0)), lights=[SUN, LAMP],
                 objects=[
                     Object(primitive="icosphere", params={"subdivisions": 2, "radius": 0.8},
                            translate=(-0.4, 0.0, 0.0), material=RED),
                     Object(primitive="uv_sphere", params={"rings": 10, "segments": 20, "radius": 0.7},
                            translate=(0.4, 0.1, 0.2), cull="none", material=GREEN),
                     Object(primitive="box", params={"extents": (3.0, 2.0, 0.3)}, translate=(0.0, 0.0, -0.6),
                            rotate=(0, 10, 5), material=DULL),
                 ])


def ground_through_near_plane():
    # a floor passing under the eye: its two triangles are clipped at the near plane
    return Scene(image=Image(width=128, height=96, background=(0.3, 0.4, 0.6)),
                 camera=Camera(eye=(0.0, 0.6, 0.0), target=(0.0, 0.3, -2.0), fov_y=80.0, near=0.05),
                 lights=[Light(type="point", position=(0.5, 1.0, -1.5), intensity=(1.5, 1.5, 1.5),
                               attenuation=(1.0, 0.3, 0.3)), SUN],
                 objects=[Object(primitive="plane", params={"size": 12.0}, rotate=(-90, 0, 0), material=DULL),
                          Object(primitive="icosphere", params={"subdivisions": 1, "radius": 0.4},
                                 translate=(0.3, 0.4, -1.8), material=BLUE)])


SCENES = [icosphere, torus_orthographic, plane_from_behind, mixed_cull_overlapping, ground_through_near_plane]


def near_clipped_faces(prep) -> np.ndarray:
    """Global ids of the faces with a vertex in front of the near plane (z + w < 0, OpenGL clip)."""
    h = np.c_[prep.positions, np.ones(len(prep.positions))] @ (prep.projection @ prep.view).T
    outside = h[:, 2] + h[:, 3] < 0
    return np.asarray(prep.face_ids)[outside[prep.faces].any(axis=1)]


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("make", SCENES, ids=lambda f: f.__name__)
def test_graphics_agrees_with_compute(renderer, make, mode, interpolation):
    prep = prepare(make())
    compute = renderer.render(prep, mode=mode, interpolation=interpolation)
    graphics = renderer.render(prep, mode=mode, interpolation=interpolation, backend="graphics")
    assert set(graphics.timings) == {"clear", "draw", "copy"}
    bound = coverage_bound(compute.visibility)
    name = f"graphics_{make.__name__}_{mode}_{interpolation}"
    clipped = near_clipped_faces(prep)
    if interpolation == "screen" and mode != "flat" and len(clipped):
        # lavapipe's screen-space clipping of noperspective attributes (module docstring):
        # coverage as everywhere, colour only where the near plane cut no triangle
        mismatch = compute.visibility != graphics.visibility
        assert int(mismatch.sum()) <= bound
        keep = interior_mask(compute.visibility) & ~mismatch & ~np.isin(compute.visibility, clipped)
        assert keep.sum() > 100
        diff = np.abs(graphics.color - compute.color).max(axis=2)
        assert float(diff[keep].max()) <= 1.0 / 255.0
        return
    stats = compare(graphics, compute, max_coverage_mismatch=bound, name=name)
    assert stats["covered"] > 500


def test_near_plane_scene_really_clips():
    # the exception above is exercised: the floor's triangles cross the near plane
    prep = prepare(ground_through_near_plane())
    assert len(near_clipped_faces(prep)) == 2


def test_comparison_catches_a_wrong_colour(renderer):
    prep = prepare(icosphere())
    compute = renderer.render(prep, mode="phong")
    graphics = renderer.render(prep, mode="phong", backend="graphics")
    j, i = np.argwhere(interior_mask(compute.visibility) & (compute.visibility >= 0))[0]
    graphics.color[j, i] += 3.0 / 255.0
    graphics._image = None
    with pytest.raises(AssertionError, match="colour"):
        compare(graphics, compute, max_coverage_mismatch=coverage_bound(compute.visibility),
                name="graphics_perturbed")


def test_triangle_far_larger_than_the_image(renderer):
    # a plane 200 units wide just in front of the eye: two triangles, each ~1e5 image widths across
    scene = Scene(image=Image(width=96, height=64), camera=Camera(eye=(0.0, 0.0, 0.5), near=0.01), lights=[SUN],
                  objects=[Object(primitive="plane", params={"size": 200.0}, rotate=(0, 0, 7), material=GREEN)])
    prep = prepare(scene)
    for mode in MODES:
        compute = renderer.render(prep, mode=mode)
        graphics = renderer.render(prep, mode=mode, backend="graphics")
        assert (graphics.visibility >= 0).all()
        compare(graphics, compute, max_coverage_mismatch=coverage_bound(compute.visibility), name=f"graphics_huge_{mode}")


def test_empty_scene_is_background(renderer):
    scene = Scene(image=Image(width=40, height=30, background=(0.25, 0.5, 0.75)), lights=[SUN])
    frame = renderer.render(scene, backend="graphics")
    assert (frame.visibility == -1).all()
    assert np.allclose(frame.color, np.array([0.25, 0.5, 0.75], np.float32))


def test_bands_agree_with_one_pass(renderer):
    prep = prepare(mixed_cull_overlapping())
    for mode in MODES:
        whole = renderer.render(prep, mode=mode, backend="graphics")
        color = np.empty_like(whole.color)
        vis = np.empty_like(whole.visibility)
        for y0, band in renderer.render_bands(prep, max_band_rows=37, mode=mode, backend="graphics"):
            color[y0 : y0 + band.height] = band.color
            vis[y0 : y0 + band.height] = band.visibility
        # a band is the same viewport shifted by whole rows: the same window positions
        # up to float32 rounding of the shift
        assert int((vis != whole.visibility).sum()) <= coverage_bound(whole.visibility)
        same = interior_mask(whole.visibility) & (vis == whole.visibility)
        assert np.abs(color - whole.color)[same].max() <= 1.0 / 255.0


def test_rendering_is_deterministic(renderer):
    prep = prepare(icosphere())
    a = renderer.render(prep, mode="gouraud", backend="graphics")
    b = renderer.render(prep, mode="gouraud", backend="graphics")
    assert np.array_equal(a.color, b.color) and np.array_equal(a.visibility, b.visibility)


def test_fp64_shading(renderer):
    if not renderer.ctx.info.float64:
        pytest.skip("no shaderFloat64")
    prep = prepare(torus_orthographic())
    for mode in MODES:
        compute = renderer.render(prep, mode=mode, precision="fp64")
        graphics = renderer.render(prep, mode=mode, precision="fp64", backend="graphics")
        compare(graphics, compute, max_coverage_mismatch=coverage_bound(compute.visibility), name=f"graphics_fp64_{mode}")


SCENE_FILE = """
[image]
width = 64
height = 48
[[light]]
type = "directional"
direction = [-1.0, -1.0, -1.0]
[[object]]
primitive = "icosphere"
subdivisions = 2
[render]
mode = "phong"
"""


def test_backend_option_on_the_command_line(tmp_path):
    from PIL import Image as PILImage

    (tmp_path / "s.toml").write_text(SCENE_FILE)
    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    images = {}
    for backend in ("compute", "graphics"):
        r = subprocess.run([sys.executable, "-m", "polyshade", "render", "s.toml", "-o", f"{backend}.png",
                            "--backend", backend], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
        images[backend] = np.asarray(PILImage.open(tmp_path / f"{backend}.png")).astype(int)
    assert "draw" in r.stdout  # the graphics backend's passes are printed
    differ = np.abs(images["compute"] - images["graphics"]).max(axis=2) > 1
    assert int(differ.sum()) <= 2
    bad = subprocess.run([sys.executable, "-m", "polyshade", "render", "s.toml", "-o", "x.png", "--backend", "opengl"],
                         cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert bad.returncode == 2 and "backend" in bad.stderr


# --- the materials' and lights' rows in uniform buffers (polyshade.render.uniform_rows), as in the
# compute backend: the same bits as storage buffers, and a scene with more rows than a uniform
# buffer holds falls back to storage buffers; both against the float64 reference

# lavapipe's maxUniformBufferRange is 65,536 bytes; the Vulkan minimum is 16,384
UBO_BYTES = 65536


@pytest.fixture(scope="module")
def storage_rows():
    from polyshade import Renderer

    r = Renderer(validation=True, shader_defines={"POLYSHADE_UNIFORM_ROWS": 0})
    yield r
    r.close()


def lit_sphere():
    # a point light beside the sphere and a directional light from behind it
    from polyshade.science import extremes as X

    return X.sphere_scene(48, points=(((2.5, 0.2, -0.5), (0.9, 0.8, 0.7), (1.0, 0.1, 0.05)),),
                          directional=(((0.3, -0.2, 1.0), (0.6, 0.6, 0.6)),))


def expected_kinds(uniform: bool, mode: str) -> dict:
    # faces and positions always, normals unless flat (lit at the facet): storage buffers
    kinds = {1: "storage", 2: "storage", **({} if mode == "flat" else {5: "storage"})}
    rows = "uniform" if uniform else "storage"
    return {**kinds, 7: rows, 8: rows}  # materials, lights


@pytest.mark.parametrize("precision", ["fp16", "fp32", "fp64"])
@pytest.mark.parametrize("mode", MODES)
def test_uniform_rows_same_bits_as_storage_rows(renderer, storage_rows, mode, precision):
    import dataclasses

    from polyshade.science import extremes as X
    from polyshade.science import reference

    info = renderer.ctx.info
    if (precision == "fp64" and not info.float64) or (precision == "fp16" and not info.float16):
        pytest.skip(f"no {precision} shading")
    vk = renderer.ctx.vk
    vk_type = {"uniform": vk.VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, "storage": vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}
    for name, prep in (("sphere", dataclasses.replace(lit_sphere(), mode=mode)),
                       ("mixed", prepare(mixed_cull_overlapping()))):
        # the scenes the renders below draw (each Renderer keeps what it uploaded)
        on = renderer.upload(prep, mode=mode, precision=precision, backend="graphics")
        off = storage_rows.upload(prep, mode=mode, precision=precision, backend="graphics")
        for gs, uniform in ((on, True), (off, False)):
            assert gs.uniform_rows is uniform
            want = expected_kinds(uniform, mode)
            assert gs.bindings == want, (name, uniform)
            assert gs.descriptor_types == {n: vk_type[k] for n, k in want.items()}
            assert ("UNIFORM_ROWS" in gs.defines) is uniform
        # the declared arrays: the whole range, in rows of the precision's vec4
        assert on.defines["UNIFORM_ROWS_MAX"] == min(info.max_uniform_buffer_range, UBO_BYTES) // (
            32 if precision == "fp64" else 16)
        a = renderer.render(prep, mode=mode, precision=precision, backend="graphics")
        b = storage_rows.render(prep, mode=mode, precision=precision, backend="graphics")
        assert np.array_equal(a.visibility, b.visibility), name
        assert np.array_equal(a.color, b.color), name
        if name == "sphere":  # the extremes' scene: against the float64 reference
            ref = reference.render(prep)
            mx, _, nonfinite, mismatches = X.compare(a.color, a.visibility, ref)
            assert nonfinite == 0 and mismatches <= coverage_bound(ref.triangle), (mismatches, name)
            assert mx <= X.BOUNDS[precision], (mx, name)
            assert (ref.triangle >= 0).sum() > 500


@pytest.mark.parametrize("mode", MODES)
def test_too_many_lights_fall_back_to_storage_buffers(renderer, mode):
    # 1,400 point lights: 4,200 rows of 16 bytes = 67,200 bytes, above the 65,536 a uniform buffer
    # may hold on lavapipe (4,096 rows); both row arrays go to storage buffers and the image is still
    # the reference's. Each light is dim (0.6 / 1400 of white), spread on a ring around the sphere.
    import dataclasses

    from polyshade.science import extremes as X
    from polyshade.science import reference

    n = 1400
    prep = dataclasses.replace(X.ring_of_lights_scene(n), mode=mode)
    assert 3 * n * 16 > min(renderer.ctx.info.max_uniform_buffer_range, UBO_BYTES)
    gs = renderer.upload(prep, backend="graphics")
    assert not gs.uniform_rows and "UNIFORM_ROWS" not in gs.defines
    assert gs.bindings == expected_kinds(False, mode)
    vk = renderer.ctx.vk
    assert set(gs.descriptor_types.values()) == {vk.VK_DESCRIPTOR_TYPE_STORAGE_BUFFER}
    f = renderer.render(prep, backend="graphics")
    ref = reference.render(prep)
    mx, _, nonfinite, mismatches = X.compare(f.color, f.visibility, ref)
    assert nonfinite == 0 and mismatches <= coverage_bound(ref.triangle), mismatches
    assert mx <= X.BOUNDS["fp32"], mx
    # and the sum of 1,400 lights is not the ambient term alone
    lit = ref.color[ref.triangle >= 0]
    assert lit.max() > 0.2

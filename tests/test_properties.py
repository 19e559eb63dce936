"""Property-based and metamorphic tests (Hypothesis) of the GPU renderer.

Random triangles, cameras, lights and materials, extreme magnitudes
included, against the float64 reference; and invariances that must hold
whatever the reference says: moving scene and camera together, scaling
light intensity (below saturation), mirroring scene and image, splitting a
planar facet in two, reordering objects that never tie. Example counts are
small: every example is a lavapipe render.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from polyshade.science import extremes as X
from polyshade.science import reference

SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
modes = st.sampled_from(X.MODES)
unit = st.floats(-1.0, 1.0, allow_nan=False)
scales = st.sampled_from([1e-15, 1e-6, 1.0, 1e3, 1e6, 1e12])


def _tri_scene(pts, scale, light, mat, n=16, ortho=False, offset=(0.0, 0.0, 0.0)):
    v = np.asarray(pts, np.float64).reshape(3, 3) * scale + np.asarray(offset) * scale
    eye = (np.asarray([0.0, 0.0, 4.0]) + offset) * scale
    kw = dict(ortho_height=3.0 * scale) if ortho else dict(fov_y=45.0)
    return X.build(v, [(0, 1, 2)], size=(n, n), eye=tuple(eye), target=tuple(np.asarray(offset) * scale),
                   near=0.5 * scale, far=10.0 * scale, two_sided=True, materials=[mat], **kw,
                   directional=((tuple(light), (0.9, 0.8, 0.7)),),
                   points=((tuple(eye + np.array([1.0, 1.0, 0.0]) * scale), (0.5, 0.5, 0.5), (1.0, 0.0, 0.0)),))


materials = st.fixed_dictionaries({
    "ka": st.floats(0, 1), "kd": st.floats(0, 1), "ks": st.floats(0, 1),
    "shininess": st.sampled_from([0.0, 1e-6, 1.0, 8.0, 64.0, 1e3]),
    "color": st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1)),
})
triangles = st.lists(st.tuples(unit, unit, unit), min_size=3, max_size=3)
lights = st.tuples(unit, unit, st.floats(-1.0, -0.1)).filter(lambda d: np.linalg.norm(d) > 0.1)


@SETTINGS
@given(pts=triangles, scale=scales, light=lights, mat=materials, mode=modes, ortho=st.booleans())
def test_random_triangle_matches_reference(renderer, pts, scale, light, mat, mode, ortho):
    prep = dataclasses.replace(_tri_scene(pts, scale, light, mat, ortho=ortho), mode=mode)
    ref = reference.render(prep)
    f = renderer.render(prep, mode=mode, precision="fp32")
    mx, _, nonfinite, mismatches = X.compare(f.color, f.visibility, ref)
    assert nonfinite == 0 and mismatches == 0
    # The Phong term jumps where R.V crosses 0 for shininess near 0 (x^1e-6 is
    # ~1 for x > 0 and 0 at x = 0: docs/stability.md) and where N.L crosses 0
    # (the [N.L > 0] gate), so float32 rounding may land a point on the other
    # side there. Only pixels shaded from a point within 1e-4 of such a jump
    # (by the float64 evaluation below) are let off; every other pixel is held
    # to 10x the fp32 bound, whatever the shininess.
    jump = near_a_jump(prep, mode, ref, 1e-4)
    err = np.abs(np.asarray(f.color, np.float64) - ref.color).max(axis=-1)
    assert err[~jump].max(initial=0.0) <= X.BOUNDS["fp32"] * 10, (err[~jump].max(), int(jump.sum()))


def near_a_jump(prep, mode, ref, eps):
    """(H, W) bool: pixels whose colour comes from a point where some light has |N.L| < eps or |R.V| < eps.

    The points are the mode's: the face centroid with the face normal (flat),
    the face's vertices with their normals (Gouraud), the pixel's interpolated
    position and renormalized normal (Phong; the face normal where it is
    shorter than 1e-6), all from prep's float64 arrays and the reference's
    weights. R.V does not change when N is negated, and |N.L| neither, so the
    two-sided sign is not needed.
    """
    H, W = ref.triangle.shape
    drawn = ref.triangle >= 0
    out = np.zeros((H, W), bool)
    if not drawn.any():
        return out
    rows = np.searchsorted(prep.face_ids, ref.triangle[drawn])
    tri = prep.faces[rows]  # (K, 3)
    p = prep.positions[tri]
    nf = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    nf = nf / np.maximum(np.linalg.norm(nf, axis=1, keepdims=True), 1e-300)
    b = ref.weights[drawn]
    if mode == "flat":
        points = [(p.mean(axis=1), nf)]
    elif mode == "gouraud":
        points = [(p[:, k], prep.normals[tri[:, k]]) for k in range(3)]
    else:
        n = np.einsum("kj,kjc->kc", b, prep.normals[tri])
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(length < 1e-6, nf, n / np.maximum(length, 1e-300))
        points = [(np.einsum("kj,kjc->kc", b, p), n)]
    near = np.zeros(len(rows), bool)
    for P, N in points:
        V = (np.broadcast_to(prep.view_vector, P.shape) if prep.orthographic
             else (prep.eye - P) / np.linalg.norm(prep.eye - P, axis=1, keepdims=True))
        Ls = [np.broadcast_to(L, P.shape) for L in prep.dir_to_light]
        Ls += [(q - P) / np.linalg.norm(q - P, axis=1, keepdims=True) for q in prep.point_position]
        for L in Ls:
            ndl = np.einsum("kc,kc->k", N, L)
            rv = np.einsum("kc,kc->k", 2 * ndl[:, None] * N - L, V)
            near |= (np.abs(ndl) < eps) | (np.abs(rv) < eps)
    out[drawn] = near
    return out


@SETTINGS
@given(pts=triangles, light=lights, mat=materials, mode=modes, shift=st.tuples(unit, unit, unit))
def test_translating_scene_and_camera_together(renderer, pts, light, mat, mode, shift):
    # positions are stored relative to the eye: a shift by a power of two keeps them exact
    a = _tri_scene(pts, 1.0, light, mat)
    s = np.round(np.asarray(shift) * 8) * 64.0
    b = dataclasses.replace(a, positions=a.positions + s, eye=a.eye + s, point_position=a.point_position + s,
                            view=a.view @ np.block([[np.eye(3), -s[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    fa = renderer.render(a, mode=mode)
    fb = renderer.render(b, mode=mode)
    assert (fa.visibility == fb.visibility).all()
    assert np.abs(fa.color - fb.color).max() <= 1e-6


@SETTINGS
@given(pts=triangles, light=lights, mode=modes, k=st.sampled_from([0.25, 0.5, 2.0]))
def test_scaling_light_intensity_scales_the_lit_colour(renderer, pts, light, mode, k):
    # no ambient and dim lights, so nothing reaches the clamp at 1
    mat = {"ka": 0.0, "kd": 0.3, "ks": 0.2, "shininess": 8.0}
    a = dataclasses.replace(_tri_scene(pts, 1.0, light, mat), dir_intensity=np.full((1, 3), 0.2),
                            point_intensity=np.full((1, 3), 0.2))
    b = dataclasses.replace(a, dir_intensity=a.dir_intensity * k, point_intensity=a.point_intensity * k)
    fa, fb = renderer.render(a, mode=mode), renderer.render(b, mode=mode)
    assert (fa.visibility == fb.visibility).all()
    assert np.abs(fb.color - k * fa.color).max() <= 1e-5


@SETTINGS
@given(pts=triangles, light=lights, mat=materials, mode=modes)
def test_mirroring_scene_mirrors_image(renderer, pts, light, mat, mode):
    # x -> -x for geometry, lights and camera; winding reversed (a mirror); image flips left-right
    a = _tri_scene(pts, 1.0, light, mat, ortho=True)
    M = np.diag([-1.0, 1.0, 1.0])
    b = dataclasses.replace(a, positions=a.positions @ M, normals=a.normals @ M, faces=a.faces[:, [0, 2, 1]],
                            eye=a.eye @ M, point_position=a.point_position @ M, dir_to_light=a.dir_to_light @ M,
                            view=np.diag([-1.0, 1, 1, 1]) @ a.view @ np.diag([-1.0, 1, 1, 1]))
    fa, fb = renderer.render(a, mode=mode), renderer.render(b, mode=mode)
    # pixel centres mirror exactly (n even, camera on the axis); edges through a
    # centre may change hands under the top-left rule, so compare interiors
    from imagecheck import interior_mask

    inner = interior_mask(fa.visibility) & interior_mask(fb.visibility[:, ::-1])
    assert (fa.visibility[inner] == fb.visibility[:, ::-1][inner]).all()
    assert np.abs(fa.color[inner] - fb.color[:, ::-1][inner]).max(initial=0) <= 1e-5


@SETTINGS
@given(pts=triangles, light=lights, mat=materials, mode=st.sampled_from(["flat", "gouraud"]),
       t=st.floats(0.2, 0.8))
def test_splitting_a_planar_facet_changes_nothing(renderer, pts, light, mat, mode, t):
    # directional light, orthographic camera: flat and Gouraud colours are
    # affine on a plane, so two halves shade as the whole
    a = dataclasses.replace(_tri_scene(pts, 1.0, light, mat, ortho=True), point_position=np.zeros((0, 3)),
                            point_intensity=np.zeros((0, 3)), point_attenuation=np.zeros((0, 3)))
    p, nrm = a.positions, a.normals
    m = p[1] + t * (p[2] - p[1])
    nm = nrm[1] + t * (nrm[2] - nrm[1])
    nm = nm / np.linalg.norm(nm) if np.linalg.norm(nm) > 0 else nm
    if mode == "gouraud":  # equal normals: the vertex colour is the same everywhere on the plane
        nrm = np.tile(nrm[0], (3, 1))
        nm = nrm[0]
    b = dataclasses.replace(a, positions=np.vstack([p, m]), normals=np.vstack([nrm, nm]),
                            faces=np.array([[0, 1, 3], [0, 3, 2]]), face_ids=np.arange(2),
                            face_object=np.zeros(2, np.int32), vertex_object=np.zeros(4, np.int32), total_faces=2)
    a = dataclasses.replace(a, normals=nrm)
    fa, fb = renderer.render(a, mode=mode), renderer.render(b, mode=mode)
    # the new corner snaps to 1/256 px like any other, so the union may differ
    # from the whole along the split edge's ends: the halves' coverage is the
    # exact rasterizer's, and the colours agree wherever both drew
    assert (fb.visibility == reference.render(dataclasses.replace(b, mode=mode)).triangle).all()
    drawn = (fa.visibility >= 0) & (fb.visibility >= 0)
    assert np.abs(fa.color[drawn] - fb.color[drawn]).max(initial=0) <= 1e-5


@SETTINGS
@given(mode=modes, order=st.permutations([0, 1, 2]), seed=st.integers(0, 2**16))
def test_reordering_objects_without_ties(renderer, mode, order, seed):
    # three quads at distinct depths (no ties): the picture does not depend on file order
    rng = np.random.default_rng(seed)
    quads = []
    for k in range(3):
        c = rng.uniform(-0.5, 0.5, 2)
        z = -k * 0.3 - rng.uniform(0, 0.1)
        quads.append([(c[0] - 0.6, c[1] - 0.6, z), (c[0] + 0.6, c[1] - 0.6, z), (c[0] + 0.6, c[1] + 0.6, z),
                      (c[0] - 0.6, c[1] + 0.6, z)])
    mats = [{"color": (0.9, 0.2, 0.1)}, {"color": (0.1, 0.8, 0.2)}, {"color": (0.2, 0.3, 0.9)}]

    def scene(perm):
        v = [q for k in perm for q in quads[k]]
        f = [(4 * i, 4 * i + 1, 4 * i + 2) for i in range(3)] + [(4 * i, 4 * i + 2, 4 * i + 3) for i in range(3)]
        fo = [0, 1, 2, 0, 1, 2]
        return X.build(v, f, size=(16, 16), face_object=fo, materials=[mats[k] for k in perm])

    fa, fb = renderer.render(scene([0, 1, 2]), mode=mode), renderer.render(scene(list(order)), mode=mode)
    assert np.array_equal(fa.color, fb.color)

"""A float64 numpy renderer: the second, independent implementation of the contract.

``render(prep)`` follows docs/scene-format.md and ``docs/rasterization.md``
rule by rule (clip -> facing -> near/far clipping -> screen space -> guard
band -> snapping and coverage -> depth and visibility -> interpolation
weights -> shading), with no code shared with the GPU path, so that the
tests can hold the GPU image against it. Every step is vectorized over
triangles, fan pieces or pixels; the only Python loops run over polygon
vertex slots, clipping planes, lights and raster chunks.

Coordinate spaces, as in ``docs/rasterization.md``: world (right-handed, y
up), clip (OpenGL: inside when ``-w <= z <= w``), NDC (y up), screen
(pixels, x right, y down, row 0 at the top, depth ``zs`` in [0, 1]), and
fixed point (screen * 256, int64).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from polyshade.scene.prepared import Prepared
from polyshade.shading.models import PHONG, LightingModel
from polyshade.shading.modes import MODES

__all__ = ["ReferenceImage", "render", "lighting", "srgb_encode"]

SUBPIXEL = 256  # fixed-point steps per pixel (8 bits, rasterization.md §6)
GUARD = 2**21  # guard band half-size in pixels around the image centre (§5)
# Candidate pixels tested at once. A candidate costs ~100 bytes of temporaries,
# so this keeps a chunk near 400 MB; big triangles are split into row ranges.
CHUNK = 1 << 22
_NO_HIT = np.iinfo(np.int64).max
_TINY = np.finfo(np.float64).tiny


@dataclass
class ReferenceImage:
    """What the reference drew, per pixel (row j, column i; row 0 at the top)."""

    color: np.ndarray  # (H, W, 3) float64 linear RGB in [0, 1]; background where nothing drew
    triangle: np.ndarray  # (H, W) int64 global face id (Prepared.face_ids) of the visible triangle, -1 background
    depth: np.ndarray  # (H, W) float32 depth zs in [0, 1] as rounded for visibility, inf background
    fan: np.ndarray  # (H, W) int8 fan-triangle number 0..2 of the visible piece (§3), -1 background
    weights: np.ndarray  # (H, W, 3) float64 interpolation weights b over the original vertices (§8), nan background
    srgb: bool  # to_uint8 encodes to sRGB first

    def to_uint8(self) -> np.ndarray:
        """(H, W, 3) uint8: floor(255 c + 0.5) of the (sRGB-encoded if asked) colour."""
        c = srgb_encode(self.color) if self.srgb else self.color
        return np.floor(255.0 * np.clip(c, 0.0, 1.0) + 0.5).astype(np.uint8)


def srgb_encode(c: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 transfer function; c (any shape) float64 linear in [0, 1]."""
    c = np.asarray(c, dtype=np.float64)
    low = c <= 0.0031308
    # the power of a clipped value, so the unused branch never sees c < 0
    high = 1.055 * np.power(np.maximum(c, 0.0031308), 1.0 / 2.4) - 0.055
    return np.where(low, 12.92 * c, high)


# ---------------------------------------------------------------------------
# lighting
# ---------------------------------------------------------------------------


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of v (K, 3) scaled to unit length; ``fallback`` rows where v is zero.

    The quarter scale and ``hypot`` keep the length finite and non-zero for
    every finite nonzero row (no overflow of squares, no underflow of tiny ones).
    """
    s = v * 0.25
    n = np.hypot(np.hypot(s[:, 0], s[:, 1]), s[:, 2])[:, None]
    ok = n > 0
    return np.where(ok, s / np.where(ok, n, 1.0), fallback)


def lighting(
    P: np.ndarray,
    N: np.ndarray,
    V: np.ndarray,
    *,
    color: np.ndarray,
    specular_color: np.ndarray,
    ka: np.ndarray,
    kd: np.ndarray,
    ks: np.ndarray,
    shininess: np.ndarray,
    ambient: np.ndarray,
    dir_to_light: np.ndarray,
    dir_intensity: np.ndarray,
    point_position: np.ndarray,
    point_intensity: np.ndarray,
    point_attenuation: np.ndarray,
    model: LightingModel = PHONG,
) -> np.ndarray:
    """A lighting model (default Phong, docs/scene-format.md's) at K surface points, clamped to [0, 1].

    P (K, 3) world position; N (K, 3) unit world normal, or a zero row for
    "no normal" (then N.L = 0 and only the ambient term remains); V (K, 3)
    unit vector towards the eye. Material per point: color, specular_color
    (K, 3); ka, kd, ks, shininess (K,). Lights: ambient (3,); dir_to_light
    (Ld, 3) unit, dir_intensity (Ld, 3); point_position (Lp, 3) world,
    point_intensity (Lp, 3), point_attenuation (Lp, 3) = (c, l, q).
    Returns (K, 3) float64 linear RGB: the model twin's

        C = ambient(Ia, m) + sum_i light(N, L_i, V, I_i, m),
        point lights: I_i / (c + l d + q d^2)

    which for Phong is ka Ia Cd + sum_i I_i (kd max(0, N.L_i) Cd + ks max(0,
    R_i.V)^n Cs [N.L_i > 0]), R_i = 2 (N.L_i) N - L_i. Never NaN or Inf for
    finite inputs:

    - a point light at distance 0 from P has no direction; L is defined as N
      there (the light is "in" the surface and lights it head-on);
    - the attenuation is floored at the smallest normal float64, so c = 0 at
      d = 0 gives a huge finite intensity (the colour saturates to 1);
    - with every input non-negative, an Inf can only be an overflowed product
      whose true value is > 1 (clamps to 1), and a NaN only Inf * 0 with an
      exact zero factor, whose true value is 0.
    """
    P = np.asarray(P, np.float64)
    N = np.asarray(N, np.float64)
    V = np.asarray(V, np.float64)
    m = {"color": np.asarray(color, np.float64), "specular_color": np.asarray(specular_color, np.float64),
         "ka": np.asarray(ka, np.float64), "kd": np.asarray(kd, np.float64), "ks": np.asarray(ks, np.float64),
         "shininess": np.asarray(shininess, np.float64)}
    twin = model.twin

    with np.errstate(over="ignore", invalid="ignore", under="ignore", divide="ignore"):
        C = twin.ambient(np.asarray(ambient, np.float64), m)
        for L, I in zip(np.asarray(dir_to_light, np.float64), np.asarray(dir_intensity, np.float64)):
            C = C + twin.light(N, np.broadcast_to(L, P.shape), V, I, m)
        for pos, I, (c, l, q) in zip(
            np.asarray(point_position, np.float64),
            np.asarray(point_intensity, np.float64),
            np.asarray(point_attenuation, np.float64),
        ):
            D = pos * 0.25 - P * 0.25  # a quarter, so that the difference cannot overflow
            dq = np.hypot(np.hypot(D[:, 0], D[:, 1]), D[:, 2])
            L = _unit(D, N)
            d = 4.0 * dq  # may overflow to inf for absurd distances: then I / inf = 0
            att = c + (l * d if l > 0 else 0.0) + (q * d * d if q > 0 else 0.0)
            # (K,) even when l = q = 0 leave att a scalar
            att = np.broadcast_to(np.maximum(att, _TINY), dq.shape)
            C = C + twin.light(N, L, V, I[None, :] / att[:, None], m)
        C = np.nan_to_num(np.asarray(C, np.float64), nan=0.0, posinf=1.0)
    return np.clip(C, 0.0, 1.0)


def _light_points(prep: Prepared, P, N, V, obj) -> np.ndarray:
    """lighting() with the material of object ``obj`` (K,) int and prep's lights."""
    return lighting(
        P, N, V,
        color=prep.color[obj], specular_color=prep.specular_color[obj],
        ka=prep.ka[obj], kd=prep.kd[obj], ks=prep.ks[obj], shininess=prep.shininess[obj],
        ambient=prep.ambient,
        dir_to_light=np.reshape(prep.dir_to_light, (-1, 3)),
        dir_intensity=np.reshape(prep.dir_intensity, (-1, 3)),
        point_position=np.reshape(prep.point_position, (-1, 3)),
        point_intensity=np.reshape(prep.point_intensity, (-1, 3)),
        point_attenuation=np.reshape(prep.point_attenuation, (-1, 3)),
        model=prep.lighting,
    )


# ---------------------------------------------------------------------------
# geometry: clip space, facing, clipping, screen space (§1-§5)
# ---------------------------------------------------------------------------


def _sutherland_hodgman(poly: np.ndarray, count: np.ndarray, dist) -> tuple[np.ndarray, np.ndarray]:
    """Clip T convex polygons against one plane, all at once (§3's walk).

    poly (T, m, D) float64 vertices (slots >= count unused); count (T,) int;
    dist(poly) -> (T, m) signed distance, inside where >= 0. Every component
    of a new vertex is ``cur + t (nxt - cur)``. Returns (poly', count').
    """
    T, m, D = poly.shape
    rows = np.arange(T)
    d = dist(poly)
    out = np.zeros((T, 2 * m, D))  # convex: at most m + 1 are used
    n_out = np.zeros(T, np.int64)
    for i in range(m):
        valid = i < count
        j = np.where(i + 1 < count, i + 1, 0)
        cur, nxt = poly[:, i], poly[rows, j]
        dc, dn = d[:, i], d[rows, j]
        emit = valid & (dc >= 0)
        out[rows[emit], n_out[emit]] = cur[emit]
        n_out += emit
        cross = valid & ((dc >= 0) != (dn >= 0))
        t = (dc[cross] / (dc[cross] - dn[cross]))[:, None]
        out[rows[cross], n_out[cross]] = cur[cross] + t * (nxt[cross] - cur[cross])
        n_out += cross
    return out[:, : max(int(n_out.max(initial=0)), 1)], n_out


def _fan(poly: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split polygons (T, m, D) into fans (P0, Pk, Pk+1), k = 1..count-2.

    Returns (triangles (U, 3, D), owner (U,) polygon index, number (U,) = k-1),
    ordered by owner, then number.
    """
    T, m, _ = poly.shape
    k = np.arange(1, max(m - 1, 1))
    keep = count[:, None] >= k[None, :] + 2  # (T, m-2)
    owner, kk = np.nonzero(keep)  # row-major: by owner, then k
    kk = k[kk]
    tri = np.stack([poly[owner, 0], poly[owner, kk], poly[owner, kk + 1]], axis=1)
    return tri, owner, kk - 1


def _to_screen(clip: np.ndarray, width: int, height: int) -> np.ndarray:
    """Clip (..., 4) with w > 0 -> screen (..., 3) = (xs, ys, zs), §4."""
    x, y, z, w = np.moveaxis(clip, -1, 0)
    return np.stack(
        [(x / w * 0.5 + 0.5) * width, (0.5 - y / w * 0.5) * height, z / w * 0.5 + 0.5], axis=-1
    )


@dataclass
class _FanTriangles:
    """Near/far-clipped fan triangles, ordered by face then fan number."""

    face: np.ndarray  # (T,) int64 row of prep.faces
    fan: np.ndarray  # (T,) int8 fan number
    beta: np.ndarray  # (T, 3, 3) weights of each fan vertex over the original v0, v1, v2
    screen: np.ndarray  # (T, 3, 3) unsnapped (xs, ys, zs) of the fan vertices


def _clip_space(prep: Prepared) -> np.ndarray:
    """(V, 4) clip coordinates, ``(projection @ view) @ [x, y, z, 1]`` (§1)."""
    pv = np.asarray(prep.projection, np.float64) @ np.asarray(prep.view, np.float64)
    hom = np.concatenate([prep.positions, np.ones((len(prep.positions), 1))], axis=1)
    return hom @ pv.T


def _facing(clip_tri: np.ndarray) -> np.ndarray:
    """(F,) det([[x, y, w]] of the three vertices) = r0 . (r1 x r2), §2; > 0 front."""
    r = clip_tri[..., [0, 1, 3]]
    return np.einsum("fc,fc->f", r[:, 0], np.cross(r[:, 1], r[:, 2]))


def _fan_triangles(prep: Prepared, clip: np.ndarray, keep: np.ndarray) -> _FanTriangles:
    """Near then far clipping of the kept faces (indices ``keep``), §3."""
    faces = prep.faces[keep]
    c = clip[faces]  # (K, 3, 4)
    d_near = c[..., 2] + c[..., 3]
    d_far = c[..., 3] - c[..., 2]
    whole = ((d_near >= 0) & (d_far >= 0)).all(axis=1)
    eye3 = np.eye(3)

    # Faces wholly inside: the polygon walk would give back [v0, v1, v2], fan 0.
    wi = np.nonzero(whole)[0]
    parts_face = [keep[wi]]
    parts_fan = [np.zeros(len(wi), np.int8)]
    parts_beta = [np.broadcast_to(eye3, (len(wi), 3, 3))]
    parts_clip = [c[wi]]

    ci = np.nonzero(~whole)[0]
    if len(ci):
        poly = np.concatenate([c[ci], np.broadcast_to(eye3, (len(ci), 3, 3))], axis=2)
        count = np.full(len(ci), 3)
        poly, count = _sutherland_hodgman(poly, count, lambda p: p[..., 2] + p[..., 3])
        poly, count = _sutherland_hodgman(poly, count, lambda p: p[..., 3] - p[..., 2])
        tri, owner, number = _fan(poly, count)
        parts_face.append(keep[ci[owner]])
        parts_fan.append(number.astype(np.int8))
        parts_beta.append(tri[..., 4:])
        parts_clip.append(tri[..., :4])

    face = np.concatenate(parts_face)
    fan = np.concatenate(parts_fan)
    order = np.lexsort((fan, face))
    clip_all = np.concatenate(parts_clip)[order]
    return _FanTriangles(
        face=face[order],
        fan=fan[order],
        beta=np.concatenate(parts_beta)[order],
        screen=_to_screen(clip_all, prep.width, prep.height),
    )


def _guard_band(screen: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Cut fan triangles reaching beyond the guard band, §5.

    screen (T, 3, 3) -> (pieces (P, 3, 3) screen-space, parent (P,) fan
    triangle index), ordered by parent. Most triangles pass through whole.
    """
    cx, cy = width / 2, height / 2
    far = ((np.abs(screen[..., 0] - cx) > GUARD) | (np.abs(screen[..., 1] - cy) > GUARD)).any(axis=1)
    if not far.any():
        return screen, np.arange(len(screen))
    fi = np.nonzero(far)[0]
    poly, count = screen[fi], np.full(len(fi), 3)
    for dist in (
        lambda p: p[..., 0] - (cx - GUARD),
        lambda p: (cx + GUARD) - p[..., 0],
        lambda p: p[..., 1] - (cy - GUARD),
        lambda p: (cy + GUARD) - p[..., 1],
    ):
        poly, count = _sutherland_hodgman(poly, count, dist)
    tri, owner, _ = _fan(poly, count)
    near = np.nonzero(~far)[0]
    parent = np.concatenate([near, fi[owner]])
    pieces = np.concatenate([screen[near], tri])
    order = np.argsort(parent, kind="stable")  # keeps the sub-fan order within a parent
    return pieces[order], parent[order]


# ---------------------------------------------------------------------------
# raster: snapping, coverage, depth, visibility (§6, §7)
# ---------------------------------------------------------------------------


def _rasterize(pieces: np.ndarray, width: int, height: int) -> np.ndarray:
    """Visibility over all pieces: (H*W,) int64 packed key per pixel.

    pieces (P, 3, 3) screen-space, ordered so that a lower index means a
    lower global face id. A key is ``float32 depth bits << 32 | piece``
    (non-negative float32 bits order like the floats), ``_NO_HIT`` where
    nothing covers the pixel.
    """
    best = np.full(width * height, _NO_HIT, np.int64)
    X = np.floor(pieces[..., 0] * SUBPIXEL + 0.5).astype(np.int64)  # (P, 3)
    Y = np.floor(pieces[..., 1] * SUBPIXEL + 0.5).astype(np.int64)
    Z = pieces[..., 2].copy()
    A = (X[:, 1] - X[:, 0]) * (Y[:, 2] - Y[:, 0]) - (Y[:, 1] - Y[:, 0]) * (X[:, 2] - X[:, 0])
    swap = A < 0  # for coverage and depth only: positive area from here on
    for arr in (X, Y, Z):
        arr[swap, 1], arr[swap, 2] = arr[swap, 2].copy(), arr[swap, 1].copy()
    A = np.abs(A)

    # edge k runs a -> b: k=0: P1->P2, k=1: P2->P0, k=2: P0->P1
    a_idx, b_idx = [1, 2, 0], [2, 0, 1]
    ax, ay = X[:, a_idx], Y[:, a_idx]
    ex, ey = X[:, b_idx] - ax, Y[:, b_idx] - ay
    top_left = (ey < 0) | ((ey == 0) & (ex > 0))  # (P, 3)

    # pixel centres 256 i + 128 inside the snapped bounding box, clamped to the image
    i_lo = np.maximum((X.min(axis=1) - SUBPIXEL // 2 + SUBPIXEL - 1) // SUBPIXEL, 0)
    i_hi = np.minimum((X.max(axis=1) - SUBPIXEL // 2) // SUBPIXEL, width - 1)
    j_lo = np.maximum((Y.min(axis=1) - SUBPIXEL // 2 + SUBPIXEL - 1) // SUBPIXEL, 0)
    j_hi = np.minimum((Y.max(axis=1) - SUBPIXEL // 2) // SUBPIXEL, height - 1)
    live = np.nonzero((A != 0) & (i_lo <= i_hi) & (j_lo <= j_hi))[0]
    if not len(live):
        return best

    # Tasks: row ranges of a piece's box, each under CHUNK candidates, so one
    # huge triangle becomes several tasks and small ones share a chunk.
    nx = i_hi[live] - i_lo[live] + 1
    ny = j_hi[live] - j_lo[live] + 1
    rows_per = np.maximum(CHUNK // nx, 1)
    n_tasks = -(-ny // rows_per)
    t_of = np.repeat(np.arange(len(live)), n_tasks)
    k_in = np.arange(len(t_of)) - np.repeat(np.cumsum(n_tasks) - n_tasks, n_tasks)
    t_piece = live[t_of]
    t_nx = nx[t_of]
    t_i0 = i_lo[t_piece]
    t_j0 = j_lo[t_piece] + k_in * rows_per[t_of]
    t_rows = np.minimum(rows_per[t_of], j_hi[t_piece] + 1 - t_j0)
    t_count = t_rows * t_nx
    t_end = np.cumsum(t_count)

    start = 0
    while start < len(t_count):
        base = t_end[start] - t_count[start]
        stop = max(int(np.searchsorted(t_end, base + CHUNK, side="right")), start + 1)
        sl = slice(start, stop)
        cnt = t_count[sl]
        task = np.repeat(np.arange(stop - start), cnt)
        off = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        nxs = t_nx[sl][task]
        col = t_i0[sl][task] + off % nxs
        row = t_j0[sl][task] + off // nxs
        piece = t_piece[sl][task]
        del task, off, nxs
        px = col * SUBPIXEL + SUBPIXEL // 2
        py = row * SUBPIXEL + SUBPIXEL // 2

        # Edge by edge, keeping only candidates still inside: exact int64 (§6).
        w = []
        for k in range(3):
            wk = ex[piece, k] * (py - ay[piece, k]) - ey[piece, k] * (px - ax[piece, k])
            inside = (wk > 0) | ((wk == 0) & top_left[piece, k])
            w = [wj[inside] for wj in w] + [wk[inside]]
            piece, px, py, col, row = piece[inside], px[inside], py[inside], col[inside], row[inside]

        depth = (
            (w[0] * Z[piece, 0] + w[1] * Z[piece, 1] + w[2] * Z[piece, 2]) / A[piece]
        ).astype(np.float32)
        depth = np.clip(depth, 0.0, 1.0) + np.float32(0.0)  # + 0: no -0.0, whose bits sort last
        key = (depth.view(np.uint32).astype(np.int64) << 32) | piece
        np.minimum.at(best, row * width + col, key)
        start = stop
    return best


# ---------------------------------------------------------------------------
# interpolation weights (§8) and shading (§9)
# ---------------------------------------------------------------------------


def _weights(prep, interpolation, clip, tris, tri, col, row) -> np.ndarray:
    """(N, 3) weights b at the centres of pixels (col, row) for fan triangles ``tri``."""
    W, H = prep.width, prep.height
    if interpolation == "perspective":
        M = clip[prep.faces[tris.face[tri]]][..., [0, 1, 3]]  # (N, 3, 3) rows [x, y, w]
        q = np.stack([2 * (col + 0.5) / W - 1, 1 - 2 * (row + 0.5) / H, np.ones(len(col))], axis=1)
        # row k of adj(M)^T is the cofactor row r_{k+1} x r_{k+2}
        e = np.stack(
            [np.einsum("nc,nc->n", np.cross(M[:, (k + 1) % 3], M[:, (k + 2) % 3]), q) for k in range(3)],
            axis=1,
        )
    else:
        s = tris.screen[tri][..., :2]  # (N, 3, 2) unsnapped fan vertices
        p = np.stack([col + 0.5, row + 0.5], axis=1)

        def E(a, b, c):
            return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

        lam = np.stack([E(s[:, (k + 1) % 3], s[:, (k + 2) % 3], p) for k in range(3)], axis=1)
        e = np.einsum("nj,njk->nk", lam, tris.beta[tri])
    total = e.sum(axis=1, keepdims=True)
    return e / np.where(total == 0, 1.0, total)


def _face_normals(prep: Prepared, f: np.ndarray) -> np.ndarray:
    """(N, 3) world-space unit face normals normalize(cross(v1 - v0, v2 - v0))."""
    v = prep.positions[prep.faces[f]]
    return _unit(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), np.zeros(3))


def _view_dirs(prep: Prepared, P: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """(N, 3) unit V: towards the eye, or the orthographic view_vector."""
    if prep.orthographic:
        return np.broadcast_to(np.asarray(prep.view_vector, np.float64), P.shape)
    # The eye itself is never drawn (near clipping); fallback only avoids a 0/0.
    return _unit(np.asarray(prep.eye, np.float64) - P, fallback)


def _shade(prep, mode, f, sign, b) -> np.ndarray:
    """(N, 3) colours of N visible pixels: face rows f, sign (N,) +-1, weights b (N, 3)."""
    obj = prep.face_object[f]
    light_at = MODES[mode].light_at
    if light_at == "facet":
        # one evaluation per visible face, then spread over its pixels
        uf, inv = np.unique(f, return_inverse=True)
        usign = np.ones(len(uf))
        usign[inv] = sign
        v = prep.positions[prep.faces[uf]]
        Pc = (v[:, 0] + v[:, 1] + v[:, 2]) / 3
        Nf = _face_normals(prep, uf) * usign[:, None]
        C = _light_points(prep, Pc, Nf, _view_dirs(prep, Pc, Nf), prep.face_object[uf])
        return C[inv]
    if light_at == "vertex":
        uf, inv = np.unique(f, return_inverse=True)
        usign = np.ones(len(uf))
        usign[inv] = sign
        vid = prep.faces[uf].reshape(-1)  # (3U,) corners of the visible faces
        Pv = prep.positions[vid]
        Nv = prep.normals[vid] * np.repeat(usign, 3)[:, None]  # zero rows stay zero: ambient only
        Cv = _light_points(prep, Pv, Nv, _view_dirs(prep, Pv, Nv), prep.vertex_object[vid])
        Cv = Cv.reshape(-1, 3, 3)[inv]  # (N, corner, rgb)
        return np.clip(np.einsum("nk,nkc->nc", b, Cv), 0.0, 1.0)
    if light_at == "pixel":
        vid = prep.faces[f]
        P = np.einsum("nk,nkc->nc", b, prep.positions[vid])
        N = np.einsum("nk,nkc->nc", b, prep.normals[vid])
        length = np.sqrt(np.einsum("nc,nc->n", N, N))[:, None]
        uf, inv = np.unique(f, return_inverse=True)
        Nf = _face_normals(prep, uf)[inv]
        N = np.where(length < 1e-6, Nf, N / np.where(length < 1e-6, 1.0, length)) * sign[:, None]
        return _light_points(prep, P, N, _view_dirs(prep, P, N), obj)
    raise ValueError(f"unknown mode {mode!r}")


# ---------------------------------------------------------------------------


def render(prep: Prepared, *, mode: str | None = None, interpolation: str | None = None,
           samples: int = 1) -> ReferenceImage:
    """Render ``prep`` in float64 by the written rules; mode and interpolation default to prep's.

    ``samples = k``: the image drawn k times larger in each direction (the
    projection depends on the aspect only, so it is unchanged) and each
    pixel the mean of its k x k samples; triangle, depth, fan and weights
    are those of the pixel's central sample.
    """
    if samples > 1:
        k = int(samples)
        big = render(dataclasses.replace(prep, width=prep.width * k, height=prep.height * k), mode=mode,
                     interpolation=interpolation)
        H, W = prep.height, prep.width
        centre = (slice(k // 2, None, k), slice(k // 2, None, k))
        return ReferenceImage(color=big.color.reshape(H, k, W, k, 3).mean(axis=(1, 3)), triangle=big.triangle[centre],
                              depth=big.depth[centre], fan=big.fan[centre], weights=big.weights[centre],
                              srgb=big.srgb)
    mode = mode or prep.mode
    interpolation = interpolation or prep.interpolation
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}")
    if interpolation not in ("perspective", "screen"):
        raise ValueError(f"unknown interpolation {interpolation!r}")
    W, H = int(prep.width), int(prep.height)
    faces = np.asarray(prep.faces, np.int64).reshape(-1, 3)

    clip = _clip_space(prep)
    det = _facing(clip[faces])
    two_sided = np.asarray(prep.two_sided, bool)[np.asarray(prep.face_object, np.int64)]
    keep = np.nonzero((det > 0) | ((det < 0) & two_sided))[0]

    tris = _fan_triangles(prep, clip, keep)
    pieces, parent = _guard_band(tris.screen, W, H)
    best = _rasterize(pieces, W, H)

    color = np.tile(np.asarray(prep.background, np.float64), (H * W, 1))
    triangle = np.full(H * W, -1, np.int64)
    depth = np.full(H * W, np.inf, np.float32)
    fan = np.full(H * W, -1, np.int8)
    weights = np.full((H * W, 3), np.nan)
    covered = np.nonzero(best != _NO_HIT)[0]
    face_ids = np.asarray(prep.face_ids, np.int64)
    # Shading temporaries are ~1 kB a pixel: bound them like the raster chunks.
    for s in range(0, len(covered), CHUNK // 4):
        pix = covered[s : s + CHUNK // 4]
        key = best[pix]
        tri = parent[key & 0xFFFFFFFF]
        row, col = pix // W, pix % W
        f = tris.face[tri]
        b = _weights(prep, interpolation, clip, tris, tri, col, row)
        sign = np.where(det[f] < 0, -1.0, 1.0)  # two-sided back faces light their other side
        color[pix] = _shade(prep, mode, f, sign, b)
        triangle[pix] = face_ids[f]
        depth[pix] = (key >> 32).astype(np.uint32).view(np.float32)
        fan[pix] = tris.fan[tri]
        weights[pix] = b
    return ReferenceImage(
        color=np.clip(color, 0.0, 1.0).reshape(H, W, 3),
        triangle=triangle.reshape(H, W),
        depth=depth.reshape(H, W),
        fan=fan.reshape(H, W),
        weights=weights.reshape(H, W, 3),
        srgb=bool(prep.srgb),
    )

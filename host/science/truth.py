"""Ground truth: float64 ray casting of the analytic surfaces a Scene stands for.

A tessellated sphere is an approximation of a sphere; this module renders
the sphere itself, so that the error of shading the polygons can be measured
(``polyshade.science.metrics``). Every Scene object whose primitive has a known
surface maps to one:

    icosphere(radius), uv_sphere(radius)  ->  ellipsoid with semi-axes radius * scale
    torus(major, minor)                   ->  torus about the object's z axis

with the object's transform (scale, then rotate X, Y, Z, then translate) and
exact normals (the gradient of the implicit function, carried to world space
by the inverse transpose). Rays are the pixel-centre rays of
docs/rasterization.md: pixel (i, j) has NDC centre
``xn = 2 (i + 0.5) / W - 1``, ``yn = 1 - 2 (j + 0.5) / H``; a hit counts when
its eye-space depth lies in [near, far], and with ``cull = "back"`` only when
the surface faces the ray (``cull = "none"`` lights the inside with the
normal negated, as the rasterizer does). The colour is the lighting model of
the scene's lighting model, clamped to [0, 1].

The truth is a third implementation of the contract, apart from the GPU and
from the float64 reference: the object transform, the camera's look-at and
rays and the Phong lighting are written here anew (no import from
``polyshade.scene`` or ``polyshade.science.reference``), so that a bug in
either of those shows as a difference against the truth. Lighting models
other than Phong take their per-light terms from the model's numpy twin
(the model's own definition); the light directions, distances and
attenuation are still this module's.

Sphere and ellipsoid hits solve a quadratic (the stable form); torus hits
solve the ray-torus quartic for all pixels at once as the eigenvalues of a
stack of 4x4 companion matrices, polished by Newton steps on the quartic
(|t| error ~1e-12 of the object's size away from tangency).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from polyshade.errors import InputError
from polyshade.shading.models import PHONG, resolve
from polyshade.scene.format import Scene

__all__ = ["Surface", "TruthImage", "surfaces", "supported", "render", "box_filter"]

CHUNK = 1 << 17  # rays solved at once (the quartic's temporaries are ~1 KB a ray)


@dataclass
class Surface:
    """One analytic surface: world = M @ p + t for object-space p."""

    kind: str  # "ellipsoid" (object space: unit sphere scaled by radius) | "torus"
    M: np.ndarray  # (3, 3) object -> world linear part (R S)
    t: np.ndarray  # (3,) world translation
    N: np.ndarray  # (3, 3) inverse transpose of M (R S^-1): object normals -> world normals
    radius: float = 1.0  # ellipsoid: the primitive's radius (before scale)
    major: float = 1.0  # torus: ring radius, about the object z axis
    minor: float = 0.25  # torus: tube radius
    two_sided: bool = False  # cull = "none"
    index: int = 0  # the object's index in the scene


@dataclass
class TruthImage:
    """What the true surfaces look like, per pixel (row j, column i; row 0 at the top).

    With ``samples`` k > 1 every quantity is the box-filtered mean of a k x k
    block of sample rays (coverage then takes fractional values).
    """

    color: np.ndarray  # (H, W, 3) float64 linear RGB in [0, 1]; background where nothing is hit
    specular: np.ndarray  # (H, W, 3) float64: color minus the colour with ks = 0 (both clamped)
    coverage: np.ndarray  # (H, W) float64 fraction of the pixel's sample rays that hit (0 or 1 at k = 1)
    depth: np.ndarray  # (H, W) float64 eye-space depth of the hit (world units along the view axis), inf background
    normal: np.ndarray  # (H, W, 3) float64 unit world normal at the hit (1x only; nan background)
    object: np.ndarray  # (H, W) int64 scene object index hit (1x only; -1 background)
    samples: int = 1

    @property
    def mask(self) -> np.ndarray:
        """(H, W) bool: pixels fully covered (every sample ray hit)."""
        return self.coverage >= 1.0


def box_filter(a: np.ndarray, k: int) -> np.ndarray:
    """Mean of k x k blocks of the first two axes: (kH, kW, ...) -> (H, W, ...) float64."""
    a = np.asarray(a, dtype=np.float64)
    if k == 1:
        return a
    H, W = a.shape[0] // k, a.shape[1] // k
    return a.reshape(H, k, W, k, *a.shape[2:]).mean(axis=(1, 3))


# ---------------------------------------------------------------------------
# scene -> surfaces
# ---------------------------------------------------------------------------


def _transform(obj) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, t, N) of an object: world = M p + t, M = Rz Ry Rx S (scale, then X, Y, Z), N = inv(M)^T = R S^-1."""
    def axis_rotation(deg, i, j):
        # rotation by deg degrees in the (i, j) coordinate plane, from axis i towards axis j
        c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        return r

    ax, ay, az = (float(a) for a in obj.rotate)
    rot = axis_rotation(az, 0, 1) @ axis_rotation(ay, 2, 0) @ axis_rotation(ax, 1, 2)
    scale = np.ones(3) * np.asarray(obj.scale, np.float64)
    return rot * scale[None, :], np.array(obj.translate, np.float64), rot / scale[None, :]


def surfaces(scene: Scene) -> list[Surface]:
    """The analytic surface of every object; InputError naming the first that has none."""
    out = []
    for i, obj in enumerate(scene.objects):
        where = f"{scene.source}: object[{i}]"
        M, t, N = _transform(obj)
        p = obj.params
        if obj.primitive in ("icosphere", "uv_sphere"):
            out.append(Surface("ellipsoid", M, t, N, radius=float(p.get("radius", 1.0)),
                               two_sided=obj.cull == "none", index=i))
        elif obj.primitive == "torus":
            out.append(Surface("torus", M, t, N, major=float(p.get("major", 1.0)), minor=float(p.get("minor", 0.25)),
                               two_sided=obj.cull == "none", index=i))
        else:
            what = f"primitive {obj.primitive!r}" if obj.primitive else f"mesh {obj.mesh}"
            raise InputError(f"{where}: no analytic surface is known for {what} (only icosphere, uv_sphere, torus)")
    return out


def supported(scene: Scene) -> str | None:
    """None when every object has an analytic surface, else the reason why not."""
    try:
        surfaces(scene)
    except InputError as e:
        return str(e)
    return None


# ---------------------------------------------------------------------------
# rays
# ---------------------------------------------------------------------------


def _camera_axes(eye, target, up) -> np.ndarray:
    """(3, 3) rows: the camera's right, up and backward unit axes (look-at from eye to target, world up)."""
    back = np.asarray(eye, np.float64) - np.asarray(target, np.float64)
    back = back / np.linalg.norm(back)
    right = np.cross(np.asarray(up, np.float64), back)
    right = right / np.linalg.norm(right)
    return np.stack([right, np.cross(back, right), back])


def _rays(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(origins (H*W, 3), directions (H*W, 3), R (3, 3)) in world space, row-major pixels.

    Directions are scaled so that the ray parameter equals eye-space depth
    (the eye-space direction has z = -1); R has the camera's side, up and
    backward axes as rows (world -> eye rotation).
    """
    img, cam = scene.image, scene.camera
    W, H = img.width, img.height
    R = _camera_axes(cam.eye, cam.target, cam.up)
    xn = 2.0 * (np.arange(W) + 0.5) / W - 1.0
    yn = 1.0 - 2.0 * (np.arange(H) + 0.5) / H
    X, Y = np.meshgrid(xn, yn)  # (H, W): row j, column i
    aspect = W / H
    eye = np.asarray(cam.eye, dtype=np.float64)
    if cam.type == "perspective":
        f = 1.0 / np.tan(np.radians(cam.fov_y) / 2.0)
        d_eye = np.stack([X.ravel() * aspect / f, Y.ravel() / f, -np.ones(X.size)], axis=1)
        origins = np.broadcast_to(eye, d_eye.shape)
    else:
        half_h = cam.height / 2.0
        o_eye = np.stack([X.ravel() * half_h * aspect, Y.ravel() * half_h, np.zeros(X.size)], axis=1)
        origins = eye + o_eye @ R
        d_eye = np.broadcast_to(np.array([0.0, 0.0, -1.0]), o_eye.shape)
    return np.ascontiguousarray(origins), d_eye @ R, R


# ---------------------------------------------------------------------------
# intersections: every root of the ray, in object space
# ---------------------------------------------------------------------------


def _ellipsoid_roots(o: np.ndarray, d: np.ndarray, radius: float) -> np.ndarray:
    """(K, 2) ray parameters where o + t d meets |p| = radius; nan where it misses."""
    a = np.einsum("kc,kc->k", d, d)
    b = np.einsum("kc,kc->k", o, d)  # half the linear coefficient
    c = np.einsum("kc,kc->k", o, o) - radius * radius
    disc = b * b - a * c
    hit = disc >= 0
    s = np.sqrt(np.where(hit, disc, 0.0))
    # the root away from cancellation first, the other from Vieta's c / (a t)
    q = -(b + np.copysign(s, b))
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = q / a
        t2 = np.where(q != 0, c / q, t1)
    roots = np.stack([np.minimum(t1, t2), np.maximum(t1, t2)], axis=1)
    roots[~hit] = np.nan
    return roots


def _torus_quartic(o, d, major, minor):
    """Monic quartic coefficients (K, 5), highest first, in s = t |d| - t0, and (t0, |d|).

    The origin is moved to the point of the ray nearest the torus centre and
    the direction made unit, so that the cubic term vanishes and every root
    is of the size of the torus.
    """
    dn = np.sqrt(np.einsum("kc,kc->k", d, d))
    u = d / dn[:, None]
    t0 = -np.einsum("kc,kc->k", o, u)
    p = o + t0[:, None] * u  # p . u = 0
    c = np.einsum("kc,kc->k", p, p)
    K = major * major - minor * minor
    e = u[:, 0] ** 2 + u[:, 1] ** 2
    g = 2.0 * (p[:, 0] * u[:, 0] + p[:, 1] * u[:, 1])
    h = p[:, 0] ** 2 + p[:, 1] ** 2
    R2 = 4.0 * major * major
    # (s^2 + c + K)^2 - 4 R^2 (e s^2 + g s + h)
    coef = np.stack([np.ones_like(c), np.zeros_like(c), 2.0 * (c + K) - R2 * e, -R2 * g, (c + K) ** 2 - R2 * h], axis=1)
    return coef, t0, dn


def _polyval(coef, s):
    """Value and derivative of quartics coef (K, 5) at s (K, m)."""
    v = np.zeros_like(s)
    dv = np.zeros_like(s)
    for i in range(5):
        dv = dv * s + v
        v = v * s + coef[:, i : i + 1]
    return v, dv


def _torus_roots(o: np.ndarray, d: np.ndarray, major: float, minor: float) -> np.ndarray:
    """(K, 4) ray parameters where o + t d meets the torus about z; nan for complex roots."""
    coef, t0, dn = _torus_quartic(o, d, major, minor)
    K = len(coef)
    comp = np.zeros((K, 4, 4))
    comp[:, 0, :] = -coef[:, 1:]
    comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
    z = np.linalg.eigvals(comp)
    size = major + minor
    # a tangent ray has a double root, which rounding splits into a pair
    # ~sqrt(eps) off the real axis: count those as hits, Newton settles them
    real = np.abs(z.imag) <= 1e-6 * size
    s = np.where(real, z.real, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        for _ in range(4):
            v, dv = _polyval(coef, s)
            step = np.where(dv != 0, v / dv, 0.0)
            s = np.where(np.abs(step) < 0.1 * size, s - step, s)
    return (t0[:, None] + s) / dn[:, None]


def _object_normals(kind: str, p: np.ndarray, surf: Surface) -> np.ndarray:
    """(K, 3) gradient of the implicit function at object-space points p (not unit)."""
    if kind == "ellipsoid":
        return p
    K = surf.major * surf.major - surf.minor * surf.minor
    q = np.einsum("kc,kc->k", p, p) + K
    g = 4.0 * q[:, None] * p
    g[:, :2] -= 8.0 * surf.major * surf.major * p[:, :2]
    return g


# ---------------------------------------------------------------------------
# lighting
# ---------------------------------------------------------------------------


def _phong_terms(N, L, V, I, m):
    """One light's Phong term at K points: I (kd max(0, N.L) Cd + ks max(0, R.V)^n Cs [N.L > 0]), R = 2 (N.L) N - L."""
    cos_i = np.sum(N * L, axis=1)
    lit = cos_i > 0
    R = 2.0 * cos_i[:, None] * N - L
    rv = np.minimum(np.maximum(np.sum(R * V, axis=1), 0.0), 1.0)  # <= 1 but for rounding, which pow would amplify
    highlight = np.zeros(len(N))
    highlight[lit] = rv[lit] ** m["shininess"][lit]  # 0^0 = 1, as the contract says
    diffuse = m["kd"][:, None] * np.where(lit, cos_i, 0.0)[:, None] * m["color"]
    return I * (diffuse + m["ks"][:, None] * highlight[:, None] * m["specular_color"])


def _lighting(P, N, V, *, color, specular_color, ka, kd, ks, shininess, ambient, dir_to_light, dir_intensity,
              point_position, point_intensity, point_attenuation, model=PHONG):
    """(K, 3) linear colour, clamped to [0, 1], of the scene's lighting model at K world points.

    P (K, 3) world positions, N (K, 3) unit normals, V (K, 3) unit vectors
    towards the eye; material rows per point (color, specular_color (K, 3);
    ka, kd, ks, shininess (K,)); lights as in Prepared: dir_to_light (Ld, 3)
    unit, point lights (Lp, 3) with attenuation (c, l, q): I / (c + l d + q d^2).
    Phong is evaluated by ``_phong_terms``; another model by its twin. A point
    light at distance 0 lights the point head-on (L = N).
    """
    m = {"color": color, "specular_color": specular_color, "ka": ka, "kd": kd, "ks": ks, "shininess": shininess}
    term = _phong_terms if model.name == PHONG.name else model.twin.light
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        if model.name == PHONG.name:
            C = ka[:, None] * np.asarray(ambient, np.float64)[None, :] * color
        else:
            C = np.asarray(model.twin.ambient(np.asarray(ambient, np.float64), m), np.float64)
        for L, I in zip(dir_to_light, dir_intensity):
            C = C + term(N, np.broadcast_to(L, N.shape), V, np.asarray(I, np.float64), m)
        for pos, I, (c, l, q) in zip(point_position, point_intensity, point_attenuation):
            D = np.asarray(pos, np.float64) - P
            d = np.linalg.norm(D, axis=1)
            L = np.where(d[:, None] > 0, D / np.where(d > 0, d, 1.0)[:, None], N)
            falloff = np.maximum(c + l * d + q * d * d, np.finfo(np.float64).tiny)
            C = C + term(N, L, V, np.asarray(I, np.float64)[None, :] / falloff[:, None], m)
    # an overflowed product can only stand for a value above 1, a 0 * inf only for 0
    return np.clip(np.nan_to_num(C, nan=0.0, posinf=1.0), 0.0, 1.0)


# ---------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------


def _first_hits(surf: Surface, O: np.ndarray, D: np.ndarray, near: float, far: float):
    """(t (K,), world normal (K, 3) unit, facing the ray) of the first valid hit; t = inf on a miss."""
    Minv = np.linalg.inv(surf.M)
    o = (O - surf.t) @ Minv.T
    d = D @ Minv.T
    K = len(O)
    t_best = np.full(K, np.inf)
    n_best = np.full((K, 3), np.nan)
    if surf.kind == "ellipsoid":
        cand = np.arange(K)
        roots = _ellipsoid_roots(o, d, surf.radius)
    else:
        # only rays that meet the bounding sphere go to the quartic
        bound = _ellipsoid_roots(o, d, surf.major + surf.minor)
        cand = np.nonzero(~np.isnan(bound[:, 0]))[0]
        roots = _torus_roots(o[cand], d[cand], surf.major, surf.minor) if len(cand) else np.zeros((0, 4))
    for r in range(roots.shape[1]):
        t = roots[:, r]
        ok = ~np.isnan(t) & (t >= near) & (t <= far)
        idx = np.nonzero(ok)[0]
        if not len(idx):
            continue
        k = cand[idx]
        tk = t[idx]
        p = o[k] + tk[:, None] * d[k]
        n = _object_normals(surf.kind, p, surf) @ surf.N.T
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        facing = np.einsum("kc,kc->k", n, D[k]) < 0
        if surf.two_sided:
            n = np.where(facing[:, None], n, -n)
            facing[:] = True
        better = facing & (tk < t_best[k])
        t_best[k[better]] = tk[better]
        n_best[k[better]] = n[better]
    return t_best, n_best


def _nearest_hits(scene: Scene, O: np.ndarray, D: np.ndarray):
    """(depth (N,), unit normal (N, 3), object (N,) or -1) of the nearest surface along each ray, CHUNK rays at once."""
    n_rays, near, far = len(O), scene.camera.near, scene.camera.far
    surfs = surfaces(scene)
    depth = np.full(n_rays, np.inf)
    normal = np.full((n_rays, 3), np.nan)
    obj = np.full(n_rays, -1, dtype=np.int64)
    for start in range(0, n_rays, CHUNK):
        sl = slice(start, min(n_rays, start + CHUNK))
        for s in surfs:
            t, n = _first_hits(s, O[sl], D[sl], near, far)
            closer = t < depth[sl]
            depth[sl][closer] = t[closer]
            normal[sl][closer] = n[closer]
            obj[sl][closer] = s.index
    return depth, normal, obj


def _render_1x(scene: Scene) -> TruthImage:
    img, cam = scene.image, scene.camera
    W, H = img.width, img.height
    O, D, R = _rays(scene)
    n_rays = W * H
    depth, normal, obj = _nearest_hits(scene, O, D)
    hit = obj >= 0
    color = np.broadcast_to(np.asarray(img.background, np.float64), (n_rays, 3)).copy()
    specular = np.zeros((n_rays, 3))
    if hit.any():
        P = O[hit] + depth[hit, None] * D[hit]
        N = normal[hit]
        if cam.type == "perspective":
            V = np.asarray(cam.eye, np.float64) - P
            V /= np.linalg.norm(V, axis=1, keepdims=True)
        else:
            V = np.broadcast_to(R[2], P.shape)  # the camera's backward axis: opposite the view direction
        by_obj = {i: scene.objects[i].material for i in np.unique(obj[hit])}
        o_hit = obj[hit]

        def per_point(field):
            table = {i: np.asarray(getattr(m, field), np.float64) for i, m in by_obj.items()}
            out = np.empty((len(o_hit),) + np.shape(next(iter(table.values()))))
            for i, v in table.items():
                out[o_hit == i] = v
            return out

        lights = scene.lights
        dirs = [lt for lt in lights if lt.type == "directional"]
        points = [lt for lt in lights if lt.type == "point"]
        dir_to_light = np.array([-np.asarray(lt.direction, np.float64) for lt in dirs]).reshape(-1, 3)
        if len(dir_to_light):
            dir_to_light /= np.linalg.norm(dir_to_light, axis=1, keepdims=True)
        kw = dict(
            color=per_point("color"), specular_color=per_point("specular_color"),
            ka=per_point("ka"), kd=per_point("kd"), shininess=per_point("shininess"),
            ambient=np.asarray(scene.ambient, np.float64),
            dir_to_light=dir_to_light,
            dir_intensity=np.array([lt.intensity for lt in dirs], np.float64).reshape(-1, 3),
            point_position=np.array([lt.position for lt in points], np.float64).reshape(-1, 3),
            point_intensity=np.array([lt.intensity for lt in points], np.float64).reshape(-1, 3),
            point_attenuation=np.array([lt.attenuation for lt in points], np.float64).reshape(-1, 3),
            model=resolve(scene.render.lighting, twin=scene.render.lighting_twin),
        )
        full = _lighting(P, N, V, ks=per_point("ks"), **kw)
        diffuse = _lighting(P, N, V, ks=np.zeros(len(P)), **kw)
        color[hit] = full
        specular[hit] = full - diffuse
    return TruthImage(
        color=color.reshape(H, W, 3),
        specular=specular.reshape(H, W, 3),
        coverage=hit.reshape(H, W).astype(np.float64),
        depth=depth.reshape(H, W),
        normal=normal.reshape(H, W, 3),
        object=obj.reshape(H, W),
    )


def coverage(scene: Scene, samples: int = 1) -> np.ndarray:
    """(H, W) float64 share of each pixel that the analytic surfaces cover, from samples x samples rays.

    Coverage alone (no lighting), ray chunk by ray chunk, so that many rays a
    pixel stay within memory: what silhouettes are measured against.
    """
    scene = scene.validate()
    k, H, W = int(samples), scene.image.height, scene.image.width
    big = scene.replace(width=W * k, height=H * k) if k > 1 else scene
    O, D, _ = _rays(big)
    hit = _nearest_hits(big, O, D)[2] >= 0
    return box_filter(hit.reshape(H * k, W * k).astype(np.float64), k)


def render(scene: Scene, samples: int = 1) -> TruthImage:
    """Ray-cast the analytic surfaces of ``scene`` (float64), ``samples`` x ``samples`` rays a pixel.

    Supersampled images are rendered at ``samples`` times the width and
    height and box-filtered (the mean of linear colours), exactly as the
    tradeoff sweep filters the GPU images. Raises InputError if an object
    has no analytic surface (see ``supported``).
    """
    scene = scene.validate()
    if samples == 1:
        return _render_1x(scene)
    big = _render_1x(scene.replace(width=scene.image.width * samples, height=scene.image.height * samples))
    k, H, W = samples, scene.image.height, scene.image.width
    blocks = big.depth.reshape(H, k, W, k)
    centre = (slice(k // 2, None, k), slice(k // 2, None, k))
    return TruthImage(
        color=box_filter(big.color, k),
        specular=box_filter(big.specular, k),
        coverage=box_filter(big.coverage, k),
        depth=blocks.min(axis=(1, 3)),  # the nearest hit in the block (inf: none)
        normal=big.normal[centre],
        object=big.object[centre],
        samples=k,
    )

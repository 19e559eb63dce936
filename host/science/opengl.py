"""OpenGL on llvmpipe through moderngl: the benchmark's second peer.

What a Python user would reach for instead of polyshade: an OpenGL 4.5 core
context without a window (EGL, surfaceless platform, Mesa's software
driver llvmpipe, the same Mesa as lavapipe), drawing a ``Prepared`` scene
with the same vertex data (eye-relative float32 positions, the prepared
normals, the same clip-from-eye matrix), the same lighting formula
(glsl/opengl/phong_model.glsl: the contract's Phong model, light counts
compiled in) and the same modes (flat: the facet lit once at its centroid
with the face normal; Gouraud: the vertices lit, colours interpolated;
Phong: normals and positions interpolated, the lighting per pixel), into an
RGBA32F colour attachment with a depth buffer, the float colour read back
with glReadPixels. Flat pulls its vertices from storage buffers (the
first corner of each face reads the other two); Gouraud and Phong draw
indexed triangles from vertex buffers.

``GLPeer.render(prep)`` returns a ``GLFrame`` with the fields the bench
reads from a polyshade ``Frame``: ``gpu_ms`` (clear + draw up to
``glFinish``: llvmpipe's rendering), ``wall_ms`` (that plus the readback
into numpy), ``timings`` (draw, read), ``color`` (H, W, 3) float32.

llvmpipe is forced with ``LIBGL_ALWAYS_SOFTWARE=1`` and EGL's surfaceless
platform (``EGL_PLATFORM=surfaceless``) unless the caller set them; on
Debian the context needs libegl1 (glvnd) and libegl-mesa0 (Mesa's EGL)
and libgl1-mesa-dri (llvmpipe itself). ``available()`` says in one line why
a context cannot be made.
"""

from __future__ import annotations

import os
import re
import time

import numpy as np

from polyshade.errors import DeviceError, InputError
from polyshade.gpu.shaders import GLSL_DIR
from polyshade.render.chunks import chunk_prepared
from polyshade.shading.modes import MODE_NAMES, MODES

SHADERS = GLSL_DIR / "opengl"
# the modes glsl/opengl/ draws: those lighting at a facet, a vertex or a pixel, as polyshade's
DRAWN = tuple(m for m in MODE_NAMES if MODES[m].light_at in ("facet", "vertex", "pixel"))


def _environment():
    os.environ.setdefault("LIBGL_ALWAYS_SOFTWARE", "1")
    os.environ.setdefault("EGL_PLATFORM", "surfaceless")


def available() -> str | None:
    """None where an OpenGL 4.5 context on EGL can be made, else one line saying why not."""
    try:
        import moderngl  # noqa: F401
    except ImportError:
        return "moderngl is not installed (pip install 'polyshade[bench]')"
    try:
        peer = GLPeer()
    except Exception as exc:  # noqa: BLE001 - the reason is reported, not raised
        return f"no OpenGL context on EGL: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
    peer.close()
    return None


def _source(name: str, defines: dict) -> str:
    """``#version 450 core``, the defines, then the model and the stage's file (OpenGL has no #include)."""
    head = "#version 450 core\n" + "".join(f"#define {k} {int(v)}\n" for k, v in sorted(defines.items()))
    return head + (SHADERS / "phong_model.glsl").read_text() + "\n" + (SHADERS / name).read_text()


class GLFrame:
    def __init__(self, color, gpu_ms, wall_ms, draw_ms, read_ms):
        self.color = color
        self.gpu_ms, self.wall_ms = gpu_ms, wall_ms
        self.submit_ms = draw_ms  # the draw up to glFinish: the readback starts after it
        self.readback_ms = read_ms
        self.timings = {"draw": draw_ms, "read": read_ms}
        self.chunks = 1


class GLScene:
    """A Prepared scene made ready in one context: program, buffers, framebuffer."""

    def __init__(self, ctx, prep):
        import moderngl

        p = prep
        mode = MODES[p.mode]
        if p.mode not in DRAWN:
            raise InputError(f"opengl peer: mode {p.mode!r} is not drawn ({', '.join(DRAWN)})")
        if p.lighting.name != "phong":
            raise InputError(f"opengl peer: lighting {p.lighting.name!r} is not drawn (the Phong model only)")
        if p.n_objects > 1:
            rows = np.c_[p.color, p.specular_color, p.ka, p.kd, p.ks, p.shininess, p.two_sided]
            if not (rows == rows[0]).all():
                raise InputError("opengl peer: objects with different materials or cull modes are not drawn")
        self.ctx, self.prep = ctx, p
        W, H = p.width, p.height
        two_sided = bool(p.two_sided[0]) if p.n_objects else False
        defines = {**mode.defines,  # LIGHT_AT_FACET, LIGHT_AT_VERTEX, LIGHT_AT_PIXEL: where the lighting runs
                   "TWO_SIDED": two_sided, "N_DIR": len(p.dir_to_light), "N_POINT": len(p.point_position)}
        vs, fs = _source("scene.vert", defines), _source("scene.frag", defines)
        if p.interpolation == "screen" and mode.weights:
            vs, fs = (re.sub(r"\bsmooth\b", "noperspective", s) for s in (vs, fs))
        try:
            self.program = ctx.program(vertex_shader=vs, fragment_shader=fs)
        except moderngl.Error as exc:
            raise DeviceError(f"opengl peer: the shaders did not compile: {str(exc).strip().splitlines()[-1]}") from None
        R4 = np.eye(4)
        R4[:3, :3] = p.view[:3, :3]
        uniforms = {
            "u_clip_from_eye": (p.projection @ R4).T.astype("f4").tobytes(),  # column by column
            "u_view": (*map(float, p.view_vector), 1.0 if p.orthographic else 0.0),
            "u_ambient": tuple(map(float, p.ambient)),
        }
        if p.n_objects:
            uniforms.update(u_Cd=tuple(map(float, p.color[0])), u_Cs=tuple(map(float, p.specular_color[0])),
                            u_coeffs=(float(p.ka[0]), float(p.kd[0]), float(p.ks[0]), float(p.shininess[0])))
        if len(p.dir_to_light):
            uniforms.update(u_dir_L=p.dir_to_light.astype("f4").tobytes(), u_dir_I=p.dir_intensity.astype("f4").tobytes())
        if len(p.point_position):
            uniforms.update(u_point_P=(p.point_position - p.eye).astype("f4").tobytes(),
                            u_point_I=p.point_intensity.astype("f4").tobytes(),
                            u_point_att=p.point_attenuation.astype("f4").tobytes())
        for name, value in uniforms.items():
            if name not in self.program:
                continue  # compiled out (e.g. the view vector of a mode that never needs it)
            if isinstance(value, bytes):
                self.program[name].write(value)
            else:
                self.program[name].value = value
        # the vertices in the order the faces first use them, as polyshade's backends number them
        v = chunk_prepared(p, 0, len(p.faces))
        pos = np.ascontiguousarray(v.positions - v.eye, dtype="f4")
        faces = np.ascontiguousarray(v.faces, dtype="u4")
        self.buffers = []

        def buf(a):
            b = ctx.buffer(a.tobytes() if a.size else b"\0" * 16)
            self.buffers.append(b)
            return b

        self.n_faces = len(faces)
        if mode.light_at == "facet":  # vertex pulling: the first corner reads the other two
            self._storage = [(buf(faces), 0), (buf(pos), 1)]
            self.vao = ctx.vertex_array(self.program, [])
        else:
            self._storage = []
            nrm = np.ascontiguousarray(v.normals, dtype="f4")
            # an attribute the program does not read (the normal of an unlit scene) is compiled out
            attributes = [(buf(a), "3f", name) for a, name in ((pos, "in_position"), (nrm, "in_normal"))
                          if name in self.program]
            self.vao = ctx.vertex_array(self.program, attributes, index_buffer=buf(faces), index_element_size=4)
        self.color = ctx.renderbuffer((W, H), components=4, dtype="f4")
        self.depth = ctx.depth_renderbuffer((W, H))
        self.fbo = ctx.framebuffer(color_attachments=[self.color], depth_attachment=self.depth)
        self.background = tuple(float(c) for c in p.background) + (1.0,)
        self.cull = not two_sided
        self._out = np.empty((H, W, 4), np.float32)
        self.allocated_bytes = sum(b.size for b in self.buffers) + W * H * (16 + 4)
        self._moderngl = moderngl

    def render(self) -> GLFrame:
        ctx, mgl = self.ctx, self._moderngl
        t0 = time.perf_counter()
        self.fbo.use()
        ctx.viewport = (0, 0, self.prep.width, self.prep.height)
        ctx.enable(mgl.DEPTH_TEST)
        ctx.depth_func = "<"  # the nearest wins; on equal depth the face drawn first, the lower index
        if self.cull:
            ctx.enable(mgl.CULL_FACE)
            ctx.cull_face, ctx.front_face = "back", "ccw"
        else:
            ctx.disable(mgl.CULL_FACE)
        ctx.provoking_vertex = mgl.FIRST_VERTEX_CONVENTION
        self.fbo.clear(*self.background, depth=1.0)
        for b, binding in self._storage:
            b.bind_to_storage_buffer(binding)
        if self.n_faces:
            self.vao.render(mgl.TRIANGLES, vertices=3 * self.n_faces)
        ctx.finish()
        t1 = time.perf_counter()
        self.fbo.read_into(self._out, components=4, dtype="f4")
        color = self._out[::-1, :, :3].copy()  # OpenGL's rows run bottom-up
        t2 = time.perf_counter()
        draw, read = 1e3 * (t1 - t0), 1e3 * (t2 - t1)
        return GLFrame(color, draw, draw + read, draw, read)

    def release(self):
        for obj in (self.fbo, self.color, self.depth, self.vao, self.program, *self.buffers):
            obj.release()


class GLPeer:
    """One headless OpenGL context; keeps the scenes it was given, like ``Renderer`` (``keep_scenes``)."""

    def __init__(self, keep_scenes: int = 1):
        _environment()
        import moderngl

        # the runtime libraries by soname (glvnd's), so that no -dev package is needed
        self.ctx = moderngl.create_standalone_context(backend="egl", require=450, libgl="libGL.so.1",
                                                      libegl="libEGL.so.1")
        self.renderer = self.ctx.info["GL_RENDERER"]
        self.version = self.ctx.info["GL_VERSION"]
        self.keep = keep_scenes
        self._scenes: dict = {}

    def upload(self, prep) -> GLScene:
        key = id(prep)
        hit = self._scenes.get(key)
        if hit is not None and hit[0] is prep:
            return hit[1]
        scene = GLScene(self.ctx, prep)
        self._scenes[key] = (prep, scene)
        while len(self._scenes) > self.keep:
            _, (_, old) = next(iter(self._scenes.items()))
            old.release()
            del self._scenes[next(iter(self._scenes))]
        return scene

    def render(self, prep) -> GLFrame:
        return self.upload(prep).render()

    def close(self):
        for _, scene in self._scenes.values():
            scene.release()
        self._scenes.clear()
        self.ctx.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def compare(gl_color: np.ndarray, frame, tolerance: float = 1e-3) -> dict:
    """How closely the peer's image matches polyshade's float Frame of the same scene.

    ``all``: the fraction of every pixel within ``tolerance`` in each channel;
    ``interior``: the same over interior pixels, those whose 3 x 3
    neighbourhood in polyshade's visibility buffer is one triangle (so that
    the two rasterizers' rules at an edge, which may give an edge pixel to
    the other triangle, do not count); ``worst``: the largest difference over
    the interior pixels; ``interior_pixels``: how many there are;
    ``covered``: the pixels polyshade covers.
    """
    a = np.asarray(frame.color, np.float32)
    b = np.asarray(gl_color, np.float32)
    diff = np.abs(a - b).max(axis=2)
    close = diff <= tolerance
    vis = np.asarray(frame.visibility)
    H, W = vis.shape
    interior = np.zeros_like(vis, bool)
    if H >= 3 and W >= 3:
        c = vis[1:-1, 1:-1]
        same = c >= 0
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                same &= vis[1 + dy : H - 1 + dy, 1 + dx : W - 1 + dx] == c
        interior[1:-1, 1:-1] = same
    n_int = int(interior.sum())
    return {
        "all": float(close.mean()) if close.size else 1.0,
        "interior": float(close[interior].mean()) if n_int else 1.0,
        "worst": float(diff[interior].max()) if n_int else 0.0,
        "interior_pixels": n_int,
        "covered": int((vis >= 0).sum()),
    }

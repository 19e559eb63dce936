"""The tile-binned rasterizer gives the atomic rasterizer's visibility keys bit for bit.

A visibility key is (float32 depth bits << 32) | (face << 2 | fan triangle):
equal keys mean the same triangle, the same piece of it and the same depth
in every pixel. The atomic rasterizer is itself held to the float64
reference and the hand-computed rules by the other raster tests (which run
over both rasterizers); here the two are compared on what stresses the
tiled one: random overlapping meshes with exact depth ties, real meshes,
triangles far larger than the image (guard band, near plane), slivers, tens
of thousands of tiny triangles in one tile (a list longer than one
segment), bands whose height is no multiple of the tile, chunks of faces,
and lists that overflow and grow.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from polyshade.scene.format import Camera, Image, Light, Material, Object, Scene
from objfiles import pixel_camera, write_obj

MESHES = Path(__file__).resolve().parent / "meshes"
MAT = Material(color=(0.8, 0.3, 0.2), ka=0.2, kd=0.7, ks=0.3, shininess=16.0)


def keys(renderer, scene, rasterizer, **kw):
    """(H, W) uint64 visibility keys of every band, as the backend left them."""
    renderer.render(scene, rasterizer=rasterizer, **kw)  # makes and warms the backend, grows its lists
    upload = {k: v for k, v in kw.items() if k != "mode"}
    backend = renderer.upload(scene, rasterizer=rasterizer, mode=kw.get("mode"), **upload)
    return np.concatenate([backend.run_band(b)[2] for b in range(len(backend.bands))])


def assert_same_keys(renderer, scene, min_covered=1, **kw):
    a = keys(renderer, scene, "atomic", **kw)
    t = keys(renderer, scene, "tiled", **kw)
    covered = int((a != np.uint64(0xFFFFFFFFFFFFFFFF)).sum())
    assert covered >= min_covered, f"only {covered} pixels covered: the scene tests little"
    diff = np.argwhere(a != t)
    assert len(diff) == 0, (f"{len(diff)} of {a.size} pixels differ; first at (row, col) {tuple(diff[0])}: "
                            f"atomic {int(a[tuple(diff[0])]):#x}, tiled {int(t[tuple(diff[0])]):#x}")
    return a


def mesh_scene(tmp_path, vertices, faces, width, height, camera=None, name="m.obj"):
    path = write_obj(tmp_path / name, vertices, faces)
    return Scene(
        image=Image(width=width, height=height),
        camera=camera or Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), fov_y=60.0, near=0.1, far=100.0),
        lights=[Light(type="directional", direction=(-0.3, -0.2, -1.0))],
        objects=[Object(mesh=path, cull="none", material=MAT)],
    )


def random_triangles(rng, n, centre_spread, size):
    c = rng.uniform(-centre_spread, centre_spread, (n, 1, 3))
    return (c + rng.normal(0.0, size, (n, 3, 3))).reshape(-1, 3)


@pytest.mark.parametrize("seed", [1, 2])
def test_random_overlapping_meshes_with_ties(renderer, tmp_path, seed):
    """Random triangles of every size, some crossing the near plane, a quarter repeated exactly (depth ties)."""
    rng = np.random.default_rng(seed)
    v = np.concatenate([random_triangles(rng, 300, 1.0, 0.05), random_triangles(rng, 60, 1.0, 0.6),
                        random_triangles(rng, 8, 1.0, 3.0)])
    n = len(v) // 3
    faces = np.arange(3 * n).reshape(-1, 3)
    dup = rng.choice(n, n // 4, replace=False)
    faces = np.concatenate([faces, faces[dup][:, [1, 2, 0]]])  # the same triangle again, later: ties
    faces = faces[rng.permutation(len(faces))]
    assert_same_keys(renderer, mesh_scene(tmp_path, v, faces, 173, 131), min_covered=5000, mode="flat")


@pytest.mark.parametrize("name", ["spot.obj", "teapot.obj"])
def test_real_meshes(renderer, name):
    scene = Scene.from_dict({"image": {"width": 320, "height": 240}, "object": [{"mesh": str(MESHES / name)}]},
                            source=name)
    assert_same_keys(renderer, scene, min_covered=10000, mode="gouraud")


def test_huge_triangles_guard_band_and_near_plane(renderer, tmp_path):
    """Triangles millions of pixels across (cut at the guard band) and through the near plane."""
    big = 1e5
    v = np.array([[-big, -big, -1.0], [big, -big, -1.2], [0.0, big, -0.8],        # far past the image
                  [-big, -big, -5.0], [big, 0.0, 2.9], [0.0, big, 2.5],           # through the near plane
                  [-3.0, -3.0, -0.5], [3.0, -3.0, -0.5], [-3.0, 3.0, -0.5],       # full-screen, coplanar pair
                  [3.0, -3.0, -0.5], [3.0, 3.0, -0.5], [-3.0, 3.0, -0.5]])
    faces = np.arange(len(v)).reshape(-1, 3)
    assert_same_keys(renderer, mesh_scene(tmp_path, v, faces, 150, 97), min_covered=150 * 97, mode="flat")


def test_slivers(renderer, tmp_path):
    """Needles one subpixel wide, along and across the rows, and fans of slivers sharing a vertex."""
    W, H = 96, 80
    rng = np.random.default_rng(5)
    tris = []
    for _ in range(120):
        a = rng.uniform(0, [W, H])
        d = rng.normal(0, 40, 2)
        tris.append([a, a + d, a + d + rng.normal(0, 0.02, 2)])
    centre = np.array([W / 2 + 0.25, H / 2 + 0.125])
    ang = np.linspace(0, 2 * np.pi, 181)
    for k in range(180):
        tris.append([centre, centre + 60 * np.array([np.cos(ang[k]), np.sin(ang[k])]),
                     centre + 60 * np.array([np.cos(ang[k + 1]), np.sin(ang[k + 1])])])
    tri = np.asarray(tris)
    z = rng.uniform(-5, 5, tri.shape[:2])
    v = np.stack([tri[..., 0], H - tri[..., 1], z], -1).reshape(-1, 3)
    faces = np.arange(len(v)).reshape(-1, 3)
    assert_same_keys(renderer, mesh_scene(tmp_path, v, faces, W, H, pixel_camera(W, H)), min_covered=2000,
                     mode="flat")


def test_many_tiny_triangles_in_one_tile(renderer, tmp_path):
    """80,000 triangles of 1-3 px in one 8 x 8 tile: its list takes two segments (atomicMin between them)."""
    W, H = 40, 24
    rng = np.random.default_rng(7)
    n = 80000
    a = rng.uniform(9.6, 14.4, (n, 1, 2))  # every vertex within pixels 8..15: the tile (1, 1)
    tri = a + rng.uniform(-1.5, 1.5, (n, 3, 2))
    z = np.repeat(rng.integers(-4, 4, (n, 1)).astype(np.float64) / 2, 3, axis=1)  # few depths: many ties
    v = np.stack([tri[..., 0], H - tri[..., 1], z], -1).reshape(-1, 3)
    faces = np.arange(len(v)).reshape(-1, 3)
    backend_keys = assert_same_keys(renderer, mesh_scene(tmp_path, v, faces, W, H, pixel_camera(W, H)),
                                    min_covered=30, mode="flat")
    b = renderer.upload(mesh_scene(tmp_path, v, faces, W, H, pixel_camera(W, H)), rasterizer="tiled", mode="flat")
    counters = b.chunk_list[0].tile_counters[0]
    assert counters["segments"] >= 2 and counters["entries"] > 32768, "the list should need several segments"
    assert backend_keys.size == W * H


def test_bands_and_chunks(renderer, tmp_path):
    """Bands of 13 rows (no multiple of 8) and chunks of 50 faces: every band bins every chunk again."""
    rng = np.random.default_rng(3)
    v = np.concatenate([random_triangles(rng, 200, 1.0, 0.08), random_triangles(rng, 20, 1.0, 0.8)])
    faces = np.arange(len(v)).reshape(-1, 3)
    faces = np.concatenate([faces, faces[:40][:, [2, 0, 1]]])  # ties across chunks
    scene = mesh_scene(tmp_path, v, faces, 90, 70)
    assert_same_keys(renderer, scene, min_covered=2000, mode="flat", max_band_rows=13, max_chunk_faces=50)


def test_lists_grow(renderer, tmp_path):
    """Thirty full-screen triangles: 30 entries a tile, past the entry list's first room; it grows."""
    W, H = 256, 256
    v, z = [], np.linspace(-3, 3, 30)
    for k in range(30):
        v += [[-10.0, -10.0, z[k]], [2 * W + 10.0, -10.0, z[(k + 7) % 30]], [-10.0, 2 * H + 10.0, z[(k + 3) % 30]]]
    faces = np.arange(len(v)).reshape(-1, 3)
    scene = mesh_scene(tmp_path, np.array(v), faces, W, H, pixel_camera(W, H))
    assert_same_keys(renderer, scene, min_covered=W * H, mode="flat")
    ch = renderer.upload(scene, rasterizer="tiled", mode="flat").chunk_list[0]
    assert ch.entry_capacity >= 30 * (W // 8) * (H // 8)


@pytest.mark.parametrize("mode", ["flat", "gouraud", "phong"])
def test_colours_equal_every_mode(renderer, mode):
    """The shade passes see the same keys, so the images are the same bits."""
    scene = Scene.from_dict({"image": {"width": 128, "height": 96}, "object": [{"mesh": str(MESHES / "spot.obj")}]},
                            source="spot.obj")
    a = renderer.render(scene, mode=mode, rasterizer="atomic")
    t = renderer.render(scene, mode=mode, rasterizer="tiled")
    assert np.array_equal(a.visibility, t.visibility) and (a.visibility >= 0).sum() > 1000
    assert np.array_equal(a.color, t.color)


def test_edges_through_pixel_centres(renderer, tmp_path):
    """A mesh of quads whose vertices are pixel centres: every edge's pixels go by the top-left rule."""
    W, H = 61, 47
    rng = np.random.default_rng(11)
    xs, ys = np.arange(0, W + 6, 5) + 0.5, np.arange(0, H + 4, 3) + 0.5
    gx, gy = np.meshgrid(xs, ys)
    z = rng.uniform(-2, 2, gx.shape)
    v = np.stack([gx.ravel(), H - gy.ravel(), z.ravel()], -1)
    nx = len(xs)
    faces = []
    for j in range(len(ys) - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i
            faces += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    scene = mesh_scene(tmp_path, v, np.array(faces), W, H, pixel_camera(W, H))
    assert_same_keys(renderer, scene, min_covered=W * H - W - H, mode="flat")


@pytest.mark.parametrize("struct, dtype", [("SmallTri", "SMALL_TRI"), ("TileCounters", "TILE_COUNTERS")])
def test_tile_structs_agree_with_the_host(struct, dtype):
    """host/gpu/layouts.py mirrors glsl/tiles/tiles.glsl byte for byte (offsets from the compiler's SPIR-V)."""
    import re

    from test_layouts import spirv_text

    from polyshade.gpu import layouts as L

    text = spirv_text("tiles/bin_small.comp")
    d = getattr(L, dtype)
    # the struct as laid out in its buffer: the copy of it whose members carry Offset decorations
    found = []
    for sid in re.findall(rf"Name (\d+)\s+\"{struct}\"", text):
        names = dict(re.findall(rf"MemberName {sid}\({struct}\) (\d+)\s+\"(\w+)\"", text))
        offsets = dict(re.findall(rf"MemberDecorate {sid}\({struct}\) (\d+) Offset (\d+)", text))
        if offsets:
            found.append({names[i]: int(offsets[i]) for i in names})
    assert found and all(f == {name: d.fields[name][1] for name in d.names} for f in found)
    assert L.TILE_COUNTERS_CLEARED == L.TILE_COUNTERS.fields["small_capacity"][1]


def _cli(*args):
    import os
    import subprocess
    import sys

    env = dict(os.environ, POLYSHADE_VALIDATION="1")
    return subprocess.run([sys.executable, "-m", "polyshade", *args], capture_output=True, text=True, env=env,
                          timeout=600)


def test_command_line_and_scene_key(tmp_path):
    """--rasterizer and [render] rasterizer choose it; the PNGs are the same; a bad value is one line, exit 2."""
    from PIL import Image as PILImage

    scene = tmp_path / "s.toml"
    scene.write_text(f'[image]\nwidth = 64\nheight = 48\n[[object]]\nmesh = "{MESHES / "teapot.obj"}"\n'
                     '[render]\nrasterizer = "tiled"\n')
    a, t = tmp_path / "a.png", tmp_path / "t.png"
    r = _cli("render", str(scene), "--rasterizer", "atomic", "-o", str(a))
    assert r.returncode == 0, r.stderr
    r = _cli("render", str(scene), "-o", str(t))  # the scene's own key: tiled
    assert r.returncode == 0, r.stderr
    ia, it = np.asarray(PILImage.open(a)), np.asarray(PILImage.open(t))
    assert (ia != ia[0, 0]).any(axis=-1).sum() > 300 and np.array_equal(ia, it)
    r = _cli("render", str(scene), "--rasterizer", "fast", "-o", str(tmp_path / "x.png"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--rasterizer" in r.stderr
    scene.write_text('[render]\nrasterizer = "bogus"\n')
    r = _cli("render", str(scene), "-o", str(tmp_path / "y.png"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "render.rasterizer" in r.stderr

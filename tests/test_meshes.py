"""Mesh files and primitives: file order, fans, file normals, bad files."""

import numpy as np
import pytest
import trimesh

from polyshade.errors import InputError
from polyshade.scene.meshes import PRIMITIVES, fan_triangulate, load_mesh, plane, primitive_mesh
from polyshade.scene.normals import vertex_normals

# A square in z = 0 whose stored normals tilt away from the computed +z, so a
# loader that recomputes normals instead of reading them is caught.
OBJ_WITH_NORMALS = """\
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vn 0.6 0 0.8
vn 0 0.6 0.8
vn -0.6 0 0.8
vn 0 -0.6 0.8
f 1//1 2//2 3//3
f 1//1 3//3 4//4
"""


def test_obj_file_normals_are_read(tmp_path):
    path = tmp_path / "n.obj"
    path.write_text(OBJ_WITH_NORMALS)
    v, f, n = load_mesh(path)
    np.testing.assert_array_equal(v, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3]])
    np.testing.assert_allclose(n, [[0.6, 0, 0.8], [0, 0.6, 0.8], [-0.6, 0, 0.8], [0, -0.6, 0.8]])
    # what the normals would be if computed: all +z, so the check above means something
    np.testing.assert_allclose(vertex_normals(v, f), [[0, 0, 1]] * 4)


def test_obj_without_normals_has_none(tmp_path):
    path = tmp_path / "plain.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    v, f, n = load_mesh(path)
    assert n is None
    assert v.dtype == np.float64 and f.dtype == np.int64


POLY_VERTICES = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [0, 1, 1], [2, 0, 0]]
# a triangle, a quad and a pentagon, in that order; fans (a,b,c),(a,c,d),(a,d,e)
POLYGONS = [[0, 1, 4], [0, 3, 5, 4], [0, 1, 6, 2, 3]]
FANS = [[0, 1, 4], [0, 3, 5], [0, 5, 4], [0, 1, 6], [0, 6, 2], [0, 2, 3]]


def test_fan_triangulate_keeps_polygon_order():
    np.testing.assert_array_equal(fan_triangulate(POLYGONS), FANS)
    np.testing.assert_array_equal(fan_triangulate(np.array([[0, 1, 2, 3], [4, 5, 6, 7]])),
                                  [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])


def write_off(path):
    lines = ["OFF", f"{len(POLY_VERTICES)} {len(POLYGONS)} 0"]
    lines += [" ".join(map(str, p)) for p in POLY_VERTICES]
    lines += [" ".join(map(str, [len(p)] + p)) for p in POLYGONS]
    path.write_text("\n".join(lines) + "\n")


def write_ply(path, polygons=POLYGONS):
    header = ["ply", "format ascii 1.0", f"element vertex {len(POLY_VERTICES)}",
              "property float x", "property float y", "property float z",
              f"element face {len(polygons)}", "property list uchar int vertex_indices", "end_header"]
    body = [" ".join(map(str, p)) for p in POLY_VERTICES] + [" ".join(map(str, [len(p)] + p)) for p in polygons]
    path.write_text("\n".join(header + body) + "\n")


@pytest.mark.parametrize("writer, name", [(write_off, "p.off"), (write_ply, "p.ply")])
def test_polygons_become_fans_in_file_order(tmp_path, writer, name):
    writer(tmp_path / name)
    v, f, _ = load_mesh(tmp_path / name)
    np.testing.assert_array_equal(v, POLY_VERTICES)
    np.testing.assert_array_equal(f, FANS)


def test_ply_all_quads_in_order(tmp_path):
    write_ply(tmp_path / "q.ply", [[0, 1, 2, 3], [0, 3, 5, 4]])
    _, f, _ = load_mesh(tmp_path / "q.ply")
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3], [0, 3, 5], [0, 5, 4]])


def test_obj_polygons_keep_order(tmp_path):
    # trimesh splits an OBJ quad (a,b,c,d) into (a,b,c),(c,d,a): the same
    # triangles as the fan, same winding, one corner rotated
    path = tmp_path / "p.obj"
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in POLY_VERTICES)
                    + "".join("f " + " ".join(str(i + 1) for i in p) + "\n" for p in POLYGONS))
    v, f, _ = load_mesh(path)
    np.testing.assert_array_equal(v, POLY_VERTICES)
    for got, want in zip(f.tolist(), FANS):
        rotations = [want[k:] + want[:k] for k in range(3)]
        assert got in rotations
    assert len(f) == len(FANS)


def test_stl_and_glb_round_trip(tmp_path):
    box = trimesh.creation.box(extents=[1, 2, 3])
    box.export(tmp_path / "b.stl")
    v, f, _ = load_mesh(tmp_path / "b.stl")
    assert f.shape == (12, 3)
    np.testing.assert_allclose(np.ptp(v, axis=0), [1, 2, 3])
    box.export(tmp_path / "b.glb")
    v, f, _ = load_mesh(tmp_path / "b.glb")
    assert f.shape == (12, 3)
    np.testing.assert_allclose(np.ptp(v, axis=0), [1, 2, 3], atol=1e-6)


def test_glb_scene_is_concatenated_with_node_transforms(tmp_path):
    tri = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]], process=False)
    scene = trimesh.Scene()
    scene.add_geometry(tri, node_name="a", geom_name="t")
    moved = np.eye(4)
    moved[:3, 3] = [10, 0, 0]
    scene.add_geometry(tri, node_name="b", geom_name="t", transform=moved)
    scene.export(tmp_path / "two.glb")
    v, f, _ = load_mesh(tmp_path / "two.glb")
    assert f.shape == (2, 3) and v.shape == (6, 3)
    # one copy at the origin, the other moved 10 along x (order of nodes is trimesh's)
    xs = sorted(v[:, 0].tolist())
    np.testing.assert_allclose(xs, [0, 0, 1, 10, 10, 11], atol=1e-6)
    assert np.all(f < 6)


@pytest.mark.parametrize(
    "name, text, needle",
    [
        ("empty.obj", "", "no faces"),
        ("points.obj", "v 0 0 0\nv 1 0 0\n", "no faces"),
        ("nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "vertex 1"),
        ("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", "vertex 2"),
        ("bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nthis is not ply\n", "cannot read"),
        ("bad.glb", "glTF garbage", "cannot read"),
        ("model.xyz", "0 0 0\n", "unsupported format"),
    ],
)
def test_bad_files_name_the_object(tmp_path, name, text, needle):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError) as info:
        load_mesh(path, "scene.toml: object[3]")
    message = str(info.value)
    assert message.startswith("scene.toml: object[3].mesh: ")
    assert needle in message
    assert "\n" not in message


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match=r"^object\[0\]\.mesh: file not found"):
        load_mesh(tmp_path / "nope.obj", "object[0]")


def test_plane_is_the_contract_square():
    v, f = plane(3.0)
    np.testing.assert_array_equal(v, [[-1.5, -1.5, 0], [1.5, -1.5, 0], [1.5, 1.5, 0], [-1.5, 1.5, 0]])
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3]])
    v, f, n = primitive_mesh("plane")
    assert n is None and np.max(v) == 1.0
    # facing +z: counter-clockwise seen from +z
    assert np.cross(v[1] - v[0], v[2] - v[0])[2] > 0


def test_primitive_defaults():
    # icosphere(3): 20 * 4**3 faces, radius 1
    v, f, _ = primitive_mesh("icosphere")
    assert f.shape == (1280, 3)
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0)
    v, f, _ = primitive_mesh("uv_sphere")
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0)
    # box(1,1,1): 12 triangles spanning -0.5..0.5
    v, f, _ = primitive_mesh("box")
    assert f.shape == (12, 3)
    np.testing.assert_allclose(v.min(axis=0), -0.5)
    np.testing.assert_allclose(v.max(axis=0), 0.5)
    # cylinder(1, 2, 32)
    v, f, _ = primitive_mesh("cylinder")
    np.testing.assert_allclose([v[:, 2].min(), v[:, 2].max()], [-1, 1])
    np.testing.assert_allclose(np.max(np.linalg.norm(v[:, :2], axis=1)), 1.0)
    # torus(1, 0.25, 32, 16): 32 * 16 quads
    v, f, _ = primitive_mesh("torus")
    assert f.shape == (2 * 32 * 16, 3)
    r = np.linalg.norm(v[:, :2], axis=1)
    np.testing.assert_allclose([r.min(), r.max()], [0.75, 1.25], atol=1e-12)


def test_primitive_parameters():
    _, f, _ = primitive_mesh("icosphere", {"subdivisions": 1, "radius": 2})
    assert f.shape == (80, 3)
    v, _, _ = primitive_mesh("box", {"extents": [2, 4, 6]})
    np.testing.assert_allclose(v.max(axis=0), [1, 2, 3])
    _, f, _ = primitive_mesh("torus", {"major_sections": 8, "minor_sections": 4})
    assert f.shape == (2 * 8 * 4, 3)


def test_primitives_face_outwards():
    for name in PRIMITIVES:
        if name == "plane":
            continue
        v, f, _ = primitive_mesh(name)
        p = v[f]
        cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        # signed volume > 0 means the faces wind counter-clockwise seen from outside
        assert np.sum(np.einsum("ij,ij->i", p[:, 0], cross)) > 0, name


def test_unknown_primitive_and_parameter():
    with pytest.raises(InputError, match=r"^object\[1\]\.primitive: "):
        primitive_mesh("teapot", where="object[1]")
    with pytest.raises(InputError, match=r"^object\[1\]\.sections: "):
        primitive_mesh("icosphere", {"sections": 3}, where="object[1]")

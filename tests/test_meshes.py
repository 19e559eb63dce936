"""Mesh files and primitives: file order, fans, file normals, bad files."""

import struct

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
    # the same triangles as the fan, same winding, in order (up to a rotation
    # of each triangle; test_obj_polygons_are_in_order_fans asks for the fan exactly)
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


# ---------------------------------------------------------------- polyshade's own OBJ / PLY / OFF readers

PNG_HEADER = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x01\x00\x00\x00\x01\x08\x02\x00\x00\x00\x90wS\xde"


def read_error(path, where="scene.toml: object[2]"):
    """The one-line InputError message load_mesh gives for ``path``."""
    with pytest.raises(InputError) as info:
        load_mesh(path, where)
    message = str(info.value)
    assert message.startswith(where + ".mesh: ")
    assert "\n" not in message
    return message


def ply_header(fmt, *lines):
    return ("\n".join(["ply", f"format {fmt} 1.0", *lines, "end_header"]) + "\n").encode()


def endian_name(e):
    return "binary_little_endian" if e == "<" else "binary_big_endian"


def ply_with_skipped_parts(e):
    """A binary PLY whose rows differ in size, with properties and elements to skip around x y z, normals, faces."""
    head = ply_header(
        endian_name(e),
        "comment elements and properties polyshade does not read, before, between and after",
        "element info 1", "property list uchar ushort junk", "property double stamp",
        "element vertex 4", "property short x", "property float y", "property double z",
        "property list uchar int extra", "property uchar red", "property float nx", "property float ny",
        "property float nz",
        "element face 2", "property uchar flags", "property list uchar uint vertex_indices",
        "property list uchar float texcoord", "property int tag",
        "element trailer 2", "property float w",
    )
    body = struct.pack(e + "B3Hd", 3, 1, 2, 3, 7.5)
    for x, y, z, red, n, extra in [(0, 0.0, 0.0, 255, (0, 0, 1), []), (2, 0.0, 0.0, 10, (0, 0, 1), [9]),
                                   (2, 1.5, 0.0, 20, (0, 1, 0), [9, 9]), (-1, 1.5, 0.25, 30, (1, 0, 0), [])]:
        body += (struct.pack(e + "hfdB", x, y, z, len(extra)) + struct.pack(e + f"{len(extra)}i", *extra)
                 + struct.pack(e + "B3f", red, *n))
    for flags, poly, tag in [(1, [0, 1, 2], 7), (0, [3, 0, 2, 1], 8)]:
        uv = [0.5] * (2 * len(poly))
        body += (struct.pack(e + "BB", flags, len(poly)) + struct.pack(e + f"{len(poly)}I", *poly)
                 + struct.pack(e + "B", len(uv)) + struct.pack(e + f"{len(uv)}f", *uv) + struct.pack(e + "i", tag))
    body += struct.pack(e + "2f", 1.0, 2.0)
    return head + body


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("e", ["<", ">"])
def test_binary_ply_skips_what_it_does_not_read(tmp_path, e):
    path = tmp_path / "skip.ply"
    path.write_bytes(ply_with_skipped_parts(e))
    v, f, n = load_mesh(path)
    np.testing.assert_array_equal(v, [[0, 0, 0], [2, 0, 0], [2, 1.5, 0], [-1, 1.5, 0.25]])
    np.testing.assert_array_equal(n, [[0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0]])
    # the triangle, then the quad (3, 0, 2, 1) as the fan (3, 0, 2), (3, 2, 1)
    np.testing.assert_array_equal(f, [[0, 1, 2], [3, 0, 2], [3, 2, 1]])
    assert v.dtype == np.float64 and f.dtype == np.int64 and n.dtype == np.float64


def ply_quads(e):
    """A binary PLY whose rows all have the same size: read as one table."""
    head = ply_header(endian_name(e), "element vertex 6", "property float x", "property float y", "property float z",
                      "property uchar alpha", "element face 2", "property list uchar int vertex_indices",
                      "property int tag")
    rows = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1)]
    body = b"".join(struct.pack(e + "3fB", *r, 200) for r in rows)
    body += struct.pack(e + "B4ii", 4, 0, 1, 2, 3, -5) + struct.pack(e + "B4ii", 4, 4, 5, 1, 0, 6)
    return head + body


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("e", ["<", ">"])
def test_binary_ply_of_equal_rows(tmp_path, e):
    path = tmp_path / "quads.ply"
    path.write_bytes(ply_quads(e))
    v, f, n = load_mesh(path)
    np.testing.assert_array_equal(v, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1]])
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3], [4, 5, 1], [4, 1, 0]])
    assert n is None


STRIP_VERTICES = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 2, 0], [1, 2, 0]]
# row 0: strips 0 1 2 3 4 | 4 3 5 | 5 5 2 4; row 1: 1 3 2 (a row's end ends its strip)
STRIP_ROWS = [[0, 1, 2, 3, 4, -1, 4, 3, 5, -1, 5, 5, 2, 4], [1, 3, 2]]
# 0 1 2 3 4 -> (0,1,2), (2,1,3) swapped, (2,3,4); 4 3 5 -> (4,3,5);
# 5 5 2 4 -> (5,5,2) repeats an index: dropped, then (2,5,4) swapped; 1 3 2 -> (1,3,2)
STRIP_TRIANGLES = [[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5], [2, 5, 4], [1, 3, 2]]


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_ply_tristrips_with_restarts(tmp_path, fmt):
    head = ply_header(fmt, "element vertex 6", "property float x", "property float y", "property float z",
                      f"element tristrips {len(STRIP_ROWS)}", "property list int int vertex_indices")
    if fmt == "ascii":
        body = "".join(" ".join(map(str, p)) + "\n" for p in STRIP_VERTICES)
        body += "".join(" ".join(map(str, [len(r)] + r)) + "\n" for r in STRIP_ROWS)
        data = head + body.encode()
    else:
        data = head + b"".join(struct.pack("<3f", *p) for p in STRIP_VERTICES)
        data += b"".join(struct.pack(f"<i{len(r)}i", len(r), *r) for r in STRIP_ROWS)
    (tmp_path / "strips.ply").write_bytes(data)
    v, f, _ = load_mesh(tmp_path / "strips.ply")
    np.testing.assert_array_equal(v, STRIP_VERTICES)
    np.testing.assert_array_equal(f, STRIP_TRIANGLES)
    # every strip triangle of this flat sheet faces +z, as the first one does
    p = v[f]
    assert np.all(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("make, cut, needle", [
    (ply_quads, 30, "'face'"),              # inside the rows of equal size
    (ply_quads, 60, "'vertex'"),            # inside the vertex table
    (ply_with_skipped_parts, 12, "'face'"),  # inside rows of different sizes
])
def test_truncated_binary_ply(tmp_path, make, cut, needle):
    data = make("<")
    (tmp_path / "cut.ply").write_bytes(data[:-cut])
    message = read_error(tmp_path / "cut.ply")
    assert "cannot read" in message and "truncated" in message and needle in message
    assert "IndexError" not in message


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("lines, needle", [
    (["element vertex 4", "property float x", "property float y", "property float z", "end_header",
      "0 0 0", "1 0 0", "0 1 0"], "4 'vertex' rows"),
    (["element vertex 3", "property float x", "property float y", "property float z",
      "element face 1", "property list uchar int vertex_indices", "end_header",
      "0 0 0", "1 0 0", "0 1 0", "4 0 1 2"], "line 13: too few values"),
    (["element vertex 3", "property float x", "property float y", "property float z",
      "element face 1", "property list uchar int vertex_indices", "end_header",
      "0 0 0", "1 0 0", "0 1 0", "3 0 1 3"], "face 0: vertex index 3 is out of range"),
    (["element vertex 1", "property float x", "end_header", "0"], "no property y"),
    (["element vertex 1", "property quad x", "end_header", "0"], "line 4: cannot read the property"),
    (["element vertex 1", "property float x"], "no 'end_header'"),
])
def test_ply_header_that_lies(tmp_path, lines, needle):
    (tmp_path / "lies.ply").write_text("\n".join(["ply", "format ascii 1.0", *lines]) + "\n")
    message = read_error(tmp_path / "lies.ply")
    assert "cannot read" in message and needle in message


def test_ascii_ply_vertex_index_and_declared_float(tmp_path):
    # `vertex_index` is read like `vertex_indices`; x declared float holds float32(0.1), as a binary file would
    (tmp_path / "a.ply").write_text("\n".join([
        "ply", "format ascii 1.0", "element vertex 3", "property float x", "property double y", "property int z",
        "element face 1", "property list uchar int vertex_index", "end_header",
        "0.1 0.1 0", "1 0 0", "0 1 5", "3 2 1 0 255 255 255"]) + "\n")
    v, f, _ = load_mesh(tmp_path / "a.ply")
    assert v[0, 0] == float(np.float32(0.1)) != 0.1
    assert v[0, 1] == 0.1
    np.testing.assert_array_equal(v[1:], [[1, 0, 0], [0, 1, 5]])
    np.testing.assert_array_equal(f, [[2, 1, 0]])


OBJ_RELATIVE = """\
v 0 0 0
v 1 0 0
v 0 1 0
vn 0 0 1
f -3//-1 -2//-1 -1//-1
v 1 1 0
vn 0 0.6 0.8
f -3//1 -1//-1 -2//-1
"""


@pytest.mark.filterwarnings("error")
def test_obj_negative_indices_and_split_normals(tmp_path):
    # negative indices count back from the lines above the face: -1 is
    # vertex 3 in the first face, vertex 4 in the second. Position 3 (0, 1, 0)
    # is used with normal 1 and then normal 2: it is split, the second pair
    # appended as vertex 5 (index 4).
    (tmp_path / "rel.obj").write_text(OBJ_RELATIVE)
    v, f, n = load_mesh(tmp_path / "rel.obj")
    np.testing.assert_array_equal(v, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 1, 0]])
    np.testing.assert_array_equal(f, [[0, 1, 2], [1, 3, 4]])
    np.testing.assert_array_equal(n, [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0.6, 0.8], [0, 0.6, 0.8]])


def test_obj_unused_position_gets_a_zero_normal_and_mixed_corners_none(tmp_path):
    (tmp_path / "u.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nvn 0 0 1\nf 1//1 2//1 3//1\n")
    v, f, n = load_mesh(tmp_path / "u.obj")
    assert v.shape == (4, 3)
    np.testing.assert_array_equal(n, [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, 0]])
    # one corner without a normal: the file's normals are not usable
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2 3//1\n")
    v, f, n = load_mesh(tmp_path / "m.obj")
    assert n is None
    np.testing.assert_array_equal(f, [[0, 1, 2]])


OBJ_MANY_STATEMENTS = """\
# exported by hand
mtllib m.mtl
o first
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
g side
usemtl red
s 1
f 1/1 2/2 \\
  3/1 4/2
o second
v 0 0 1
v 1 0 1
v 0 1 1
usemtl blue
s off
f 5 6 7   # a comment after a face
l 1 2
f 1 2 9
"""


def test_obj_statements_skipped_quads_fanned_objects_concatenated(tmp_path):
    text = OBJ_MANY_STATEMENTS.replace("f 1 2 9\n", "")
    (tmp_path / "s.obj").write_text(text)
    v, f, n = load_mesh(tmp_path / "s.obj")
    np.testing.assert_array_equal(v, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1]])
    # the quad (joined across the backslash) as the fan (1, 2, 3), (1, 3, 4); then object two
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3], [4, 5, 6]])
    assert n is None
    # line numbers still count the physical lines after a continuation
    (tmp_path / "bad.obj").write_text(OBJ_MANY_STATEMENTS)
    message = read_error(tmp_path / "bad.obj")
    assert "line 23:" in message and "out of range" in message


def test_obj_polygons_are_in_order_fans(tmp_path):
    path = tmp_path / "p.obj"
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in POLY_VERTICES)
                    + "".join("f " + " ".join(str(i + 1) for i in p) + "\n" for p in POLYGONS))
    _, f, _ = load_mesh(path)
    np.testing.assert_array_equal(f, FANS)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("face, needle", [
    ("f 0 1 2", "line 6: v index 0"),
    ("f 1 2 4", "line 6: v index 4 is out of range"),
    ("f -4 1 2", "line 6: v index -4 is out of range"),
    ("f 1//1 2//1 3//1", "line 6: vn index 1 is out of range"),
    ("f 1 2 x", "line 6: 'x' is not"),
    ("f 1/2/3/4 1 2", "line 6: '1/2/3/4' is not a face corner"),
])
def test_obj_bad_face_names_its_line(tmp_path, face, needle):
    (tmp_path / "bad.obj").write_text(f"v 0 0 0\nv 1 0 0\nv 0 1 0\n\n# a comment\n{face}\n")
    message = read_error(tmp_path / "bad.obj")
    assert "cannot read" in message and needle in message


def test_obj_bad_vertex_names_its_line(tmp_path):
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n")
    assert "line 2: 'v' needs 3 numbers" in read_error(tmp_path / "bad.obj")
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 one 0\nf 1 2 3\n")
    assert "line 3: 'one' is not a number" in read_error(tmp_path / "bad.obj")


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("name, needle", [("png.ply", "not a PLY file"), ("png.obj", "not an OBJ file"),
                                          ("png.off", "not an OFF file"), ("png.stl", "not an STL file")])
def test_png_renamed_is_refused_in_one_line(tmp_path, name, needle):
    (tmp_path / name).write_bytes(PNG_HEADER)
    message = read_error(tmp_path / name)
    assert "cannot read" in message and needle in message
    # the signature alone (no NUL bytes after it) is refused too
    (tmp_path / name).write_bytes(PNG_HEADER[:8])
    assert needle in read_error(tmp_path / name)


def test_off_variants(tmp_path):
    (tmp_path / "n.off").write_text(
        "NOFF\n# a comment line\n4 2 0\n"
        "0 0 0  0 0 1\n1 0 0  0 0 1   # a trailing comment\n1 1 0  0 1 0\n0 1 0  1 0 0\n"
        "3 0 1 2  255 0 0\n4 0 1 2 3\n")
    v, f, n = load_mesh(tmp_path / "n.off")
    np.testing.assert_array_equal(v, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 1, 2], [0, 2, 3]])
    np.testing.assert_array_equal(n, [[0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0]])
    # colours after the vertex and face columns are ignored; counts may follow the keyword
    (tmp_path / "c.off").write_text("COFF 3 1 0\n0 0 0 255 0 0 255\n2 0 0 0 255 0 255\n0 3 0 0 0 255 255\n"
                                    "3 2 1 0 0.5 0.5 0.5\n")
    v, f, n = load_mesh(tmp_path / "c.off")
    np.testing.assert_array_equal(v, [[0, 0, 0], [2, 0, 0], [0, 3, 0]])
    np.testing.assert_array_equal(f, [[2, 1, 0]])
    assert n is None


@pytest.mark.parametrize("text, needle", [
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n", "declares 3 vertices and 1 faces but 2 lines"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "line 6: vertex index 3 is out of range"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "line 6: a face"),
    ("OFX\n3 1 0\n", "not an OFF file"),
])
def test_bad_off_files(tmp_path, text, needle):
    (tmp_path / "bad.off").write_text(text)
    assert needle in read_error(tmp_path / "bad.off")


def test_glb_stored_normals_follow_the_node_transform(tmp_path):
    tri = trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]],
                          vertex_normals=[[0.6, 0, 0.8]] * 3, process=False)
    scene = trimesh.Scene()
    m = np.diag([2.0, 1.0, 1.0, 1.0])
    m[:3, 3] = [0, 0, 5]
    scene.add_geometry(tri, node_name="a", geom_name="t", transform=m)
    scene.export(tmp_path / "n.glb", include_normals=True)
    v, f, n = load_mesh(tmp_path / "n.glb")
    np.testing.assert_allclose(v, [[0, 0, 5], [2, 0, 5], [0, 1, 5]], atol=1e-6)
    # inverse transpose of diag(2, 1, 1): (0.6, 0, 0.8) -> (0.3, 0, 0.8), made unit
    np.testing.assert_allclose(n, [np.array([0.3, 0, 0.8]) / np.sqrt(0.73)] * 3, atol=1e-6)
    # a GLB without a NORMAL accessor has no file normals
    trimesh.Trimesh(vertices=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]], process=False).export(
        tmp_path / "plain.glb")
    assert load_mesh(tmp_path / "plain.glb")[2] is None


def test_obj_with_many_interleaved_lines(tmp_path):
    # thousands of `v` lines each followed by `vt` and a comment: the readers' paths for many runs of lines
    count = 6000
    lines = []
    for i in range(count):
        lines += [f"v {i} {2 * i} -{i}.5", f"vt 0.{i} 0", f"# vertex {i}"]
    lines += [f"f {i + 1} {i + 2} {i + 3}" for i in range(0, count - 2, 3)]
    (tmp_path / "many.obj").write_text("\n".join(lines) + "\n")
    v, f, n = load_mesh(tmp_path / "many.obj")
    i = np.arange(count)
    np.testing.assert_array_equal(v, np.stack([i, 2 * i, -(i + 0.5)], axis=1))
    np.testing.assert_array_equal(f, np.arange(count).reshape(-1, 3))
    assert n is None

"""Vertex normals against hand-computed values (docs/scene-format.md, "Vertex normals")."""

import numpy as np
import pytest

from polyshade.scene.normals import unit_rows, vertex_normals

# Two triangles sharing the origin (vertex 0):
#   A = (0, (2,0,0), (2,2,0)): normal +z, area 2, angle 45 degrees at the origin
#   B = (0, (0,1,0), (0,0,1)): normal +x, area 1/2, angle 90 degrees at the origin
FAN_V = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
FAN_F = np.array([[0, 1, 2], [0, 3, 4]])


@pytest.mark.parametrize(
    "method, expected",
    [
        ("average", np.array([1, 0, 1]) / np.sqrt(2)),  # (x + z) / |x + z|
        ("area", np.array([1, 0, 4]) / np.sqrt(17)),  # (0.5 x + 2 z) normalized
        ("angle", np.array([2, 0, 1]) / np.sqrt(5)),  # (pi/2 x + pi/4 z) normalized
    ],
)
def test_shared_vertex_by_method(method, expected):
    n = vertex_normals(FAN_V, FAN_F, method)
    np.testing.assert_allclose(n[0], expected, atol=1e-15)
    # vertices of one facet only take that facet's normal
    np.testing.assert_allclose(n[1:3], [[0, 0, 1]] * 2, atol=1e-15)
    np.testing.assert_allclose(n[3:5], [[1, 0, 0]] * 2, atol=1e-15)


def cube():
    """Unit cube, outward CCW; at the origin the x=0 face has both of its
    triangles (its diagonal runs through the origin), the y=0 and z=0 faces one each."""
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
    idx = {tuple(p): i for i, p in enumerate(v.astype(int).tolist())}
    def q(a, b, c, d, diag_ac=True):
        a, b, c, d = (idx[p] for p in (a, b, c, d))
        return [[a, b, c], [a, c, d]] if diag_ac else [[a, b, d], [b, c, d]]
    faces = (
        q((0, 0, 0), (0, 0, 1), (0, 1, 1), (0, 1, 0))  # x = 0, outward -x, diagonal through origin
        + q((1, 0, 0), (1, 1, 0), (1, 1, 1), (1, 0, 1))  # x = 1
        + q((0, 0, 0), (1, 0, 0), (1, 0, 1), (0, 0, 1), diag_ac=False)  # y = 0, -y
        + q((0, 1, 0), (0, 1, 1), (1, 1, 1), (1, 1, 0))  # y = 1
        + q((0, 0, 0), (0, 1, 0), (1, 1, 0), (1, 0, 0), diag_ac=False)  # z = 0, -z
        + q((0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))  # z = 1
    )
    return v, np.array(faces)


def test_cube_faces_are_outward():
    v, f = cube()
    p = v[f]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    centre_out = p.mean(axis=1) - 0.5
    assert np.all(np.sum(cross * centre_out, axis=1) > 0)


def test_cube_corner_weights():
    v, f = cube()
    origin = 0
    # average: 2 triangles of the x face, 1 of y, 1 of z -> (-2, -1, -1) / sqrt(6)
    np.testing.assert_allclose(vertex_normals(v, f, "average")[origin], np.array([-2, -1, -1]) / np.sqrt(6), atol=1e-15)
    # area: all triangles have area 1/2, so the same as average
    np.testing.assert_allclose(vertex_normals(v, f, "area")[origin], np.array([-2, -1, -1]) / np.sqrt(6), atol=1e-15)
    # angle: the x face's two triangles meet the origin at 45 + 45 degrees, y and z at 90:
    # every face has 90 degrees there, so the diagonal (-1, -1, -1) / sqrt(3)
    np.testing.assert_allclose(vertex_normals(v, f, "angle")[origin], np.full(3, -1 / np.sqrt(3)), atol=1e-15)
    # and every corner of a cube is a diagonal under angle weighting
    n = vertex_normals(v, f, "angle")
    np.testing.assert_allclose(n, (v - 0.5) / np.linalg.norm(v - 0.5, axis=1, keepdims=True), atol=1e-14)


def test_coincident_vertices_are_welded():
    # the fan again, with the shared corner duplicated (as at an OBJ UV seam),
    # and one copy written as -0.0
    v = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [-0.0, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 1, 2], [3, 4, 5]])
    n = vertex_normals(v, f, "average")
    np.testing.assert_allclose(n[0], np.array([1, 0, 1]) / np.sqrt(2), atol=1e-15)
    np.testing.assert_array_equal(n[0], n[3])


def test_zero_area_facets_are_left_out():
    # a collinear triangle (cross exactly zero) at the origin changes nothing
    v = np.vstack([FAN_V, [[3, 0, 0], [7, 7, 7]]])
    f = np.vstack([FAN_F, [[0, 1, 5]], [[6, 6, 6]]])
    for method in ("average", "area", "angle"):
        n = vertex_normals(v, f, method)
        np.testing.assert_array_equal(n[:5], vertex_normals(FAN_V, FAN_F, method))
        # vertices only in zero-area facets have no normal
        np.testing.assert_array_equal(n[5:], np.zeros((2, 3)))


def test_unreferenced_vertex_has_no_normal():
    v = np.vstack([FAN_V, [[5, 5, 5]]])
    np.testing.assert_array_equal(vertex_normals(v, FAN_F)[5], [0, 0, 0])


@pytest.mark.parametrize("method", ["average", "area", "angle"])
def test_cancelling_sum_takes_the_lowest_index_facet(method):
    # the same triangle both ways round: the normals sum to zero
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    n = vertex_normals(v, np.array([[0, 1, 2], [0, 2, 1]]), method)
    np.testing.assert_array_equal(n, [[0, 0, 1]] * 3)
    n = vertex_normals(v, np.array([[0, 2, 1], [0, 1, 2]]), method)
    np.testing.assert_array_equal(n, [[0, 0, -1]] * 3)


@pytest.mark.parametrize("scale", [1e-20, 1e-160, 1e150, 1e300])
@pytest.mark.parametrize("method", ["average", "area", "angle"])
def test_tiny_and_huge_meshes_keep_their_normals(scale, method):
    expected = vertex_normals(FAN_V, FAN_F, method)
    n = vertex_normals(FAN_V * scale, FAN_F, method)
    np.testing.assert_allclose(n, expected, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-15)


def test_icosphere_normals_point_outwards():
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=2)
    for method in ("average", "area", "angle"):
        n = vertex_normals(m.vertices, m.faces, method)
        radial = m.vertices / np.linalg.norm(m.vertices, axis=1, keepdims=True)
        assert np.min(np.sum(n * radial, axis=1)) > 0.995


def test_unit_rows_keeps_zero_rows_and_avoids_underflow():
    v = np.array([[0, 0, 0], [3e-200, 4e-200, 0], [3e200, 0, 4e200]])
    np.testing.assert_allclose(unit_rows(v), [[0, 0, 0], [0.6, 0.8, 0], [0.6, 0, 0.8]], atol=1e-15)


def test_unknown_method():
    with pytest.raises(ValueError):
        vertex_normals(FAN_V, FAN_F, "file")

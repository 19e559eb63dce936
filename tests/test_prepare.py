"""prepare(): transforms, mirrors, face ids, lights, camera matrices, caching."""

import math

import numpy as np
import pytest

import polyshade.scene.prepare as prep
from polyshade.scene.camera import orthographic, perspective, view_matrix
from polyshade.scene.demo import demo_scene
from polyshade.errors import InputError
from polyshade.scene.prepare import prepare
from polyshade.scene.format import Camera, Light, Material, Object, Scene


def obj_file(tmp_path, text, name="m.obj"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


TRI = "v 0 1 0\nv 0 0 0\nv 1 0 0\nf 1 2 3\n"


def one(obj, **kw):
    return prepare(Scene(objects=[obj], **kw))


def test_scale_rotate_translate_order(tmp_path):
    mesh = obj_file(tmp_path, TRI)
    # (0,1,0) scaled by 2 -> (0,2,0); X by 90 -> (0,0,2); then Y by 90 -> (2,0,0);
    # then translated -> (3,1,1). (Y before X would give (0,0,2) + t.)
    p = one(Object(mesh=mesh, scale=2, rotate=(90, 90, 0), translate=(1, 1, 1)))
    np.testing.assert_allclose(p.positions[0], [3, 1, 1], atol=1e-12)
    # (1,0,0) -> (2,0,0) -> X: (2,0,0) -> Y by 90: (0,0,-2) -> (1,1,-1)
    np.testing.assert_allclose(p.positions[2], [1, 1, -1], atol=1e-12)
    # Z last: (1,0,0) rotated Z 90 -> (0,1,0)
    p = one(Object(mesh=mesh, rotate=(0, 0, 90)))
    np.testing.assert_allclose(p.positions[2], [0, 1, 0], atol=1e-12)


def test_mirror_reverses_winding():
    p = one(Object(primitive="plane", scale=(-1, 1, 1)))
    np.testing.assert_allclose(p.positions, [[1, -1, 0], [-1, -1, 0], [-1, 1, 0], [1, 1, 0]])
    # faces (0,1,2),(0,2,3) become (0,2,1),(0,3,2)
    np.testing.assert_array_equal(p.faces, [[0, 2, 1], [0, 3, 2]])
    # so the world-space face normal still points +z (towards a camera on +z)
    v = p.positions[p.faces]
    cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    np.testing.assert_allclose(cross, [[0, 0, 4]] * 2)
    np.testing.assert_allclose(p.normals, [[0, 0, 1]] * 4)


def test_two_mirrors_keep_winding():
    p = one(Object(primitive="plane", scale=(-1, -1, 1)))
    np.testing.assert_array_equal(p.faces, [[0, 1, 2], [0, 2, 3]])


def test_normals_use_the_inverse_transpose(tmp_path):
    s = 1 / math.sqrt(2)
    mesh = obj_file(tmp_path, f"v 0 0 0\nv 1 0 -1\nv 0 1 0\nvn {s} 0 {s}\nf 1//1 2//1 3//1\n")
    p = one(Object(mesh=mesh, normals="file", scale=(2, 1, 1)))
    # inverse transpose of diag(2,1,1) is diag(1/2,1,1): (1,0,1) -> (1/2,0,1) -> (1,0,2)/sqrt(5)
    np.testing.assert_allclose(p.normals, [np.array([1, 0, 2]) / math.sqrt(5)] * 3, atol=1e-15)
    # and it stays perpendicular to the transformed facet
    v = p.positions
    np.testing.assert_allclose(p.normals[0] @ (v[1] - v[0]), 0, atol=1e-15)


def test_zero_area_faces_dropped_but_counted(tmp_path):
    # face 2 (1-based: 1 2 4, with vertex 4 on the line 1-2) has a zero cross product
    mesh = obj_file(tmp_path, "v 0 0 0\nv 2 0 0\nv 0 1 0\nv 1 0 0\nf 1 2 3\nf 1 2 4\nf 2 3 4\n")
    p = prepare(Scene(objects=[Object(mesh=mesh), Object(primitive="plane")]))
    assert p.total_faces == 5
    np.testing.assert_array_equal(p.face_ids, [0, 2, 3, 4])
    np.testing.assert_array_equal(p.faces, [[0, 1, 2], [1, 2, 3], [4, 5, 6], [4, 6, 7]])
    np.testing.assert_array_equal(p.face_object, [0, 0, 1, 1])
    np.testing.assert_array_equal(p.vertex_object, [0] * 4 + [1] * 4)
    assert p.faces.dtype == np.int64 and p.face_ids.dtype == np.int64 and p.face_object.dtype == np.int32


def test_vertex_in_zero_area_faces_only_has_no_normal(tmp_path):
    mesh = obj_file(tmp_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\nf 4 4 4\n")
    p = one(Object(mesh=mesh, scale=3))
    np.testing.assert_array_equal(p.normals[3], [0, 0, 0])
    np.testing.assert_allclose(p.normals[:3], [[0, 0, 1]] * 3)


def test_file_normals_missing(tmp_path):
    mesh = obj_file(tmp_path, TRI)
    with pytest.raises(InputError, match=r"object\[0\]\.normals: "):
        one(Object(mesh=mesh, normals="file"))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # trimesh measures the huge box
def test_non_finite_transform_result():
    with pytest.raises(InputError, match=r"object\[1\]"):
        prepare(Scene(objects=[Object(primitive="box"),
                               Object(primitive="box", params={"extents": [1e300, 1, 1]}, scale=1e10)]))


def test_lights_and_view_vector():
    p = prepare(Scene(
        camera=Camera(eye=(0, 3, 4), target=(0, 0, 0)),
        lights=[Light(type="point", position=(1, 2, 3), attenuation=(0, 1, 0)),
                Light(type="directional", direction=(0, 0, -2), intensity=(0.5, 0.25, 1))],
    ))
    np.testing.assert_allclose(p.dir_to_light, [[0, 0, 1]])
    np.testing.assert_allclose(p.dir_intensity, [[0.5, 0.25, 1]])
    np.testing.assert_allclose(p.point_position, [[1, 2, 3]])
    np.testing.assert_allclose(p.point_attenuation, [[0, 1, 0]])
    np.testing.assert_allclose(p.view_vector, [0, 0.6, 0.8])
    assert p.positions.shape == (0, 3) and p.faces.shape == (0, 3) and p.n_objects == 0


def test_materials_and_settings():
    s = Scene(objects=[Object(primitive="box", material=Material(color=(1, 0, 0), ks=0.25, shininess=7), cull="none"),
                       Object(primitive="plane")])
    p = prepare(s.replace(mode="flat", width=20, height=10, precision="fp64"))
    np.testing.assert_allclose(p.color, [[1, 0, 0], [0.8, 0.3, 0.2]])
    np.testing.assert_allclose(p.ks, [0.25, 0.5])
    np.testing.assert_allclose(p.shininess, [7, 32])
    np.testing.assert_array_equal(p.two_sided, [True, False])
    assert (p.mode, p.width, p.height, p.precision, p.interpolation) == ("flat", 20, 10, "fp64", "perspective")
    assert p.object_names == ["box", "plane"]
    # the projection uses aspect = width / height = 2
    assert p.projection[1, 1] == pytest.approx(2 * p.projection[0, 0])


def test_camera_matrices_by_hand():
    v = view_matrix((0, 0, 3), (0, 0, 0), (0, 1, 0))
    np.testing.assert_allclose(v, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -3], [0, 0, 0, 1]])
    # looking down -x from +x: world -z is the eye's +x (right), world +y stays up
    v = view_matrix((5, 0, 0), (0, 0, 0), (0, 2, 0))
    np.testing.assert_allclose(v @ [0, 0, -1, 1], [1, 0, -5, 1], atol=1e-15)
    np.testing.assert_allclose(v @ [0, 1, 0, 1], [0, 1, -5, 1], atol=1e-15)
    # fov 90, aspect 2, near 1, far 3: f = 1/tan(45) = 1
    pm = perspective(90, 2, 1, 3)
    np.testing.assert_allclose(pm, [[0.5, 0, 0, 0], [0, 1, 0, 0], [0, 0, -2, -3], [0, 0, -1, 0]], atol=1e-15)
    for z, ndc in ((-1, -1), (-3, 1)):
        c = pm @ [0, 0, z, 1]
        assert c[2] / c[3] == pytest.approx(ndc)
    om = orthographic(2, 2, 1, 3)
    np.testing.assert_allclose(om, [[0.5, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, -2], [0, 0, 0, 1]])


def test_camera_errors():
    with pytest.raises(InputError, match=r"^camera\.target: "):
        view_matrix((1, 2, 3), (1, 2, 3), (0, 1, 0))
    with pytest.raises(InputError, match=r"^camera\.up: "):
        view_matrix((0, 0, 3), (0, 0, 0), (0, 0, 1))
    with pytest.raises(InputError, match=r"^scene: camera\.up: "):
        prepare(Scene(camera=Camera(eye=(0, 5, 0), up=(0, -1, 0))))


def test_light_direction_zero():
    with pytest.raises(InputError, match=r"light\[1\]\.direction"):
        prepare(Scene(lights=[Light(type="point"), Light(type="directional", direction=(0, 0, 0))]))


def test_mesh_cache(tmp_path, monkeypatch):
    mesh = obj_file(tmp_path, TRI)
    calls = []
    real = prep.load_mesh
    monkeypatch.setattr(prep, "load_mesh", lambda *a: calls.append(a) or real(*a))
    prep.clear_cache()
    scene = Scene(objects=[Object(mesh=mesh), Object(mesh=mesh, normals="angle")])
    prepare(scene)
    prepare(scene)
    assert len(calls) == 1
    # a changed file is read again
    import os
    (tmp_path / "m.obj").write_text(TRI + "v 1 1 0\nf 3 4 1\n")
    os.utime(mesh, ns=(1, 1))
    p = prepare(scene)
    assert len(calls) == 2 and p.total_faces == 4


def test_demo_scene():
    s = demo_scene()
    assert len(s.objects) == 1
    assert {lt.type for lt in s.lights} == {"directional", "point"}
    assert s.objects[0].material.ks > 0
    p = prepare(s)
    assert (p.width, p.height) == (320, 320)
    assert len(p.faces) > 0
    np.testing.assert_allclose(np.linalg.norm(p.normals, axis=1), 1.0)

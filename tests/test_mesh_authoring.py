"""Meshes as their authors meant them: creases, inside-out meshes, misspelt keys.

Hand values: a unit box has 8 corners and 12 triangles; split at a crease
angle below 90 degrees every corner becomes one vertex per face direction
it touches: 3 each, 24 in all, each with its face's axis normal. A cylinder
of 32 sections split at 45 degrees keeps its side smooth (neighbouring side
faces meet at 360 / 32 = 11.25 degrees) and its caps flat (they meet the
side at 90).
"""

from __future__ import annotations

import numpy as np
import pytest

from polyshade.errors import InputError
from polyshade.scene.format import Scene
from polyshade.scene.normals import is_closed, signed_volume, weld
from polyshade.scene.prepare import prepare


def one(obj, **top):
    return Scene.from_dict({"image": {"width": 48, "height": 48}, "object": [obj], **top})


def test_box_split_at_the_crease():
    p = prepare(one({"primitive": "box", "crease_angle": 30.0}))
    assert len(p.positions) == 24 and len(p.faces) == 12
    axes = {tuple(np.round(n).astype(int)) for n in p.normals}
    assert axes == {(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)}
    # every face's three vertex normals are its own face normal
    tri = p.positions[p.faces]
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    face_n /= np.linalg.norm(face_n, axis=1, keepdims=True)
    assert np.abs(p.normals[p.faces] - face_n[:, None, :]).max() <= 1e-15
    # without a crease angle the 8 corners average the triangles around them: no normal is on an axis
    smooth = prepare(one({"primitive": "box"}))
    assert len(smooth.positions) == 8 and (np.abs(smooth.normals) > 0.3).all()


def test_cylinder_caps_flat_side_smooth():
    p = prepare(one({"primitive": "cylinder", "sections": 32, "crease_angle": 45.0}))
    up = p.normals[:, 2]
    cap = np.abs(np.abs(up) - 1) < 1e-12
    side = np.abs(up) < 1e-12
    assert (cap | side).all()  # no normal leans between the cap and the side
    # the side's normals average the side triangles only: within one section (11.25 deg) of radial
    radial = p.positions[side, :2] / np.linalg.norm(p.positions[side, :2], axis=1, keepdims=True)
    assert np.einsum("kc,kc->k", p.normals[side, :2], radial).min() >= np.cos(np.radians(11.25))
    assert side.sum() == 2 * 32 and cap.sum() >= 2 * 32  # the rim's vertices exist twice: side and cap


def test_a_crease_on_a_smooth_sphere_changes_nothing():
    a, b = prepare(one({"primitive": "icosphere"})), prepare(one({"primitive": "icosphere", "crease_angle": 30.0}))
    assert len(a.positions) == len(b.positions)
    order = np.lexsort(a.positions.T), np.lexsort(b.positions.T)
    assert np.abs(a.normals[order[0]] - b.normals[order[1]]).max() <= 1e-12


def test_crease_split_box_renders_flat_under_phong(renderer):
    """Split at its edges, a box lit by a directional light under an orthographic camera is constant on
    every face: Phong shading gives exactly flat shading's image (fp64: to the float32 output's rounding)."""
    s = one({"primitive": "box", "crease_angle": 30.0, "rotate": [30.0, 40.0, 0.0]},
            camera={"type": "orthographic", "eye": [0.0, 0.0, 4.0]},
            light=[{"type": "directional", "direction": [-1.0, -0.5, -1.0]}])
    flat = renderer.render(s, mode="flat", precision="fp64")
    phong = renderer.render(s, mode="phong", precision="fp64")
    assert np.array_equal(flat.visibility, phong.visibility)
    assert np.abs(flat.color - phong.color).max() <= 2**-23


@pytest.mark.parametrize("bad, words", [
    ({"primitive": "box", "crease_angle": 0.0}, r"crease_angle: must be > 0"),
    ({"primitive": "box", "crease_angle": 200.0}, r"crease_angle: degrees in \(0, 180\]"),
    ({"primitive": "box", "crease_angle": 30.0, "normals": "facet"}, "splits computed normals"),
])
def test_crease_angle_refused(bad, words):
    with pytest.raises(InputError, match=words):
        one(bad)


def test_inside_out_is_found_and_flip_fixes_it():
    box = {"primitive": "box"}
    assert not [n for n in prepare(one(box)).notes if "inside out" in n]
    flipped = prepare(one(dict(box, flip=True)))
    note = [n for n in flipped.notes if "inside out" in n]
    assert note and "object[0] (box)" in note[0] and "flip = true" in note[0] and "signed volume -1" in note[0]
    # flipped twice is the box again: faces wind as before
    p = prepare(one(box))
    assert signed_volume(p.positions, p.faces) == pytest.approx(1.0)
    assert signed_volume(flipped.positions, flipped.faces) == pytest.approx(-1.0)


def test_an_open_mesh_is_not_called_inside_out():
    """A plane has an inside-out winding by no measure: it is not closed."""
    p = prepare(one({"primitive": "plane", "flip": True}))
    assert not is_closed(p.faces) and not [n for n in p.notes if "inside out" in n]


def test_closed_by_hand():
    """A tetrahedron wound consistently is closed; with one face flipped, one missing or one twice it is not.

    Faces (0 2 1) (0 1 3) (1 2 3) (0 3 2), read cyclically: every edge appears once each way, e.g.
    0->2 in the first face and 2->0 in the last, 1->0 in the first and 0->1 in the second.
    """
    tet = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    assert is_closed(tet)
    assert is_closed(tet[:, ::-1])  # all flipped: still closed (inside out)
    assert not is_closed(np.array([tet[0][::-1], *tet[1:]]))  # one flipped: 0 2 appears twice
    assert not is_closed(tet[1:])  # one missing: an open rim
    assert not is_closed(np.concatenate([tet, tet[:1]]))  # one twice
    assert not is_closed(np.zeros((0, 3), int))


def test_weld_groups_equal_positions():
    """Rows 0 and 2 are the same point (-0.0 is 0.0), rows 1 and 3 the same; row 4 stands alone."""
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    w = weld(v)
    assert w[0] == w[2] and w[1] == w[3]
    assert len({int(w[0]), int(w[1]), int(w[4])}) == 3 and sorted(set(w.tolist())) == [0, 1, 2]
    assert weld(np.zeros((0, 3))).shape == (0,)


def test_inside_out_box_shows_its_far_faces(renderer):
    """Inside out under cull = back, the near faces are culled and the camera sees the far faces from
    inside: every pixel the box covers is farther than the same pixel of the box as it should be."""
    inside = one({"primitive": "box", "flip": True, "rotate": [20.0, 30.0, 0.0]})
    normal = one({"primitive": "box", "rotate": [20.0, 30.0, 0.0]})
    a, b = renderer.render(inside), renderer.render(normal)
    both = (a.visibility >= 0) & (b.visibility >= 0)
    assert both.sum() > 500 and (a.depth[both] > b.depth[both]).all()


def test_a_misspelt_key_is_named_with_its_likely_meaning():
    with pytest.raises(InputError, match=r"object\[0\]\.primitve: unknown key; did you mean 'primitive'\?"):
        one({"primitve": "icosphere"})


def test_gltf_base_colour_factor_becomes_the_material_colour(tmp_path):
    """A GLB written here with one red material (base colour factor (1, 0, 0) in 8 bits: trimesh keeps
    the factor as uint8 RGBA): the object's colour becomes (1, 0, 0) unless the scene gives one."""
    import trimesh

    mesh = trimesh.creation.box()
    mesh.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
        baseColorFactor=[255, 0, 0, 255]))
    path = tmp_path / "red.glb"
    path.write_bytes(trimesh.Scene(mesh).export(file_type="glb"))
    p = prepare(one({"mesh": str(path)}))
    assert np.allclose(p.color[0], [1.0, 0.0, 0.0]) and any("base colour" in n for n in p.notes)
    own = prepare(one({"mesh": str(path), "material": {"color": [0.2, 0.3, 0.4]}}))
    assert np.allclose(own.color[0], [0.2, 0.3, 0.4])
    off = prepare(one({"mesh": str(path), "file_color": False}))
    assert np.allclose(off.color[0], [0.8, 0.3, 0.2])  # the Material default


def _glb_with_camera(tmp_path, node):
    """trimesh's GLB of a unit box, with a perspective camera node added to its scene by hand."""
    import json
    import struct

    import trimesh

    data = trimesh.Scene(trimesh.creation.box()).export(file_type="glb")
    n = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + n])
    rest = data[20 + n:]
    doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": np.radians(30.0), "znear": 0.5, "zfar": 50.0}}]
    doc["nodes"].append(dict(node, camera=0))
    doc["scenes"][doc.get("scene", 0)]["nodes"].append(len(doc["nodes"]) - 1)
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    out = b"glTF" + struct.pack("<II", 2, 12 + 8 + len(js) + len(rest)) + struct.pack("<I", len(js)) + b"JSON" + js
    path = tmp_path / "cam.glb"
    path.write_bytes(out + rest)
    return path


def test_the_gltf_camera_by_hand(tmp_path, renderer):
    """A camera node at (0, 0, 5) turned 90 degrees about y (quaternion (0, sin 45, 0, cos 45)) looks down
    its -z turned to -x: from (0, 0, 5) towards -x, up +y; yfov 30 degrees, near 0.5, far 50. Scaled by 2 as
    an object, the eye moves to (0, 0, 10) and near and far double."""
    h = np.sqrt(0.5)
    path = _glb_with_camera(tmp_path, {"translation": [0.0, 0.0, 5.0], "rotation": [0.0, h, 0.0, h]})
    s = Scene.from_dict({"camera": "file", "object": [{"mesh": str(path), "scale": 2.0}]})
    p = prepare(s)
    assert np.allclose(p.eye, [0.0, 0.0, 10.0]) and np.allclose(p.view_vector, [1.0, 0.0, 0.0])
    A, B = p.projection[2, 2], p.projection[2, 3]
    assert B / (A - 1) == pytest.approx(1.0) and B / (A + 1) == pytest.approx(100.0)
    assert p.projection[1, 1] == pytest.approx(1 / np.tan(np.radians(15.0)))
    # the box at the origin is off to the camera's left-behind: looking along -x from (0, 0, 10) it is
    # 10 units to the side, outside a 30-degree view
    assert (renderer.render(s).visibility < 0).all()


def test_no_camera_in_the_file_is_refused():
    with pytest.raises(InputError, match=r'camera = "file": no glTF/GLB object of the scene has a perspective'):
        prepare(Scene.from_dict({"camera": "file", "object": [{"primitive": "box"}]}))

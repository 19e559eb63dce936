"""Hand-made meshes for the raster tests: an OBJ file from vertices and faces, and a camera whose
world x, y are screen pixels."""

from __future__ import annotations

from polyshade.scene.format import Camera


def write_obj(path, vertices, faces):
    """Write the vertices (x, y, z) and faces (0-based vertex indices) as an OBJ file; its path."""
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(int(k) + 1) for k in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def pixel_camera(width, height):
    """Orthographic: world x, y are screen pixels (y up), z in [-9, 9] visible."""
    return Camera(type="orthographic", eye=(width / 2, height / 2, 10.0), target=(width / 2, height / 2, 0.0),
                  height=float(height), near=1.0, far=20.0)

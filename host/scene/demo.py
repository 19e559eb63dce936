"""The built-in demo scene (what ``polyshade render`` draws with no scene file).

One low-tessellation sphere, so that the flat facets are plain to see and the
Gouraud highlight visibly smears across them while Phong keeps it round. The
CLI renders ``demo_scene()`` three times, with render.mode flat, gouraud and
phong, and concatenates the three images horizontally (flat | gouraud | phong).
"""

from __future__ import annotations

from pathlib import Path

from polyshade.shading.modes import MODES
from polyshade.scene.format import Camera, Image, Light, Material, Object, RenderSettings, Scene

# the example scenes: shipped in the package as polyshade/scenes, beside host/ in the repository
SCENES_DIR = Path(__file__).resolve().parents[1] / "scenes"
if not SCENES_DIR.is_dir():
    SCENES_DIR = Path(__file__).resolve().parents[2] / "scenes"
DEMO_MODES = tuple(sorted(MODES, key=lambda m: MODES[m].cost))  # left to right in the demo image, cheapest first


def demo_scene() -> Scene:
    """One 320 x 320 view of an icosphere (subdivisions=2) under two lights."""
    return Scene(
        image=Image(width=320, height=320, background=(0.05, 0.05, 0.08)),
        camera=Camera(eye=(0.0, 0.0, 3.2), fov_y=45.0),
        ambient=(1.0, 1.0, 1.0),
        lights=[
            Light(type="directional", direction=(-1.0, -1.0, -1.0), intensity=(0.8, 0.8, 0.8)),
            Light(type="point", position=(2.0, 1.5, 2.5), intensity=(0.6, 0.6, 0.7), attenuation=(1.0, 0.0, 0.02)),
        ],
        objects=[
            Object(
                primitive="icosphere",
                params={"subdivisions": 2, "radius": 1.0},
                rotate=(15.0, 20.0, 0.0),
                material=Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.6, shininess=40.0),
                name="demo icosphere",
            )
        ],
        render=RenderSettings(mode="phong"),
        source="demo scene",
    )

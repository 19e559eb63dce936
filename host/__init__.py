"""polyshade: flat, Gouraud and Phong shading as Vulkan compute pipelines.

    import polyshade
    scene = polyshade.Scene.load("scene.toml")
    with polyshade.Renderer() as r:
        frame = r.render(scene, mode="phong")
    frame.save("out.png")
"""

__version__ = "0.1.0"

from polyshade.science import reference  # noqa: E402  (the float64 reference renderer)
from polyshade.errors import DeviceError, InputError, PolyshadeError  # noqa: E402
from polyshade.render.frame import Frame  # noqa: E402
from polyshade.render.renderer import Renderer  # noqa: E402
from polyshade.scene.format import Camera, Image, Light, Material, Object, RenderSettings, Scene  # noqa: E402

__all__ = [
    "Camera", "DeviceError", "Frame", "Image", "InputError", "Light", "Material", "Object",
    "PolyshadeError", "Renderer", "RenderSettings", "Scene", "reference", "__version__",
]

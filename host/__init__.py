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
    "PolyshadeError", "Renderer", "RenderSettings", "Scene", "preview", "reference", "__version__",
]

_preview = None  # the Renderer previews share, made on first use, closed at exit


def preview(scene, size: int = 256, **overrides) -> Frame:
    """A quick look at ``scene`` (a Scene or a scene file's path), ``size`` pixels on its longer side.

    Returns the Frame, which a notebook shows as its picture; overrides as
    for ``Renderer.render`` (``mode="flat"``, ``lighting="blinn-phong"``...).
    """
    global _preview
    import atexit

    if not isinstance(scene, Scene):
        scene = Scene.load(scene)
    w, h = scene.image.width, scene.image.height
    s = size / max(w, h)
    scene = scene.replace(width=max(1, round(w * s)), height=max(1, round(h * s)))
    if _preview is None:
        _preview = Renderer(keep_scenes=2)
        atexit.register(_preview.close)
    return _preview.render(scene, **overrides)

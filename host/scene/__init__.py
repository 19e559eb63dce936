"""Scenes: the TOML format, meshes and primitives, vertex normals, the camera, and ``prepare``,
which turns a Scene into the float64 world-space arrays (a Prepared) every backend draws."""

from polyshade.scene.format import Camera, Image, Light, Material, Object, RenderSettings, Scene

__all__ = ["Camera", "Image", "Light", "Material", "Object", "RenderSettings", "Scene"]

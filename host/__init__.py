"""polyshade: flat, Gouraud and Phong shading as Vulkan compute pipelines."""

__version__ = "0.1.0"

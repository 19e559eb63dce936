"""The only code that calls Vulkan: context, memory, shaders, pipelines, command buffers, and
every GPU struct's byte layout (layouts.py, mirrored by glsl/include/layouts.glsl)."""

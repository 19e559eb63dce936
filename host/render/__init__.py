"""Rendering on the GPU: the scene plan, chunks of faces, the Backend protocol and its two
implementations (compute passes, lavapipe's graphics pipeline), the scanline path, the Frame,
and the Renderer that owns the device."""

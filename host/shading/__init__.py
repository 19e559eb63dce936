"""The two axes of polygon shading, as data.

A *lighting model* (``models``) is what is computed at one surface point from
N, L, V and the material: Phong, Blinn-Phong, or a user's own. A *shading
mode* (``modes``) is where that model is evaluated: once per facet (flat), per
vertex (Gouraud) or per pixel with interpolated normals (Phong shading).
Everything else in polyshade reads these two tables; no other module lists
the modes or knows a model by name.
"""

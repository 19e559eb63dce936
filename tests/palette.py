"""The modes, materials and lights the image-comparison tests share."""

from polyshade.scene.format import Light, Material

MODES = ("flat", "gouraud", "phong")
INTERPOLATIONS = ("perspective", "screen")

RED = Material(color=(0.8, 0.3, 0.2), ka=0.1, kd=0.7, ks=0.5, shininess=32.0)
GREEN = Material(color=(0.2, 0.7, 0.3), ka=0.15, kd=0.6, ks=0.8, shininess=12.0)
BLUE = Material(color=(0.25, 0.35, 0.9), specular_color=(1.0, 0.9, 0.6), ka=0.2, kd=0.8, ks=0.4, shininess=80.0)
DULL = Material(color=(0.9, 0.8, 0.5), ka=0.05, kd=0.9, ks=0.0, shininess=0.0)

SUN = Light(type="directional", direction=(-1.0, -1.0, -1.0), intensity=(0.9, 0.9, 0.9))
LAMP = Light(type="point", position=(2.0, 1.5, 2.5), intensity=(1.2, 1.0, 0.9), attenuation=(1.0, 0.1, 0.05))

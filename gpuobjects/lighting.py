"""Materials and lights (the Blinn-Phong model shared by every pass).

The shading model, identical in ``shaders/lighting/blinn_phong.glsl`` and in
:func:`gpuobjects.shading.blinn_phong`::

    colour = albedo * ambient
           + sum over lights of  L * (albedo * max(n.l, 0)
                                      + specular * max(n.h, 0) ** shininess * [n.l > 0])

with ``L = color * intensity`` of the light, ``l`` the unit vector towards
the light, ``h = normalize(l + v)``, ``v`` towards the eye and ``n`` the unit
normal turned to face the eye (surfaces are lit on the side they are seen
from). Point lights do not fall off with distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fields import Fields


@dataclass(frozen=True)
class Material:
    """Surface parameters. ``color`` is linear RGB albedo in [0, 1]."""

    name: str = "default"
    color: tuple[float, float, float] = (0.8, 0.8, 0.8)
    specular: float = 0.3
    shininess: float = 32.0

    @classmethod
    def from_fields(cls, f: Fields) -> "Material":
        name = f.string("name")
        color = f.vector("color", 3, default=np.array(cls.color))
        if np.any(color < 0.0):
            raise f.error("color", f"components must be >= 0, got {color.tolist()}")
        specular = f.number("specular", cls.specular, minimum=0.0)
        shininess = f.number("shininess", cls.shininess, minimum=0.0)
        f.finish()
        return cls(name, tuple(float(c) for c in color), float(specular), float(shininess))


DEFAULT_MATERIAL = Material()

LIGHT_TYPES = ("directional", "point", "ambient")


@dataclass(frozen=True)
class Light:
    """One light. ``vector`` is the direction the light travels (directional)
    or its position (point); unused for ambient."""

    type: str
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    vector: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity

    @classmethod
    def from_fields(cls, f: Fields) -> "Light":
        kind = f.string("type", choices=LIGHT_TYPES)
        color = f.vector("color", 3, default=np.ones(3))
        if np.any(color < 0.0):
            raise f.error("color", f"components must be >= 0, got {color.tolist()}")
        intensity = f.number("intensity", 1.0, minimum=0.0)
        vector = np.zeros(3)
        if kind == "directional":
            vector = f.vector("direction", 3)
            norm = np.linalg.norm(vector)
            if norm == 0.0:
                raise f.error("direction", "must not be the zero vector")
            vector = vector / norm
        elif kind == "point":
            vector = f.vector("position", 3)
        f.finish()
        return cls(kind, tuple(map(float, color)), float(intensity), tuple(map(float, vector)))


def default_lights() -> tuple[Light, ...]:
    """Lights used when a scene names none: a little ambient and a key light
    from above-left-front. The key light's direction is given in view space;
    the scene loader turns it into world space for the scene's camera."""
    return (
        Light("ambient", intensity=0.08),
        Light("directional", intensity=1.0, vector=(0.4, -0.6, -0.7)),
    )

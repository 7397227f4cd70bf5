"""Materials and lights: the shading model shared by every pass.

The model is identical in ``shaders/lighting/`` (``blinn_phong.glsl``,
``shade.glsl``) and in its float64 twin :func:`gpuobjects.shading.shade`.
With ``n`` the unit normal turned to face the eye, ``v`` the unit vector
towards the eye, ``d = -v`` the incoming ray, ``c = n.v``::

    diffuse  = albedo * ambient + sum over lights of L * albedo * max(n.l, 0)
    specular = sum over lights of L * specular * max(n.h, 0) ** shininess * [n.l > 0]

    colour = diffuse
    colour = mix(colour, E(reflect(d, n)), schlick(c, reflect))           if reflect > 0
    colour = mix(colour, mix(E(T), E(reflect(d, n)), F), refract)         if refract > 0
    colour = colour + specular

``L = color * intensity`` of a light, ``l`` the unit vector towards it,
``h = normalize(l + v)``; point lights do not fall off with distance.
``E(w)`` is the environment's radiance in direction ``w`` (its image, or the
background colour when the scene has none). ``schlick(c, f0) = f0 + (1 - f0)
(1 - c)**5``: ``reflect`` is the mirror's reflectance at normal incidence
(1 = a perfect mirror). ``F`` is the dielectric Fresnel weight from
Fresnel's equations for unpolarised light (``((ior - 1) / (ior + 1))**2`` at
normal incidence, 0 for ``ior = 1``, 1 under total internal reflection;
:func:`gpuobjects.shading.dielectric_fresnel`). ``T`` is the
direction in which the refracted light leaves the object (see
:mod:`gpuobjects.shading`: two interfaces for closed solids, straight through
for surfaces without inside, one interface for meshes).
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
    reflect: float = 0.0        # mirror reflectance at normal incidence, in [0, 1]
    refract: float = 0.0        # share of the colour seen through the object, in [0, 1]
    ior: float = 1.5            # index of refraction inside (outside is 1)

    @property
    def uses_reflection(self) -> bool:
        return self.reflect > 0.0

    @property
    def uses_refraction(self) -> bool:
        return self.refract > 0.0

    @property
    def uses_environment(self) -> bool:
        return self.uses_reflection or self.uses_refraction

    @classmethod
    def from_fields(cls, f: Fields) -> "Material":
        name = f.string("name")
        color = f.vector("color", 3, default=np.array(cls.color))
        if np.any(color < 0.0):
            raise f.error("color", f"components must be >= 0, got {color.tolist()}")
        specular = f.number("specular", cls.specular, minimum=0.0)
        shininess = f.number("shininess", cls.shininess, minimum=0.0)
        reflect = f.number("reflect", cls.reflect, minimum=0.0, maximum=1.0)
        refract = f.number("refract", cls.refract, minimum=0.0, maximum=1.0)
        ior = f.positive("ior", cls.ior)
        f.finish()
        return cls(name, tuple(float(c) for c in color), float(specular), float(shininess),
                   float(reflect), float(refract), float(ior))


DEFAULT_MATERIAL = Material()

LIGHT_TYPES = ("directional", "point", "ambient")


SHADOWS = ("none", "map", "exact")
"""A light's shadows (docs/shadows.md): none; a depth map every pass renders into; or
analytic shadow rays against the scene's GPU Objects, CSG trees, sets and molecules (meshes,
and CSG trees with an implicit leaf, through a map)."""
DEFAULT_SHADOW_RESOLUTION = 2048
MAX_SHADOWED_LIGHTS = 8
"""Lights that cast shadows, at most: each is one texture unit and one block of generated
shader code (``<generated/shadow_apply.glsl>``, gpuobjects/primitives/generated.py)."""


@dataclass(frozen=True)
class Light:
    """One light. ``vector`` is the direction the light travels (directional)
    or its position (point); unused for ambient. ``shadow``: :data:`SHADOWS`;
    ``shadow_resolution``: the side of its depth map (a point light's cube's faces)."""

    type: str
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    vector: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shadow: str = "none"
    shadow_resolution: int = DEFAULT_SHADOW_RESOLUTION

    @property
    def radiance(self) -> np.ndarray:
        return np.asarray(self.color) * self.intensity

    @property
    def casts_shadows(self) -> bool:
        return self.shadow != "none"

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
        shadow = f.string("shadow", "none", choices=SHADOWS)
        resolution = f.integer("shadow_resolution", DEFAULT_SHADOW_RESOLUTION, minimum=16)
        if kind == "ambient" and (shadow != "none" or f.has("shadow_resolution")):
            raise f.error("shadow" if shadow != "none" else "shadow_resolution",
                          "an ambient light comes from everywhere and casts no shadow "
                          "(for contact darkening see [ambient_occlusion])")
        if f.has("shadow_resolution") and shadow == "none":
            raise f.error("shadow_resolution", "applies to a light with shadow = \"map\" or \"exact\"")
        f.finish()
        return cls(kind, tuple(map(float, color)), float(intensity), tuple(map(float, vector)), shadow, int(resolution))


@dataclass(frozen=True)
class AmbientOcclusion:
    """Screen-space ambient occlusion of the frame (docs/shadows.md): per pixel, the share of
    ``samples`` points of the hemisphere of ``radius`` (world units) about its normal that lie
    behind the frame's depth, the colour darkened by ``intensity`` times it."""

    radius: float = 0.5
    samples: int = 16
    intensity: float = 1.0

    MAX_SAMPLES = 64

    @classmethod
    def from_fields(cls, f: Fields) -> "AmbientOcclusion":
        radius = f.positive("radius", cls.radius)
        samples = f.integer("samples", cls.samples, minimum=1)
        if samples > cls.MAX_SAMPLES:
            raise f.error("samples", f"at most {cls.MAX_SAMPLES} samples per pixel, got {samples}")
        intensity = f.number("intensity", cls.intensity, minimum=0.0, maximum=1.0)
        f.finish()
        return cls(float(radius), int(samples), float(intensity))


def default_lights() -> tuple[Light, ...]:
    """Lights used when a scene names none: a little ambient and a key light
    from above-left-front. The key light's direction is given in view space;
    the scene loader turns it into world space for the scene's camera."""
    return (
        Light("ambient", intensity=0.08),
        Light("directional", intensity=1.0, vector=(0.4, -0.6, -0.7)),
    )

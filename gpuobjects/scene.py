"""Scene files (TOML) -> :class:`Scene`, validated strictly.

Every error is an :class:`InputError` naming the file, the place
(``camera``, ``light[1]``, ``material[0]``, ``object[2] (sphere)``) and the
key. Nothing is rendered before the whole file has been read and checked.
"""

from __future__ import annotations

import tomllib
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .camera import Camera
from .environment import Environment
from .errors import InputError
from .fields import Fields
from .lighting import DEFAULT_MATERIAL, MAX_SHADOWED_LIGHTS, AmbientOcclusion, Light, Material, default_lights
from .primitives import OBJECT_TYPES
from .primitives.kinds import MAX_EXACT_OCCLUDER_ROWS, MAX_EXACT_OCCLUDERS, exact_fallback, exact_occluders, \
    occluder_rows

TOP_LEVEL_KEYS = ("camera", "light", "material", "object", "environment", "ambient_occlusion")
DEFAULT_BACKGROUND = (0.02, 0.02, 0.025)


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything one frame needs.

    ``objects`` keeps file order; an object's index in it (plus one) is its
    id in :attr:`Frame.object_id` (0 = nothing drawn). ``warnings``: what the
    reader could not draw or drew approximately (a USD stage's skipped prims,
    docs/usd.md), one line each, for the command line to print.
    """

    camera: Camera
    objects: tuple = ()
    lights: tuple[Light, ...] = field(default_factory=default_lights)
    background: tuple[float, float, float] = DEFAULT_BACKGROUND
    path: Path | None = None
    environment: Environment | None = None
    warnings: tuple[str, ...] = ()
    ambient_occlusion: AmbientOcclusion | None = None

    def environment_radiance(self, dirs) -> np.ndarray:
        """(R, 3) radiance arriving from unit world directions: the
        environment image, or the background colour where there is none."""
        if self.environment is None:
            return np.broadcast_to(np.asarray(self.background, dtype=np.float64), (len(dirs), 3)).copy()
        return self.environment.radiance(dirs)

    @property
    def shows_environment(self) -> bool:
        """The environment image is drawn behind the objects."""
        return self.environment is not None and self.environment.background

    @property
    def features(self) -> frozenset[str]:
        """Shading features some object uses: ``reflect``, ``refract``, ``envmap``."""
        out = set()
        for obj in self.objects:
            if obj.material.uses_reflection:
                out.add("reflect")
            if obj.material.uses_refraction:
                out.add("refract")
        if self.environment is not None and (out or self.environment.background):
            out.add("envmap")
        return frozenset(out)

    def with_camera(self, camera: Camera) -> "Scene":
        return replace(self, camera=camera)

    def count_by_type(self) -> dict[str, int]:
        return dict(Counter(obj.TYPE for obj in self.objects))

    @property
    def name(self) -> str:
        return self.path.stem if self.path else "scene"


class _Context:
    """What object parsers may look up: the scene's materials."""

    def __init__(self, materials: dict[str, Material]):
        self.materials = materials

    def material(self, f: Fields) -> Material:
        name = f.string("material", None)
        if name is None:
            return DEFAULT_MATERIAL
        if name not in self.materials:
            known = ", ".join(sorted(self.materials)) or "none defined"
            raise f.error("material", f"unknown material {name!r} (materials: {known})")
        return self.materials[name]


def load_scene(path, *, camera: str | None = None, time: float | None = None) -> Scene:
    """Read and validate a scene file: TOML, or a USD stage (``.usda``, ``.usdc``, ``.usd``,
    ``.usdz``; :func:`gpuobjects.usd.read.read_stage`, which alone takes ``camera``, a camera
    prim's path, and ``time``, a time code)."""
    from .usd import is_stage

    path = Path(path)
    if is_stage(path):
        from .usd.read import read_stage

        s = read_stage(path, camera=camera, time=time)
        return Scene(s.camera, s.objects, s.lights or _camera_lights(s.camera), s.background or DEFAULT_BACKGROUND,
                     path, s.environment, s.warnings)
    if camera is not None:
        raise InputError("applies to USD stages; a TOML scene has its one [camera]", file=path, key="--camera")
    if time is not None:
        raise InputError("applies to USD stages; a TOML scene is not animated", file=path, key="--time")
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise InputError("scene file not found", file=path) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a scene file", file=path) from None
    except OSError as exc:
        raise InputError(f"cannot read scene file: {exc.strerror}", file=path) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text: {exc.reason} at byte {exc.start}", file=path) from None
    return parse_scene(text, path)


def parse_scene(text: str, path=None) -> Scene:
    """Parse scene TOML ``text``; relative file paths resolve against ``path``."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"invalid TOML: {exc}", file=path) from None
    top = Fields(data, file=path, where="")
    for key in TOP_LEVEL_KEYS:
        top._used.add(key)
    top.finish()

    if "camera" not in data:
        raise InputError("the [camera] table is required", file=path)
    camera = _camera(Fields(data["camera"], file=path, where="camera"))

    background, environment = DEFAULT_BACKGROUND, None
    if "environment" in data:
        if not isinstance(data["environment"], dict):
            raise InputError("must be a table ([environment])", file=path, key="environment")
        env = Fields(data["environment"], file=path, where="environment")
        if env.has("color"):
            color = env.vector("color", 3)
            if np.any(color < 0.0):
                raise env.error("color", f"components must be >= 0, got {color.tolist()}")
            background = tuple(map(float, color))
        if env.has("file"):
            environment = Environment.from_fields(env)
        elif env.has("intensity") or env.has("background"):
            key = "intensity" if env.has("intensity") else "background"
            raise env.error(key, "applies to an environment image: give 'file' too")
        env.finish()

    materials: dict[str, Material] = {}
    for i, table in enumerate(_array_of_tables(data, "material", path)):
        f = Fields(table, file=path, where=f"material[{i}]")
        material = Material.from_fields(f)
        if material.name in materials:
            raise f.error("name", f"material {material.name!r} is defined twice")
        materials[material.name] = material

    lights = tuple(Light.from_fields(Fields(t, file=path, where=f"light[{i}]"))
                   for i, t in enumerate(_array_of_tables(data, "light", path)))
    if not lights:
        lights = _camera_lights(camera)
    _check_shadowed(lights, path)
    ambient_occlusion = None
    if "ambient_occlusion" in data:
        if not isinstance(data["ambient_occlusion"], dict):
            raise InputError("must be a table ([ambient_occlusion])", file=path, key="ambient_occlusion")
        ambient_occlusion = AmbientOcclusion.from_fields(Fields(data["ambient_occlusion"], file=path,
                                                                where="ambient_occlusion"))

    context = _Context(materials)
    objects = []
    for i, table in enumerate(_array_of_tables(data, "object", path)):
        where = f"object[{i}]"
        f = Fields(table, file=path, where=where)
        kind = f.string("type", choices=tuple(OBJECT_TYPES))
        f.where = f"{where} ({kind})"
        objects.append(OBJECT_TYPES[kind].from_fields(f, context))
    return Scene(camera, tuple(objects), lights, background, None if path is None else Path(path), environment,
                 warnings=_shadow_warnings(lights, objects), ambient_occlusion=ambient_occlusion)


def _shadow_warnings(lights, objects) -> tuple[str, ...]:
    """What an exact light beyond its occluder limit does instead (gpuobjects/gl/shadows.py)."""
    if not any(light.shadow == "exact" for light in lights) or not exact_fallback(objects):
        return ()
    count, rows = len(exact_occluders(objects)), occluder_rows(objects)
    return tuple(f"light[{i}]: exact shadows test at most {MAX_EXACT_OCCLUDERS} analytic GPU Objects "
                 f"({MAX_EXACT_OCCLUDER_ROWS} rows, a CSG object 13 a leaf) and the scene's {count} take {rows}; "
                 "this light's shadows are cast by a map of every object"
                 for i, light in enumerate(lights) if light.shadow == "exact")


def _check_shadowed(lights, path) -> None:
    """At most MAX_SHADOWED_LIGHTS lights cast shadows."""
    count = 0
    for i, light in enumerate(lights):
        count += light.casts_shadows
        if light.casts_shadows and count > MAX_SHADOWED_LIGHTS:
            raise InputError(f"at most {MAX_SHADOWED_LIGHTS} lights cast shadows; this is the {count}th",
                             file=path, where=f"light[{i}]", key="shadow")


def _array_of_tables(data, key, path):
    value = data.get(key, [])
    if not isinstance(value, list):
        raise InputError(f"must be an array of tables ([[{key}]]), got a single table", file=path, key=key)
    return value


def _camera(f: Fields) -> Camera:
    projection = f.string("projection", "perspective", choices=("perspective", "orthographic"))
    eye = f.vector("eye", 3)
    target = f.vector("target", 3)
    up = f.vector("up", 3, default=np.array([0.0, 1.0, 0.0]))
    fov_y = f.number("fov_y", 45.0) if projection == "perspective" else 45.0
    view_height = f.positive("height") if projection == "orthographic" else 2.0
    near = f.positive("near", 0.1)
    far = f.positive("far", 100.0)
    resolution = f.matrix("resolution", (2,), default=np.array([512, 512]))
    if np.any(resolution != np.round(resolution)):
        raise f.error("resolution", f"must be whole pixels, got {resolution.tolist()}")
    samples = f.integer("samples", 1, minimum=1)
    f.finish()
    try:
        return Camera(eye, target, up, projection, fov_y, view_height, near, far,
                      (int(resolution[0]), int(resolution[1])), samples=samples)
    except InputError as exc:
        raise exc.located(file=f.file) from None


def _camera_lights(camera: Camera) -> tuple[Light, ...]:
    """The default lights, with the key light turned to follow the camera."""
    rotation = camera.world_from_view()[:3, :3]
    out = []
    for light in default_lights():
        if light.type == "directional":
            light = replace(light, vector=tuple(map(float, rotation @ np.asarray(light.vector))))
        out.append(light)
    return tuple(out)

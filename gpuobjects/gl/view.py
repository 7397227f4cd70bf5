"""What every draw pass shares: the per-frame :class:`View` (camera
uniforms, lights, shader defines), a material's defines and uniforms, and the
:class:`Pass` base class (the passes themselves: gpuobjects/gl/passes.py, and
sphere_pass.py with sphere_splat.py for sphere sets)."""

from __future__ import annotations

import copy

import moderngl
import numpy as np

from .. import precision
from ..primitives.base import ViewTransform
from .device import Buffers, Device, VertexArrays
from .shaders import gl_matrix

ENV_UNIT = 0
"""The texture unit the environment image is bound to (``EnvironmentPass``)."""

EMPTY_LIST = np.array([0, 1, 1, 0], dtype=np.uint32).tobytes()
"""The header of an empty GPU-built list (the splat path's): a DispatchIndirectCommand of no
groups (x = 0, y = z = 1), then the count."""


def translate(offset) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = offset
    return m


class View:
    """Per-frame state shared by all passes, computed in float64 on the CPU."""

    def __init__(self, camera, lights, *, normals: bool, mesh_writes_depth: bool,
                 background=(0.0, 0.0, 0.0), environment=None,
                 output_gamma: float | None = None, fp64: bool = False, precision: str = "auto",
                 sampling=None, scene=None, shadows=None, depth_only: bool = False, two_float: bool = True):
        self.camera = camera
        self.scene = scene
        """The scene drawn (the twin's fallback casts from it: gpuobjects/gl/twin_pass.py)."""
        self.lights = tuple(lights)
        self.sampling = sampling
        """None (one sample per pixel), or how this frame's N samples are drawn
        (:class:`~gpuobjects.gl.samples.Sampling`)."""
        self.sample = None
        """The one sample the draw covers (:meth:`for_sample`), or None."""
        self.mesh_writes_depth = mesh_writes_depth
        self.fp64 = fp64
        self.two_float = two_float
        """Without fp64, whether the two-float variant is taken (Limits.two_float)."""
        self.precision_policy = precision
        self.view_from_world = camera.view_from_world()
        self.world_from_view = camera.world_from_view()
        rotation = self.view_from_world[:3, :3]
        colors, vectors, ambient = [], [], np.zeros(3)
        for light in lights:
            if light.type == "ambient":
                ambient += light.radiance
            elif light.type == "directional":
                colors.append([*light.radiance, 0.0])
                vectors.append([*(-(rotation @ np.asarray(light.vector))), 0.0])
            else:
                colors.append([*light.radiance, 0.0])
                vectors.append([*(self.view_from_world @ np.array([*light.vector, 1.0]))[:3], 1.0])
        self.transform = ViewTransform(self.view_from_world)
        self.defines = {"NUM_LIGHTS": len(colors)}
        if camera.orthographic:
            self.defines["ORTHOGRAPHIC"] = None
        elif camera.depth_mapping == "opengl":
            self.defines["DEPTH_OPENGL"] = None
        if camera.depth_forward:
            self.defines["DEPTH_FORWARD"] = None
        if output_gamma is not None:
            self.defines["OUTPUT_GAMMA"] = float(output_gamma)
        if normals:
            self.defines["OUTPUT_NORMAL"] = None
        if sampling is not None:
            # Points become discs (primitives/sphere_splat.glsl); with sample shading
            # each ray cast fragment runs per sample (common/camera.glsl).
            self.defines["ROUND_POINTS"] = None
            if sampling.mode == "shade":
                self.defines["SAMPLES"] = sampling.count
        self.shadows = shadows
        """The frame's shadows (:class:`~gpuobjects.gl.shadows.FrameShadows`), or None."""
        self.shadow_precise = shadows is not None and shadows.precise and fp64
        """Whether its exact shadow rays are cast in double (``SHADOW_PRECISE``): every object
        is then cast in double (:meth:`precision`), so that each shaded point is."""
        self._light_vectors = np.array(vectors, dtype=np.float64).reshape(-1, 4)
        if shadows is not None:
            self.defines.update(shadows.defines)
        if depth_only:
            # a light's shadow map: every pass writes its depth, shading skipped
            self.defines["DEPTH_ONLY"] = None
        self.mesh_defines = dict(self.defines)
        if mesh_writes_depth:
            self.mesh_defines["MESH_WRITES_DEPTH"] = None
        self.uniforms = {
            "u_half_extent": tuple(map(float, camera.half_extent)),
            "u_resolution": (float(camera.width), float(camera.height)),
            "u_near": float(camera.near),
            "u_far": float(camera.far),
            "u_depth_scale": float(camera.depth_scale),
            "u_clip_from_view": gl_matrix(camera.clip_from_view()),
            "u_world_from_view": gl_matrix(self.world_from_view[:3, :3]),
            "u_ambient": tuple(map(float, ambient)),
        }
        if colors:
            self.uniforms["u_light_color"] = np.array(colors)
            self.uniforms["u_light_vector"] = np.array(vectors)
        if shadows is not None:
            self.uniforms.update(shadows.uniforms)
        # What environment lookups need: the image (bound to its unit by the
        # renderer each frame) or the background colour.
        if environment is not None:
            self.environment_defines = {"HAS_ENVMAP": None}
            self.environment_uniforms = {"u_env_map": ENV_UNIT,
                                         "u_env_intensity": float(environment.env.intensity)}
        else:
            self.environment_defines = {}
            self.environment_uniforms = {"u_env_color": tuple(map(float, background))}

    def for_sample(self, k: int) -> "View":
        """This view for the draw that covers sample ``k`` of every pixel alone (the GL sample
        mask set by the caller): every stage casts through that sample (``SAMPLE_PASS``,
        common/camera.glsl)."""
        view = copy.copy(self)
        view.sample = k
        view.defines = {key: v for key, v in self.defines.items() if key != "SAMPLES"}
        view.defines["SAMPLE_PASS"] = None
        view.mesh_defines = {key: v for key, v in self.mesh_defines.items() if key != "SAMPLES"}
        view.mesh_defines["SAMPLE_PASS"] = None
        view.uniforms = {**self.uniforms, "u_sample_position": tuple(map(float, self.sampling.positions[k]))}
        return view

    def screen_rect(self, lo, hi):
        """The pixels a world-space box from ``lo`` to ``hi`` can cover (x, y, w, h), one pixel
        to spare each side, or None (all) where the box reaches the near plane."""
        cam = self.camera
        corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        v = corners @ self.view_from_world.T
        if np.any(-v[:, 2] <= cam.near):
            return None
        clip = v @ cam.clip_from_view().T
        px = (0.5 * clip[:, :2] / clip[:, 3:] + 0.5) * np.array([cam.width, cam.height])
        x0, y0 = np.maximum(np.floor(px.min(axis=0)) - 1, 0).astype(int)
        x1, y1 = np.minimum(np.ceil(px.max(axis=0)) + 1, [cam.width, cam.height]).astype(int)
        return (int(x0), int(y0), max(int(x1 - x0), 0), max(int(y1 - y0), 0))

    def precision(self, lo, hi, curvature=None, where=None, two_float: bool = False) -> str:
        """The precision an object of world bounds [lo, hi] is cast in this frame
        (:func:`gpuobjects.precision.choose`, or the renderer's fixed one); ``two_float``: the
        pass has a two-float variant for a context without doubles."""
        two_float = two_float and self.two_float
        if self.precision_policy == precision.FLOAT32:
            return precision.FLOAT32
        if self.precision_policy == precision.DOUBLE:
            return precision.DOUBLE if self.fp64 else precision.TWO_FLOAT if two_float else precision.TWIN
        chosen = precision.choose(self.camera, self.view_from_world, lo, hi, curvature=curvature,
                                  double_available=self.fp64, two_float_available=two_float, where=where)
        return precision.DOUBLE if self.shadow_precise else chosen

    @property
    def precise_defines(self) -> dict:
        """What the double variant adds to its defines (both stages: its uniforms are declared in
        each) in this frame: ``SHADOW_PRECISE`` where its exact shadow rays are cast in double."""
        return {"SHADOW_PRECISE": None} if self.shadow_precise else {}

    @property
    def precise_uniforms(self) -> dict:
        """What the double variant adds to the camera's uniforms: its half extents in float64,
        and under ``SHADOW_PRECISE`` the lights' vectors in float64."""
        out = {"u_half_extent_d": np.asarray(self.camera.half_extent, dtype=np.float64)}
        if self.shadow_precise and len(self._light_vectors):
            out["u_light_vector_d"] = self._light_vectors
        return out

    def view_from(self, world_from_object) -> np.ndarray:
        """Camera-relative ``view_from_object`` in float64 (cast once, at upload to GL)."""
        return self.view_from_world @ world_from_object


def material_setup(view: View, material) -> tuple[dict, dict]:
    """The shader defines and uniforms of ``material``: only the features it
    uses (``USE_REFLECTION``, ``USE_REFRACTION`` and, with either, the
    environment), so a plain material compiles none of that code."""
    defines = {}
    uniforms = {
        "u_material_color": tuple(material.color),
        "u_material_specular": float(material.specular),
        "u_material_shininess": float(material.shininess),
    }
    if material.uses_reflection:
        defines["USE_REFLECTION"] = None
        uniforms["u_material_reflect"] = float(material.reflect)
    if material.uses_refraction:
        defines["USE_REFRACTION"] = None
        uniforms["u_material_refract"] = float(material.refract)
        uniforms["u_material_ior"] = float(material.ior)
    if material.uses_environment:
        defines.update(view.environment_defines)
        uniforms.update(view.environment_uniforms)
    return defines, uniforms


class Pass:
    """What every pass shares: the :class:`~gpuobjects.gl.device.Device` it draws with,
    its object and id, the buffers it allocated (memory accounting) and its vertex arrays.

    A pass is built as ``PassClass(device, obj, object_id)`` for the object's
    ``DRAWN_BY`` (:data:`gpuobjects.gl.passes.PASSES`). ``RAY_CAST`` passes take
    extra shader defines in ``draw`` (``OUTPUT_SPANS``, ``BOUND_ONLY``: tests and
    measurements); rasterised meshes do not.
    """

    RAY_CAST = False
    masks_samples = False
    """A ray cast pass that casts the samples of a multisampled frame one draw each, under the
    sample mask, whatever the context (the splat path: its depth is cast per pixel by compute)."""
    per_frame_upload_bytes = 0
    """Bytes sent every frame besides the buffers (a primitive's uniform parameters)."""

    def __init__(self, device: Device, obj, object_id: int):
        self.device = device
        self.ctx = device.ctx
        self.programs = device.programs
        self.obj = obj
        self.object_id = object_id
        self.buffers = Buffers(device.ctx)
        self.vaos = VertexArrays(device.ctx)

    @classmethod
    def memory_need(cls, device: Device, obj, camera, where: str) -> int:
        """Bytes of GPU memory the pass will allocate for ``obj`` at ``camera``'s size
        (``Renderer.check_limits``); raises InputError naming ``where`` for what the
        context cannot hold at all."""
        return 0

    @property
    def upload_bytes(self) -> int:
        return self.buffers.upload_bytes

    def buffer(self, data: np.ndarray) -> moderngl.Buffer:
        return self.buffers.upload(data)

    def memory_bytes(self) -> int:
        return self.buffers.memory_bytes()

    def vertex_array(self, program, *args, **kwargs) -> moderngl.VertexArray:
        """The vertex array binding this pass's buffers to ``program``, made once per program."""
        return self.vaos.get(program, *args, **kwargs)

    def cast_precision(self, view: "View", lo, hi, curvature, extra_defines) -> str:
        """This frame's precision of an object of world bounds [lo, hi], kept in
        ``self.precision`` (float32 for a bound-only draw); at :data:`~gpuobjects.precision.TWIN`
        the twin has drawn the object already (every ray-cast pass has the two-float variant)."""
        self.precision = precision.FLOAT32 if "BOUND_ONLY" in extra_defines else \
            view.precision(lo, hi, curvature, where=f"object[{self.object_id - 1}] ({self.obj.TYPE})",
                           two_float=True)
        if self.precision == precision.TWIN:
            self.twin_cast(view, lo, hi)
        return self.precision

    def twin_cast(self, view: "View", lo, hi) -> None:
        """Draw the object through its float64 twin on the CPU: a view that needs double on a
        context without it (:mod:`gpuobjects.gl.twin_pass`)."""
        if getattr(self, "_twin", None) is None:
            from .twin_pass import TwinCast

            self._twin = TwinCast(self.device, self.obj, self.object_id)
        self._twin.draw(view, lo, hi)

    def bound_only(self, view: "View") -> None:
        """Draw only the bounding area, each fragment counting itself (ray-cast passes)."""
        self.draw(view, BOUND_ONLY=None)

    def release(self):
        if getattr(self, "_twin", None) is not None:
            self._twin.release()
            self._twin = None
        self.vaos.release()
        self.buffers.release()

"""GPU Objects inside pyrender scenes, in pyrender's own framebuffer.

:class:`OffscreenRenderer` stands in for ``pyrender.OffscreenRenderer``: its
``render(scene, objects)`` runs pyrender's whole frame (its meshes, lights,
shadows, materials) and, after pyrender's mesh pass and before pyrender reads
the frame back, ray casts the GPU Objects into pyrender's multisampled
framebuffer through the same EGL context. Each GPU Object fragment writes
its exact depth in pyrender's own depth mapping (OpenGL's standard
projection, ``Camera(depth_mapping="opengl")``) and is depth-tested against
pyrender's meshes, so the two occlude each other per pixel; the colour is
encoded as pyrender encodes its own (``pow(linear, 1 / 2.2)``).

It returns what pyrender returns, in pyrender's conventions (``uint8`` RGB
or RGBA colour, ``float32`` depth along the viewing axis, 0 where nothing was
drawn), except that the depth is converted from the raw depth buffer through
the camera's projection in float64, correct for orthographic cameras too
(pyrender 0.1.45 converts every camera's depth with the perspective formula).

What the GPU Objects see of the pyrender scene: the main camera (perspective
with square pixels, orthographic, or centred intrinsics), and its lights,
converted by :func:`lights_from_pyrender` (or ``lights=`` of your own). Under
``RenderFlags.SHADOWS_DIRECTIONAL`` / ``SHADOWS_SPOT`` they are drawn into pyrender's
shadow maps after its meshes (:func:`shadow_camera`) and read them back when shaded
(:func:`received_shadows`): they cast onto pyrender's meshes and receive their shadows.

Contexts: pyrender makes its EGL context current and, on ``delete()``,
terminates the EGL display, which on Mesa is the display every other EGL
context of the process (gpuobjects' own included) lives on. This class puts
the caller's current context back after every call and deletes its pyrender
context without terminating the display.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import warnings

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import moderngl  # noqa: E402
import numpy as np  # noqa: E402
import pyrender  # noqa: E402
from OpenGL import GL as gl  # noqa: E402  (pyrender's own GL binding)

from .camera import Camera  # noqa: E402
from .lighting import Light  # noqa: E402
from .scene import Scene  # noqa: E402

OUTPUT_GAMMA = 2.2
"""pyrender's mesh shader writes ``pow(colour, 1 / 2.2)`` (pyrender/shaders/mesh.frag)."""

INFINITE_FAR = 1e18
"""A pyrender perspective camera without ``zfar`` is an infinite projection:
the far distance, in multiples of ``znear``, at which ``far / (far - near)``
rounds to 1 in float64, so the mapping equals pyrender's ``1 - near / d``."""

_EGL_DRAW, _EGL_READ = 0x3059, 0x305A


class _Egl:
    """The calling thread's current EGL context, saved and put back (ctypes on libEGL)."""

    def __init__(self):
        lib = ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1")
        for name in ("eglGetCurrentContext", "eglGetCurrentDisplay", "eglGetCurrentSurface", "eglGetProcAddress"):
            getattr(lib, name).restype = ctypes.c_void_p
        lib.eglGetCurrentSurface.argtypes = [ctypes.c_int]
        lib.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        lib.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
        lib.eglMakeCurrent.restype = ctypes.c_uint
        lib.eglDestroyContext.argtypes = [ctypes.c_void_p] * 2
        self.lib = lib

    def current(self) -> tuple:
        lib = self.lib
        return (lib.eglGetCurrentDisplay(), lib.eglGetCurrentSurface(_EGL_DRAW),
                lib.eglGetCurrentSurface(_EGL_READ), lib.eglGetCurrentContext())

    def make_current(self, state) -> None:
        display, draw, read, context = state
        if display is None:
            return      # nothing was current
        self.lib.eglMakeCurrent(display, draw, read, context)


class _Loader:
    """moderngl's loader for the current EGL context (``moderngl.init_context``)."""

    def __init__(self, egl: _Egl):
        self.egl = egl

    def load_opengl_function(self, name: str) -> int:
        return self.egl.lib.eglGetProcAddress(name.encode()) or 0

    def __enter__(self):
        pass

    def __exit__(self, *args):
        pass

    def release(self):
        pass


def _rigid_pose(pose, what: str) -> np.ndarray:
    pose = np.asarray(pose, dtype=np.float64)
    rotation = pose[:3, :3]
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-6) or np.linalg.det(rotation) < 0:
        raise ValueError(f"the {what} node's pose must be a rotation and a translation (no scale or mirror)")
    return pose


def camera_from_pyrender(scene: "pyrender.Scene", width: int, height: int) -> Camera:
    """The gpuobjects :class:`Camera` of ``scene``'s main camera node, seen at
    ``width`` x ``height`` pixels, in pyrender's depth mapping.

    Raises ValueError for what a gpuobjects camera cannot be: non-square
    pixels, an off-centre intrinsics camera, a scaled camera pose.
    """
    node = scene.main_camera_node
    if node is None:
        raise ValueError("the pyrender scene has no camera node")
    pose = _rigid_pose(scene.get_pose(node), "camera")
    eye, forward, up = pose[:3, 3], -pose[:3, 2], pose[:3, 1]
    cam = node.camera
    near = float(cam.znear)
    far = float(cam.zfar) if getattr(cam, "zfar", None) is not None else near * INFINITE_FAR
    common = dict(eye=eye, target=eye + forward, up=up, near=near, far=far, resolution=(width, height),
                  depth_mapping="opengl")
    aspect = width / height
    if isinstance(cam, pyrender.PerspectiveCamera):
        if cam.aspectRatio is not None and not np.isclose(cam.aspectRatio, aspect, rtol=1e-9, atol=0.0):
            raise ValueError(f"the camera's aspectRatio {cam.aspectRatio:g} differs from the viewport's "
                             f"{width} / {height}: gpuobjects draws square pixels only")
        return Camera(**common, fov_y=float(np.degrees(cam.yfov)))
    if isinstance(cam, pyrender.OrthographicCamera):
        # pyrender rescales xmag to the viewport (xmag = aspect * ymag): only ymag counts
        return Camera(**common, projection="orthographic", view_height=2.0 * float(cam.ymag))
    if isinstance(cam, pyrender.IntrinsicsCamera):
        centred = np.isclose(cam.cx, width / 2.0, rtol=0, atol=1e-9 * width) and \
            np.isclose(cam.cy, height / 2.0, rtol=0, atol=1e-9 * height)
        if not centred or not np.isclose(cam.fx, cam.fy, rtol=1e-9, atol=0.0):
            raise ValueError("an IntrinsicsCamera must have fx == fy and the principal point at the "
                             f"image centre ({width / 2:g}, {height / 2:g}); got fx {cam.fx:g}, fy {cam.fy:g}, "
                             f"cx {cam.cx:g}, cy {cam.cy:g}")
        return Camera(**common, fov_y=float(np.degrees(2.0 * np.arctan(0.5 * height / cam.fy))))
    raise ValueError(f"unsupported pyrender camera type {type(cam).__name__}")


def lights_from_pyrender(scene: "pyrender.Scene", objects=()) -> tuple[Light, ...]:
    """gpuobjects lights for ``scene``'s lights, matched to pyrender's shading.

    pyrender's diffuse term is ``radiance * albedo / pi * n.l`` with
    ``radiance = colour * intensity`` (divided by the squared distance for
    point and spot lights); gpuobjects' is ``colour * intensity * albedo *
    n.l``. So a directional light keeps its direction with ``intensity /
    pi``. gpuobjects' point lights do not fall off: a point or spot light
    becomes a point light at its position with ``intensity / (pi r^2)``, ``r``
    its distance to the centre of ``objects``' bounds (exact at that centre;
    spot cones are not modelled). ``scene.ambient_light`` is added the same
    way in both.
    """
    lights = []
    ambient = np.asarray(scene.ambient_light, dtype=np.float64)
    if np.any(ambient > 0.0):
        peak = float(ambient.max())
        lights.append(Light("ambient", tuple(map(float, ambient / peak)), peak))
    centre = None
    if objects:
        lo = np.min([o.bounds()[0] for o in objects], axis=0)
        hi = np.max([o.bounds()[1] for o in objects], axis=0)
        centre = 0.5 * (lo + hi)
    for node in scene.light_nodes:
        light = node.light
        pose = _rigid_pose(scene.get_pose(node), "light")
        color = tuple(map(float, np.asarray(light.color, dtype=np.float64)))
        if isinstance(light, pyrender.DirectionalLight):
            lights.append(Light("directional", color, float(light.intensity) / np.pi,
                                tuple(map(float, -pose[:3, 2]))))
        else:   # PointLight, SpotLight
            position = pose[:3, 3]
            r2 = float(np.sum((position - centre) ** 2)) if centre is not None else 1.0
            lights.append(Light("point", color, float(light.intensity) / (np.pi * max(r2, 1e-300)),
                                tuple(map(float, position))))
    return tuple(lights)


def _fill_mesh_bounds(scene: "pyrender.Scene") -> None:
    """Give each of ``scene``'s meshes its bounds as pyrender 0.1.45 computes them: its
    ``Mesh.bounds`` uses ``np.infty``, gone from NumPy 2, and the shadow maps read the scene's
    bounds, so without this any ``RenderFlags.SHADOWS_*`` frame raises AttributeError."""
    for node in scene.mesh_nodes:
        mesh = node.mesh
        if getattr(mesh, "_bounds", None) is None:
            lo = np.min([p.bounds[0] for p in mesh.primitives], axis=0)
            hi = np.max([p.bounds[1] for p in mesh.primitives], axis=0)
            mesh._bounds = np.array([lo, hi], dtype=np.float64)


def shadow_camera(scene: "pyrender.Scene", light_node) -> Camera:
    """Our camera of the shadow map pyrender draws for ``light_node`` (its
    ``_get_light_cam_matrices``: a directional light's orthographic camera at the scene's
    centroid moved back by its scale, a spot light's perspective one at the light), in
    pyrender's depth mapping (OpenGL's; orthographic the same as ours)."""
    from pyrender.constants import SHADOW_TEX_SZ

    light = light_node.light
    pose = _rigid_pose(scene.get_pose(light_node), "light").copy()
    s = scene.scale
    pcam = light._get_shadow_camera(s)
    forward = -pose[:3, 2]
    if isinstance(light, pyrender.DirectionalLight):
        pose[:3, 3] = scene.centroid - forward * s
    eye = pose[:3, 3]
    size = (SHADOW_TEX_SZ, SHADOW_TEX_SZ)
    if isinstance(pcam, pyrender.OrthographicCamera):
        return Camera(eye=eye, target=eye + forward, up=pose[:3, 1], projection="orthographic",
                      view_height=2.0 * pcam.ymag, near=pcam.znear, far=pcam.zfar, resolution=size)
    return Camera(eye=eye, target=eye + forward, up=pose[:3, 1], fov_y=float(np.degrees(pcam.yfov)),
                  near=pcam.znear, far=pcam.zfar, resolution=size, depth_mapping="opengl")


def received_shadows(ctx, shadowed, camera: Camera):
    """The frame's shadows (:class:`gpuobjects.gl.shadows.FrameShadows`) read from pyrender's
    maps: ``shadowed`` = (light index among the non-ambient lights, our camera of its map,
    pyrender's texture) per light pyrender drew a map for; None when none."""
    from .gl.shadows import UNIT0, FrameShadows
    from .gl.shaders import gl_matrix

    if not shadowed:
        return None
    out = FrameShadows()
    out.defines["USE_SHADOWS"] = None
    world_from_view = camera.world_from_view()
    for k, (index, cam, texture) in enumerate(shadowed):
        out.defines[f"SHADOW_{k}"] = index
        out.defines[f"SHADOW_MAP_{k}"] = None
        if not cam.orthographic:
            out.defines[f"SHADOW_PERSPECTIVE_{k}"] = None
        hx, hy = cam.half_extent
        out.uniforms[f"u_shadow_from_view_{k}"] = gl_matrix(cam.view_from_world() @ world_from_view)
        out.uniforms[f"u_shadow_proj_{k}"] = (float(hx), float(hy), float(cam.near), float(cam.far))
        out.uniforms[f"u_shadow_map_{k}"] = UNIT0 + k
        out.maps.append((UNIT0 + k, _External(ctx.external_texture(texture._texid, cam.resolution, 1, 0, "f4"))))
    return out


class _External:
    """A texture another renderer owns, bound like a shadow map (never released here)."""

    def __init__(self, texture):
        self.texture = texture


def _objects_of(objects) -> tuple:
    if isinstance(objects, Scene):
        return tuple(objects.objects)
    return tuple(objects)


class OffscreenRenderer:
    """``pyrender.OffscreenRenderer`` that also draws GPU Objects, exactly occluded.

    Parameters
    ----------
    viewport_width, viewport_height : int
    point_size : float
        As pyrender's.
    sphere_path : {"auto", "quads", "points", "splat"}
        How sphere sets are drawn (:class:`gpuobjects.Renderer`).

    Use it as a context manager, or call :meth:`delete` when done.
    """

    def __init__(self, viewport_width: int, viewport_height: int, point_size: float = 1.0, *,
                 sphere_path: str = "auto"):
        from .gl.renderer import Renderer

        self._egl = _Egl()
        self._pyrender = None
        self._uploaded = None       # (objects, GpuScene)
        self.renderer = None
        caller = self._egl.current()
        made = False
        try:
            self._pyrender = pyrender.OffscreenRenderer(viewport_width, viewport_height, point_size)
            self._pyrender._platform.make_current()
            self._own = self._egl.current()
            moderngl.init_context(_Loader(self._egl))
            self.ctx = moderngl.get_context()
            self.renderer = Renderer(self.ctx, depth_mode="frag_depth", sphere_path=sphere_path)
            made = True
        finally:
            self._egl.make_current(caller)
            if not made:        # whatever was made is freed, and the error goes on
                self.delete()

    # -- pyrender's interface -------------------------------------------------
    @property
    def viewport_width(self) -> int:
        return self._pyrender.viewport_width

    @viewport_width.setter
    def viewport_width(self, value: int) -> None:
        self._pyrender.viewport_width = value

    @property
    def viewport_height(self) -> int:
        return self._pyrender.viewport_height

    @viewport_height.setter
    def viewport_height(self, value: int) -> None:
        self._pyrender.viewport_height = value

    @property
    def gl_renderer(self) -> str:
        return self.renderer.gl_renderer

    def render(self, scene: "pyrender.Scene", objects=(), flags=pyrender.RenderFlags.NONE, seg_node_map=None, *,
               lights=None):
        """Render ``scene`` with ``objects`` (gpuobjects objects, or a
        :class:`gpuobjects.Scene` whose objects are used) in it.

        Returns what ``pyrender.OffscreenRenderer.render`` returns: ``(color,
        depth)``, or ``depth`` alone with ``RenderFlags.DEPTH_ONLY``; depth is
        the distance along the viewing axis, 0 where nothing was drawn.
        ``lights`` (gpuobjects :class:`Light`) replace the conversion of the
        scene's lights (:func:`lights_from_pyrender`).
        """
        if flags & pyrender.RenderFlags.SEG:
            raise ValueError("RenderFlags.SEG is not supported with GPU Objects (they have no scene node)")
        objects = _objects_of(objects)
        width, height = self.viewport_width, self.viewport_height
        camera = camera_from_pyrender(scene, width, height)
        if lights is None:
            lights = lights_from_pyrender(scene, objects)
        caller = self._egl.current()
        self._pyrender._platform.make_current()
        try:
            self.renderer.check_limits(Scene(camera, objects), camera)     # before any upload or draw
            gpu_scene = self._upload(objects, camera)
            inner = self._pyrender._renderer
            read_back = inner._read_main_framebuffer
            raw = {}

            shadowed = []          # (light index among the non-ambient, our camera of its map, its texture)
            shadow_pass = inner._shadow_mapping_pass
            wanted = flags & (pyrender.RenderFlags.SHADOWS_DIRECTIONAL | pyrender.RenderFlags.SHADOWS_SPOT)

            def shadow_pass_then_cast(pscene, light_node, pflags):
                # pyrender's meshes are in the light's map; GPU Objects go in with the same mapping
                shadow_pass(pscene, light_node, pflags)
                cam = shadow_camera(pscene, light_node)
                if gpu_scene.passes:
                    fbo = self.ctx.detect_framebuffer(inner._shadow_fb)
                    self.renderer.draw_over(gpu_scene, cam, fbo, lights=())
                shadowed.append((list(pscene.light_nodes).index(light_node), cam, light_node.light.shadow_texture))

            def draw_then_read(pscene, pflags):
                # pyrender's mesh pass is done; its multisampled framebuffer is bound
                if gpu_scene.passes:
                    fbo = self.ctx.detect_framebuffer(inner._main_fb_ms)
                    self.renderer.draw_over(gpu_scene, camera, fbo, lights=lights, output_gamma=OUTPUT_GAMMA,
                                            shadows=received_shadows(self.ctx, shadowed, camera))
                out = read_back(pscene, pflags)
                # read_back resolved the samples into _main_fb: its depth, raw, read
                # as pyrender reads it (moderngl's read would leave the FBO's read buffer at GL_NONE)
                gl.glBindFramebuffer(gl.GL_READ_FRAMEBUFFER, inner._main_fb)
                raw["depth"] = np.frombuffer(gl.glReadPixels(0, 0, width, height, gl.GL_DEPTH_COMPONENT,
                                                             gl.GL_FLOAT), dtype=np.float32)
                return out

            inner._read_main_framebuffer = draw_then_read
            if wanted:
                _fill_mesh_bounds(scene)
                inner._shadow_mapping_pass = shadow_pass_then_cast
            try:
                out = self._pyrender.render(scene, flags, seg_node_map)
            finally:
                del inner._read_main_framebuffer
                if wanted:
                    del inner._shadow_mapping_pass
        finally:
            self._egl.make_current(caller)
        window = raw["depth"].reshape(height, width)[::-1]
        depth = camera.view_depth(window)
        depth = np.where(np.isfinite(depth), depth, 0.0).astype(np.float32)
        if flags & pyrender.RenderFlags.DEPTH_ONLY:
            return depth
        return out[0], depth

    def _upload(self, objects: tuple, camera: Camera):
        if self._uploaded is None or len(self._uploaded[0]) != len(objects) or \
                any(a is not b for a, b in zip(self._uploaded[0], objects)):
            if self._uploaded is not None:
                self._uploaded[1].release()
                self._uploaded = None
            self._uploaded = (objects, self.renderer.prepare(Scene(camera, objects)))
        return self._uploaded[1]

    def delete(self) -> None:
        """Free the GL resources and the pyrender context, leaving the EGL
        display (shared by the process's other contexts) initialised."""
        if self._pyrender is None:
            return
        caller = self._egl.current()
        own = getattr(self, "_own", None)
        try:
            if own is None and self._pyrender._platform is not None:
                self._pyrender._platform.make_current()
                own = self._egl.current()
            if own is not None:
                self._egl.make_current(own)
                if self._uploaded is not None:
                    self._uploaded[1].release()
                if self.renderer is not None:
                    self.renderer.release()
                if self._pyrender._renderer is not None:
                    self._pyrender._renderer.delete()
                display, _, _, context = own
                self._egl.lib.eglMakeCurrent(display, None, None, None)
                self._egl.lib.eglDestroyContext(display, context)
        finally:
            # pyrender's own delete (also run by its __del__) would eglTerminate the display
            self._pyrender._renderer = None
            self._pyrender._platform = None
            self._pyrender = None
            self._uploaded = None
            if own is None or caller[3] != own[3]:
                self._egl.make_current(caller)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.delete()

    def __del__(self):
        if getattr(self, "_pyrender", None) is not None:
            warnings.warn("gpuobjects.pyrender.OffscreenRenderer was not deleted: call delete() or use it "
                          "as a context manager", ResourceWarning, stacklevel=2)
            self.delete()


def render(scene: "pyrender.Scene", objects=(), width: int = 640, height: int = 480, **kwargs):
    """One frame of ``scene`` with ``objects``: ``(color, depth)`` as :meth:`OffscreenRenderer.render`."""
    with OffscreenRenderer(width, height) as r:
        return r.render(scene, objects, **kwargs)


__all__ = ["OffscreenRenderer", "camera_from_pyrender", "lights_from_pyrender", "render"]

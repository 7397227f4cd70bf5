"""The sphere-set pass: one ``vec4`` per sphere, drawn by instanced quads, by
points, or by the compute splat path (gpuobjects/gl/sphere_splat.py)."""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import InputError
from ..precision import DOUBLE, FLOAT32, TWIN, TWO_FLOAT
from . import two_float
from .device import Device, PassOptions
from .shaders import COMPUTE_VERSION, GLSL_VERSION, PRECISE_VERSION, gl_matrix, gl_matrix64
from .sphere_cells import SetCells, group_bounds, point_groups
from .sphere_splat import QUADS, SplatPath, UploadedSet
from .view import Pass, View, material_setup, translate


POINT_DISC = 1.415
"""primitives/sphere_splat.glsl's POINT_DISC (1.4143), rounded up: what the quads may leave out."""


def _size(n: int) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} bytes"


class SpherePass(Pass):
    """A sphere set (or one sphere, as a set of one: ``obj.as_sphere_set()``), one
    ``vec4`` (16 bytes) per sphere, by one of three paths (:meth:`path_for`).

    * ``quads``: instanced quads (the paper's Algorithm 3 square per sphere),
      ray cast per fragment;
    * ``points``: one point per sphere, the square around its box of pixels,
      ray cast by the quads' fragment shader (``passes/spheres_points.vert``),
      and the quads for the spheres GL would not draw whole as a point
      (:class:`~gpuobjects.gl.device.PointsOptions`);
    * ``splat``: the compute path, :class:`~gpuobjects.gl.sphere_splat.SplatPath`
      (``self.splat``): exact depth per pixel from one invocation per sphere,
      then one shading pass. Needs GL 4.3; a frame whose per-pixel buffers
      exceed the storage limit is drawn by quads.

    A frame whose view needs double precision (:mod:`gpuobjects.precision`) is drawn by
    the quads in double whatever the path: the spheres kept float64 (32 bytes each,
    uploaded on the first such frame), the bound and the cast in double.

    All give the same depth and coverage (tests/test_spheres.py). The spheres
    are stored sorted by the splat path's cells (``order``), whatever the path.
    """

    VERTEX, FRAGMENT = QUADS
    POINTS = "passes/spheres_points.vert"
    RAY_CAST = True
    PATHS = ("quads", "points", "splat")

    def __init__(self, device: Device, obj, object_id):
        super().__init__(device, obj, object_id)
        spheres = obj.as_sphere_set()
        options = device.options
        self.path = self.path_for(device, spheres)
        self.points_options = options.points
        self.count = len(spheres)
        self.world_from_object = translate(spheres.anchor)
        cells = self.cells = SetCells.of(spheres, options.splat.cell_spheres)
        self.order = cells.order
        """The set's sphere at each position of the GPU's copy (sorted by cell): the splat path's
        per-pixel index i + 1 names sphere ``order[i]``."""
        packed = spheres.pack()[self.order]
        self.instances = self.buffer(packed)
        colors = spheres.pack_colors()
        self.colors = None if colors is None else self.buffer(colors[self.order])
        """Per-sphere colours (4 bytes each, the cells' order; ``SET_COLORS``), or None."""
        self.spheres = spheres
        self.instances_double = None       # the spheres in float64, made on the first precise frame
        self.precision = FLOAT32
        self.storage_limit = device.limits.storage_block if device.limits.has_compute else None
        uploaded = UploadedSet(self.instances, self.count, self.world_from_object, obj.material, object_id,
                               obj.bounds(), cells, packed, self.colors)
        self.splat = SplatPath(device, self.buffers, uploaded, options.splat) if self.path == "splat" else None
        # auto's splat sets may draw a frame by points (frame_path_for)
        self.points_frames = self.path == "splat" and options.sphere_path == "auto"
        self.group_bounds = group_bounds(packed, cells.flat) if self.path == "points" or self.points_frames \
            else None
        """The points path: per work group of the cells' order, its bounding sphere (quad_runs)."""
        self.frame_path = None
        """The path the last frame was drawn by (``auto``'s splat sets: splat or points)."""

    @property
    def masks_samples(self) -> bool:
        return self.splat is not None

    @staticmethod
    def path_for(device: Device, spheres) -> str:
        """The path a set is drawn by (:class:`~gpuobjects.gl.device.PassOptions`)."""
        options, limits = device.options, device.limits
        if options.sphere_path != "auto":
            return options.sphere_path
        if limits.has_splat and len(spheres) >= options.splat_min_spheres and \
                limits.storage_block >= options.splat_min_block:
            return "splat"
        return "points" if len(spheres) >= options.points_min_spheres else "quads"

    @classmethod
    def memory_need(cls, device: Device, obj, camera, where) -> int:
        spheres = obj.as_sphere_set()
        n = len(spheres)
        options, limits = device.options, device.limits
        per_sphere = 16 + (4 if spheres.colors is not None else 0)
        if cls.path_for(device, spheres) != "splat":
            return per_sphere * n
        if limits.storage_block < options.splat_min_block:
            raise InputError(f"the splat path binds the set in windows of at least 128 spheres "
                             f"({_size(options.splat_min_block)}); this GL context's "
                             f"GL_MAX_SHADER_STORAGE_BLOCK_SIZE is {_size(limits.storage_block)}: use "
                             f"--sphere-path points (or auto, which takes points here)", where=where)
        return per_sphere * n + SplatPath.splat_memory(n, camera.width, camera.height, limits.storage_block, options.splat)

    def draw(self, view: View, **extra_defines) -> None:
        lo, hi = self.spheres.bounds()
        if self.cast_precision(view, lo, hi, self.spheres.curvature_radius(), extra_defines) == TWIN:
            self.frame_path = "twin"
            return
        if self.precision in (DOUBLE, TWO_FLOAT):
            self.frame_path = "quads"
            self.draw_precise(view, **extra_defines)
            return
        per_pixel = 4 * view.camera.width * view.camera.height
        fits = self.storage_limit is None or per_pixel <= self.storage_limit
        self.frame_path = self.frame_path_for(view) if not extra_defines else "quads"
        if self.frame_path == "splat" and not fits:
            self.frame_path = "quads"
        if self.frame_path == "splat":
            if self.splat.draw(view):
                self.draw_raster(view)
        else:
            self.draw_raster(view, points=self.frame_path == "points", **extra_defines)

    def frame_path_for(self, view: View) -> str:
        """The path of this frame: the set's, but for ``auto``'s splat sets, points where the
        frame's spheres (estimated per cell, :meth:`SetCells.overdraw`) are tiny and few, or
        mostly wider than the splat path casts (``PassOptions.splat_small_spheres``). Points and
        the splat path give the same frame within the paths' 1/255."""
        if not self.points_frames:
            return self.path
        options = self.device.options
        cam = view.camera
        rect = view.screen_rect(*self.spheres.bounds())
        area = float(rect[2] * rect[3]) if rect is not None else float(cam.width * cam.height)
        mean = self.cells.overdraw(cam, rect) * area / self.count       # pixels per sphere
        wide = options.splat_wide_fraction * np.pi * (options.splat.max_side / 2.0) ** 2
        if mean > wide or (self.count < options.splat_small_spheres and mean < options.splat_min_area):
            return "points"
        return "splat"

    def _material(self, view: View) -> tuple[dict, dict]:
        """The material's defines and uniforms, and ``SET_COLORS`` for a set with colours."""
        defines, uniforms = material_setup(view, self.obj.material)
        if self.colors is not None:
            defines = {**defines, "SET_COLORS": None}
        return defines, uniforms

    def _attributes(self, per_instance: str, program) -> list:
        """The vertex arrays' attributes: the spheres and, where given and read (BOUND_ONLY
        does not), their colours."""
        out = [(self.instances, "4f" + per_instance, "a_sphere")]
        if self.colors is not None and "a_color" in program.members:
            out.append((self.colors, "u" + per_instance, "a_color"))
        return out

    def draw_raster(self, view: View, points: bool = False, **extra_defines) -> None:
        """The set by instanced quads, or (``points``) by points and the quads for the
        spheres GL would not draw whole as a point."""
        defines, uniforms = self._material(view)
        # GLSL 4.20 declares conservative depth (reversed Z only: depth_less)
        conservative = self.device.options.conservative_depth and self.device.limits.version >= 420 \
            and not view.camera.depth_forward
        if conservative:
            defines = {**defines, "CONSERVATIVE_DEPTH": None}
        version = COMPUTE_VERSION if conservative else GLSL_VERSION
        common = dict(**view.uniforms, **uniforms, u_object_id=self.object_id,
                      u_view_from_object=gl_matrix(view.view_from(self.world_from_object)))
        max_point_size = self.device.limits.max_point_size
        half = self.points_options.half
        if points and half != "quads":
            # one point per sphere that GL draws whole as a point, then quads for the rest
            program = self.programs.get(self.POINTS, self.FRAGMENT, {**view.defines, **defines}, version=version)
            program.set(**common, u_max_point_size=max_point_size)
            self.ctx.enable(moderngl.PROGRAM_POINT_SIZE)
            try:
                self.vertex_array(program, self._attributes("", program)).render(moderngl.POINTS, vertices=self.count)
            finally:
                self.ctx.disable(moderngl.PROGRAM_POINT_SIZE)
        runs = [(0, self.count)]
        if points:
            if half == "points":
                return
            extra_defines = {"SPHERES_NOT_POINTS": None}
            common["u_max_point_size"] = max_point_size
            if self.points_options.skip_point_groups:
                # multisampled, points are discs POINT_DISC times the square (ROUND_POINTS)
                runs = self.quad_runs(view, max_point_size / POINT_DISC if view.sampling else max_point_size)
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **defines, **extra_defines},
                                    version=version)
        program.set(**common)
        attributes = self._attributes("/i", program)
        vao = self.vertex_array(program, attributes)
        location = program.prog["a_sphere"].location
        color_location = program.prog["a_color"].location if len(attributes) > 1 else None
        for first, count in runs:
            vao.bind(location, "f", self.instances, "4f", offset=16 * first, divisor=1)
            if color_location is not None:
                vao.bind(color_location, "i", self.colors, "u", offset=4 * first, divisor=1)
            vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=count)

    def draw_precise(self, view: View, **extra_defines) -> None:
        """The set by instanced quads cast in double (``PRECISE`` in both stages), or in two-float
        (the same rewritten onto floats, gpuobjects/gl/two_float.py) on a context without doubles."""
        two = self.precision == TWO_FLOAT
        if self.instances_double is None:      # (a renderer's context has doubles or not: one of the two)
            packed = np.empty((self.count, 4), dtype=np.float64)
            packed[:, :3] = self.spheres.centers - self.spheres.anchor
            packed[:, 3] = self.spheres.radii
            data, layout, names = two_float.split_attributes(packed[self.order], "4f", ("a_sphere",)) if two \
                else (packed[self.order], "4f8", ("a_sphere",))
            self.instances_double = (self.buffer(data), layout, names)
        buffer, layout, names = self.instances_double
        defines, uniforms = self._material(view)
        variant = {"PRECISE": None, "TWO_FLOAT": None} if two else {"PRECISE": None, **view.precise_defines}
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **defines, **extra_defines, **variant},
                                    version=GLSL_VERSION if two else PRECISE_VERSION)
        program.set(**view.uniforms, **view.precise_uniforms, **uniforms, u_object_id=self.object_id,
                    u_view_from_object_d=gl_matrix64(view.view_from(self.world_from_object)))
        attributes = [(buffer, layout + "/i", *names)] + self._attributes("/i", program)[1:]
        vao = self.vertex_array(program, attributes)
        vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=self.count)

    def quad_runs(self, view: View, max_point_size: float) -> list[tuple[int, int]]:
        """(first sphere, count) of the runs of the set the points path's quads must cover: the
        work groups whose spheres are not all surely points
        (:func:`~gpuobjects.gl.sphere_cells.point_groups`), neighbours merged, and beyond
        ``max_quad_runs`` runs the shortest gaps between them closed (their spheres' quad
        vertices then run and cull themselves, as without the skip)."""
        flat = self.cells.flat
        most = self.points_options.max_quad_runs
        need = ~point_groups(self.group_bounds, view.view_from(self.world_from_object), view.camera,
                             max_point_size)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], need.astype(np.int8), [0]])))
        first = flat[edges[0::2], 0].astype(np.int64)                  # groups tile the sorted set
        last = edges[1::2] - 1
        end = flat[last, 0].astype(np.int64) + (flat[last, 1] & 0xFF)
        if len(first) > most:
            keep = np.sort(np.argsort(first[1:] - end[:-1], kind="stable")[len(first) - most:])
            first, end = first[np.concatenate([[0], keep + 1])], end[np.concatenate([keep, [len(end) - 1]])]
        return [(int(a), int(b - a)) for a, b in zip(first, end)]


__all__ = ["PassOptions", "SpherePass"]

"""The sphere-set pass: one ``vec4`` per sphere, drawn by instanced quads, by
points, or by the compute splat path (gpuobjects/gl/sphere_splat.py)."""

from __future__ import annotations

import moderngl
import numpy as np

from ..primitives import SphereSet
from .shaders import COMPUTE_VERSION, GLSL_VERSION, gl_matrix
from .sphere_cells import SetCells, group_bounds, point_groups
from .sphere_splat import SplatPath
from .view import Pass, View, material_setup, translate


class SpherePass(Pass):
    """A sphere set, one ``vec4`` (16 bytes) per sphere, by one of three paths.

    * ``quads``: instanced quads (the paper's Algorithm 3 square per sphere),
      ray cast per fragment;
    * ``points``: one point per sphere, the square around its box of pixels,
      ray cast by the quads' fragment shader (``passes/spheres_points.vert``),
      and the quads for the spheres GL would not draw whole as a point;
    * ``splat``: the compute path, :class:`~gpuobjects.gl.sphere_splat.SplatPath`
      (``self.splat``): exact depth per pixel from one invocation per sphere,
      then one shading pass. Needs GL 4.3; a frame whose per-pixel buffers
      exceed the storage limit is drawn by quads.

    All give the same depth and coverage (tests/test_spheres.py). The spheres
    are stored sorted by the splat path's cells (``order``), whatever the path.
    """

    VERTEX = "passes/spheres.vert"
    FRAGMENT = "passes/spheres.frag"
    POINTS = "passes/spheres_points.vert"
    RAY_CAST = True
    CONSERVATIVE = True
    """Quads in front of their hits with depth_less declared (GLSL 4.20, perspective)."""
    PATHS = ("quads", "points", "splat")

    SKIP_POINT_GROUPS = True
    """The points path's quads leave out the work groups whose spheres are all surely points
    (their vertices would only cull themselves), in at most ``MAX_QUAD_RUNS`` draws."""
    MAX_QUAD_RUNS = 64

    POINTS_HALF = None
    """Tests: ``"points"`` or ``"quads"``, the points path draws that half of its set alone."""

    def __init__(self, ctx, programs, obj: SphereSet, object_id, path: str = "quads", max_side: float = 32.0,
                 storage_limit: int | None = None, *, raw):
        super().__init__(ctx, programs, obj, object_id)
        if path not in self.PATHS:
            raise ValueError(f"unknown sphere path {path!r}")
        self.storage_limit = storage_limit
        self.raw = raw
        self.path = path
        self.max_side = float(max_side)
        self.count = len(obj)
        self.world_from_object = translate(obj.anchor)
        cells = self.cells = SetCells.of(obj, SplatPath.CELL_SPHERES)
        self.order = cells.order
        """The set's sphere at each position of the GPU's copy (sorted by cell): the splat path's
        per-pixel index i + 1 names sphere ``order[i]``."""
        packed = obj.pack()[self.order]
        self.instances = self.buffer(packed)
        self.splat = SplatPath(self, cells, packed) if path == "splat" else None
        self.group_bounds = group_bounds(packed, cells.flat) if path == "points" else None
        """The points path: per work group of the cells' order, its bounding sphere (quad_runs)."""
        self._max_point_size = None

    def reserve(self, size: int) -> moderngl.Buffer:
        buf = self.ctx.buffer(reserve=size)
        self.buffers.append(buf)
        return buf

    def draw(self, view: View, **extra_defines) -> None:
        per_pixel = 4 * view.camera.width * view.camera.height
        fits = self.storage_limit is None or per_pixel <= self.storage_limit
        if self.splat is not None and not extra_defines and fits:
            self.splat.draw(view)
        else:
            self.draw_raster(view, points=self.path == "points" and not extra_defines, **extra_defines)

    def draw_raster(self, view: View, points: bool = False, **extra_defines) -> None:
        """The set by instanced quads, or (``points``) by points and the quads for the
        spheres GL would not draw whole as a point."""
        defines, uniforms = material_setup(view, self.obj.material)
        # GLSL 4.20 declares conservative depth (reversed Z only: depth_less)
        conservative = self.CONSERVATIVE and self.ctx.version_code >= 420 and not view.camera.depth_forward
        if conservative:
            defines = {**defines, "CONSERVATIVE_DEPTH": None}
        version = COMPUTE_VERSION if conservative else GLSL_VERSION
        common = dict(**view.uniforms, **uniforms, u_object_id=self.object_id,
                      u_view_from_object=gl_matrix(view.view_from(self.world_from_object)))
        if points and self._max_point_size is None:
            self._max_point_size = float(self.ctx.info["GL_POINT_SIZE_RANGE"][1])
        if points and self.POINTS_HALF != "quads":
            # one point per sphere that GL draws whole as a point, then quads for the rest
            program = self.programs.get(self.POINTS, self.FRAGMENT, {**view.defines, **defines}, version=version)
            program.set(**common, u_max_point_size=self._max_point_size)
            self.ctx.enable(moderngl.PROGRAM_POINT_SIZE)
            try:
                self.vertex_array(program, [(self.instances, "4f", "a_sphere")]).render(moderngl.POINTS,
                                                                                       vertices=self.count)
            finally:
                self.ctx.disable(moderngl.PROGRAM_POINT_SIZE)
        runs = [(0, self.count)]
        if points:
            if self.POINTS_HALF == "points":
                return
            extra_defines = {"SPHERES_NOT_POINTS": None}
            common["u_max_point_size"] = self._max_point_size
            if self.SKIP_POINT_GROUPS:
                runs = self.quad_runs(view, self._max_point_size)
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **defines, **extra_defines},
                                    version=version)
        program.set(**common)
        vao = self.vertex_array(program, [(self.instances, "4f/i", "a_sphere")])
        location = program.prog["a_sphere"].location
        for first, count in runs:
            vao.bind(location, "f", self.instances, "4f", offset=16 * first, divisor=1)
            vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=count)

    def quad_runs(self, view: View, max_point_size: float) -> list[tuple[int, int]]:
        """(first sphere, count) of the runs of the set the points path's quads must cover: the
        work groups whose spheres are not all surely points
        (:func:`~gpuobjects.gl.sphere_cells.point_groups`), neighbours merged, and beyond
        ``MAX_QUAD_RUNS`` runs the shortest gaps between them closed (their spheres' quad
        vertices then run and cull themselves, as without the skip)."""
        flat = self.cells.flat
        need = ~point_groups(self.group_bounds, view.view_from(self.world_from_object), view.camera,
                             max_point_size)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], need.astype(np.int8), [0]])))
        first = flat[edges[0::2], 0].astype(np.int64)                  # groups tile the sorted set
        last = edges[1::2] - 1
        end = flat[last, 0].astype(np.int64) + (flat[last, 1] & 0xFF)
        if len(first) > self.MAX_QUAD_RUNS:
            keep = np.sort(np.argsort(first[1:] - end[:-1], kind="stable")[len(first) - self.MAX_QUAD_RUNS:])
            first, end = first[np.concatenate([[0], keep + 1])], end[np.concatenate([keep, [len(end) - 1]])]
        return [(int(a), int(b - a)) for a, b in zip(first, end)]


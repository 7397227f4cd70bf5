"""The sphere-set pass: one ``vec4`` per sphere, drawn by instanced quads, by
points, or by the compute splat path (gpuobjects/gl/sphere_splat.py)."""

from __future__ import annotations

import moderngl

from ..primitives import SphereSet
from .shaders import COMPUTE_VERSION, GLSL_VERSION, gl_matrix
from .sphere_cells import SetCells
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
        cells = SetCells.of(obj, SplatPath.CELL_SPHERES)
        self.order = cells.order
        """The set's sphere at each position of the GPU's copy (sorted by cell): the splat path's
        per-pixel index i + 1 names sphere ``order[i]``."""
        packed = obj.pack()[self.order]
        self.instances = self.buffer(packed)
        self.splat = SplatPath(self, cells, packed) if path == "splat" else None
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
        if points:
            if self.POINTS_HALF == "points":
                return
            extra_defines = {"SPHERES_NOT_POINTS": None}
            common["u_max_point_size"] = self._max_point_size
        program = self.programs.get(self.VERTEX, self.FRAGMENT, {**view.defines, **defines, **extra_defines},
                                    version=version)
        program.set(**common)
        vao = self.vertex_array(program, [(self.instances, "4f/i", "a_sphere")])
        vao.render(moderngl.TRIANGLE_STRIP, vertices=4, instances=self.count)


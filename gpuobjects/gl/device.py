"""What every pass draws with: one :class:`Device` (the GL context, the GL calls
moderngl lacks, the program cache, the context's :class:`Limits` and the
frozen options of the passes), and the :class:`Buffers` a pass owns.

Options are frozen dataclasses passed to the renderer (``Renderer(splat=
SplatOptions(...))``); tests vary a pass by passing them, never by patching
a class (docs/architecture.md, "Passes").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from .context import RawGL
from .shaders import ProgramCache

SPHERE_PATHS = ("auto", "quads", "points", "splat")
SET_PATHS = ("auto", "quads", "splat")
"""How cylinder and ellipsoid sets are drawn (:class:`PassOptions`, ``set_path``)."""
PRECISIONS = ("auto", "float32", "double")
SAMPLE_MODES = ("auto", "shade", "mask")
MESH_ORDERS = ("auto", "scene", "last")
"""When a frame draws its meshes (:class:`PassOptions`, ``mesh_order``)."""


SPLAT_STORAGE = (18, 3, 8, 12)
"""What the splat paths' shaders bind at once (shaders/passes/spheres_*.comp, sets_splat.comp,
spheres_resolve.frag, sets_resolve.frag, the pulled vertex stages): binding points up to 17, and
at most 3 storage blocks in a vertex shader, 8 in a fragment shader, 12 in a compute shader
(tests/test_shaders.py reads the shaders to hold this to them)."""
STORAGE_LIMIT_NAMES = ("GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS", "GL_MAX_VERTEX_SHADER_STORAGE_BLOCKS",
                       "GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS", "GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS")


@dataclass(frozen=True)
class Limits:
    """What this GL context can hold, read from it once (:meth:`read`).

    version : GL version code (330, 450, ...)
    storage_block : GL_MAX_SHADER_STORAGE_BLOCK_SIZE, bytes (0 without GL 4.3)
    max_texture : GL_MAX_TEXTURE_SIZE
    max_viewport : GL_MAX_VIEWPORT_DIMS
    max_point_size : the largest point size (GL_POINT_SIZE_RANGE)
    max_samples : GL_MAX_SAMPLES
    sample_counts : the sample counts (> 1) the frame's colour and depth formats multisample at
    sample_shading : a fragment shader run per sample (GL 4.0 or ARB_sample_shading); without
        it a multisampled frame casts one draw per sample (gpuobjects/gl/samples.py)
    clip_control : glClipControl (GL 4.5 or ARB_clip_control)
    fp64 : double precision in shaders, with double vertex attributes (GL 4.1, or GL 4.0 with
        ARB_vertex_attrib_64bit): the precise variant (gpuobjects/precision.py)
    storage : (binding points, vertex, fragment and compute shader storage blocks): what the
        splat paths ask for (:data:`SPLAT_STORAGE`), beyond GL 4.3's promise of (8, 0, 0, 8)
    two_float : without fp64, the two-float variant (the double one rewritten onto floats,
        gpuobjects/gl/two_float.py: any GL 3.3 context); False (a stand-in) leaves such views to
        the float64 twin on the CPU (gpuobjects/gl/twin_pass.py)
    renderer : GL_RENDERER
    memory : a stand-in for the memory available to GL buffers, (bytes, source), or None to
        ask the driver each time (:meth:`Device.available_memory`)
    """

    version: int
    storage_block: int
    max_texture: int
    max_viewport: tuple[int, int]
    max_point_size: float
    max_samples: int
    clip_control: bool
    renderer: str
    fp64: bool = False
    storage: tuple[int, int, int, int] = (0, 0, 0, 0)
    two_float: bool = True
    memory: tuple[int, str] | None = None
    sample_counts: tuple[int, ...] = ()
    sample_shading: bool = False

    @classmethod
    def read(cls, ctx: moderngl.Context, raw: RawGL) -> "Limits":
        info = ctx.info
        return cls(version=ctx.version_code, storage_block=raw.storage_block_limit(),
                   storage=raw.storage_buffer_limits(),
                   max_texture=int(info["GL_MAX_TEXTURE_SIZE"]),
                   max_viewport=tuple(int(v) for v in info["GL_MAX_VIEWPORT_DIMS"]),
                   max_point_size=float(info["GL_POINT_SIZE_RANGE"][1]), max_samples=int(info["GL_MAX_SAMPLES"]),
                   clip_control=raw.has_clip_control, renderer=info.get("GL_RENDERER", "unknown"),
                   fp64=ctx.version_code >= 410 or (ctx.version_code >= 400 and
                                                    "GL_ARB_vertex_attrib_64bit" in ctx.extensions),
                   sample_counts=raw.sample_counts(int(info["GL_MAX_SAMPLES"])),
                   sample_shading=raw.has_sample_shading)

    @property
    def late_depth_test(self) -> bool:
        """A software rasteriser (llvmpipe, softpipe): a fragment shader that writes its depth
        is depth-tested after it runs, whatever depth layout it declares, and one that does not
        before (docs/performance.md)."""
        return "llvmpipe" in self.renderer or "softpipe" in self.renderer

    @property
    def has_compute(self) -> bool:
        """Compute shaders and storage buffers (GL 4.3)."""
        return self.version >= 430

    def splat_refusal(self) -> str | None:
        """Why this context cannot run the splat paths (GL 4.3, and the storage buffers their
        shaders bind at once: :data:`SPLAT_STORAGE`), or None where it can."""
        if not self.has_compute:
            return f"the splat path needs GL 4.3; this context is {self.version}"
        for name, have, need in zip(STORAGE_LIMIT_NAMES, self.storage, SPLAT_STORAGE):
            if have < need:
                return f"the splat path needs {name} >= {need}; this context's is {have}"
        return None

    @property
    def has_splat(self) -> bool:
        """The splat paths run here (:meth:`splat_refusal`)."""
        return self.splat_refusal() is None

    @property
    def max_resolution(self) -> int:
        """The largest frame side (texture and viewport limits)."""
        return min(self.max_texture, *self.max_viewport)


@dataclass(frozen=True)
class SplatOptions:
    """How the compute splat path of a sphere set works (:class:`~gpuobjects.gl.sphere_splat.SplatPath`).
    Every choice leaves the frame the same (tests/test_spheres.py holds them to it);
    the defaults are the measured fastest (docs/performance.md)."""

    cell_spheres: int = 256
    """About this many spheres per cell of the grid that orders the work."""
    big_capacity: int = 1 << 20
    """Wide spheres listed for the quads, 4 bytes each; beyond them, the frame is drawn by quads as well."""
    phases: tuple[float, ...] = (0.0, 1.0 / 16.0, 0.25, 0.5, 1.0)
    """Fractions of the work groups (nearest cells first) after which the tiles' farthest depths
    are gathered, and the groups after that skip the spheres those tiles already hide."""
    phases_thin: tuple[float, ...] = (0.0, 0.25, 1.0)
    """The phases of a set whose spheres' projected area is under ``cull_overdraw`` times its
    screen rectangle: little of it can be hidden, and each phase costs a pass over the tiles."""
    phases_listed: tuple[float, ...] = (0.0, 0.25, 1.0)
    """The phases of a frame that cast the spheres the last frame showed first (``two_phase``):
    those hide most of what the tiles can, so two culled passes: 99,130 spheres still 0.76 and
    turning a degree a frame 0.81 times the time with ``phases``, the volume blob 0.88 and 0.97;
    one culled pass was as fast still but cost a turning camera 1.3 times its still frame
    (docs/tables/splat_fixed_cost.md)."""
    cull_overdraw: float = 6.0
    two_phase: bool = True
    """Dense sets drawn by one window: the spheres the last frame of the same size showed are
    cast first, unculled, and the rest after them against the tiles they leave."""
    compact: bool = True
    """Each culled phase in two dispatches: the cull lists the spheres it leaves, and the second
    casts them 64 to a work group (``SPLAT_COMPACT``)."""
    compact_pixels: float = 12.0
    """Compaction and the two phases only where a sphere covers this many pixels on average:
    measured, the molecule's 124 and 99,130 spheres' 60 gain a third of the frame; the
    million's 3 and the bunny's 16 (not dense) lose time to the extra passes."""
    survivor_capacity: int = 1 << 20
    """Entries of the cull's list (4 bytes each); a survivor beyond them is cast by the cull's dispatch."""
    group_cull: bool = True
    """Before each phase, its work groups culled whole by their bounding spheres."""
    tie_capacity: int = 4096
    """Ties settled per frame by their own pass, 16 bytes each; beyond them, the whole frame goes
    through the repair."""
    max_side: float = 32.0
    """Spheres wider than this many pixels go to the instanced quads."""
    tile_resolve_overdraw: float = 0.5
    """The resolve drawn as one quad per 8 x 8 tile that holds a splat (the tiles listed by a
    pass over the set's rectangle, ``passes/spheres_occupied.comp``) instead of one full-screen
    triangle over the rectangle, where the spheres' projected area is under this many times the
    rectangle (sparse sets, whose empty pixels the full-screen resolve runs for nothing);
    0: never. Measured (docs/tables/splat_fixed_cost.md): 64 spheres at 0.1 took half the time,
    sets at 0.9 and above were within noise or slower (the pass over the tiles)."""
    mark_every_pixel: bool = False
    """Tests: the resolve marks every pixel, so that all go through the repair and its draw."""
    late_stores: bool = False
    """Tests: the depth pass stores every sphere's index at every pixel it hits (but ties), as if
    each store had landed last after a lost race; the resolve must mark every pixel left with a
    wrong index."""


@dataclass(frozen=True)
class PointsOptions:
    """How the points path of a sphere set works (:class:`~gpuobjects.gl.sphere_pass.SpherePass`)."""

    skip_point_groups: bool = True
    """The quads leave out the work groups whose spheres are all surely points (their vertices
    would only cull themselves), in at most ``max_quad_runs`` draws."""
    max_quad_runs: int = 64
    half: str | None = None
    """Tests: ``"points"`` or ``"quads"``, the points path draws that half of its set alone."""


@dataclass(frozen=True)
class PassOptions:
    """The options of every pass, one object (:attr:`Device.options`).

    ``sphere_path``: how sphere sets are drawn (``auto``: splat from
    ``splat_min_spheres`` where the context has GL 4.3 and its storage blocks
    hold a window of ``splat_min_block`` bytes, else points from
    ``points_min_spheres``, else quads; a splat set's frame whose spheres are tiny and few,
    or mostly wider than the splat path casts, by points: ``splat_small_spheres``)."""

    sphere_path: str = "auto"
    splat: SplatOptions = field(default_factory=SplatOptions)
    points: PointsOptions = field(default_factory=PointsOptions)
    splat_min_spheres: int = 4096
    """Below this many spheres ``auto`` takes points even where the splat path runs: the splat
    path's clears, phases and full-screen resolve cost 10 to 18 ms a 512 x 512 frame on llvmpipe
    even for a few spheres, and points drew 1,024 to 4,096 spheres of a few pixels 1.6 to 4.3
    times faster (docs/performance.md)."""
    splat_min_block: int = 16 * 128
    """The splat path binds a set in windows of at least 128 spheres."""
    points_min_spheres: int = 256
    """Below this many spheres, ``auto`` draws quads: the points path's second program and draw
    (the quads for the spheres it leaves) cost more than its points save (64 spheres: points
    1.2 times the quads' time at every size but 30 px, docs/tables/auto_sweep.md)."""
    splat_small_spheres: int = 16384
    """Where ``auto`` takes the splat path for a set, a frame of fewer spheres than this whose
    spheres cover under ``splat_min_area`` pixels on average is drawn by points instead:
    4,096 spheres of 0.5 and 2 pixels in radius took points 0.4 to 0.5 times the splat path's
    time, 32,768 spheres of 0.5 pixels 1.2 times (docs/tables/auto_sweep.md)."""
    splat_min_area: float = 50.0
    """(pixels) See ``splat_small_spheres``: 4,096 spheres of 8 pixels in radius (200 px) were
    drawn faster by the splat path."""
    splat_wide_fraction: float = 1.0
    """A frame of a splat-path set whose spheres cover on average more than this times the area
    of a sphere ``max_side`` across is drawn by points: the splat path would send most of them
    to its quads, which the points path beats (4,096 spheres of 30 pixels in radius: points
    0.8 times the splat path's time)."""
    set_path: str = "auto"
    """How cylinder and ellipsoid sets are drawn (:class:`~gpuobjects.gl.instance_pass.InstancePass`):
    ``quads``, each member's instanced bound ray cast per fragment; ``splat``, the compute
    path (:mod:`gpuobjects.gl.set_splat`; GL 4.3); ``auto``, per frame the splat path for a set
    of at least ``set_splat_min`` members that is dense on screen by the frame's estimate
    (:meth:`~gpuobjects.gl.instance_pass.InstancePass.frame_path_for`), else the quads."""
    set_splat_min: int | None = None
    """See ``set_path``: below this many members ``auto`` keeps the quads, whose frame costs
    nothing fixed where the splat path's dispatches and resolve cost several milliseconds a
    512 x 512 frame on llvmpipe. ``None``: each kind's own ``SPLAT_MIN`` (cylinders 16,384,
    ellipsoids 4,096: docs/performance.md); a number: that for every kind."""
    set_splat_density: tuple[float, float] | None = None
    """See ``set_path``: (m, k): a frame is dense, and takes the splat path, where the set's
    members per pixel of its screen rectangle reach m + k times its estimated overdraw (the
    members' bounding spheres' projected area over that rectangle,
    :meth:`~gpuobjects.gl.sphere_cells.SetCells.overdraw`): the quads cost per member, the splat
    path per pixel of the rectangle, and per pixel of overdraw somewhat more than the quads.
    ``None``: each kind's own ``SPLAT_DENSITY`` (docs/performance.md)."""
    set_max_side: float = 32.0
    """Members whose box of pixels is wider than this go from the splat path to the quads."""
    conservative_depth: bool = True
    """The sphere quads declare ``depth_less`` (GLSL 4.20, reversed Z) so the GPU keeps early depth tests."""
    precision: str = "auto"
    """``auto``: each object cast in float32 where that holds its silhouette, else in double
    (:mod:`gpuobjects.precision`); ``float32`` or ``double``: every object so (measurements)."""

    sample_mode: str = "auto"
    """How a frame of N samples casts each sample (gpuobjects/gl/samples.py): ``shade``, one
    draw shaded per sample (GL 4.0); ``mask``, one draw per sample; ``auto``, shade where the
    context can. The frame is the same (tests/test_samples.py)."""
    mesh_order: str = "auto"
    """When a frame draws its meshes: ``scene``, every pass in the scene's order; ``last``, the
    ray-cast passes first (in the scene's order) and the meshes after them, so that a mesh's
    fragments behind a ray-cast surface fail the depth test before they are shaded; ``auto``,
    ``last`` where the context tests depth-writing shaders late (:attr:`Limits.late_depth_test`:
    there a ray-cast fragment is shaded whatever was drawn before it, so meshes first save
    nothing), the scene's order elsewhere (a GPU can reject a ``depth_less`` ray-cast fragment
    early behind a mesh drawn before it; not measured on one). On llvmpipe the default scene
    took 0.91 to 0.94 times its time in the scene's order, the gallery 0.94 to 0.98
    (docs/performance.md). The first drawn wins a depth tie, so only where a mesh and a
    ray-cast surface have exactly equal depth can the frame differ; the example scenes' do not
    (tests/test_render.py, tests/test_frame_hashes.py)."""

    def __post_init__(self):
        if self.sample_mode not in SAMPLE_MODES:
            raise ValueError(f"sample_mode must be one of {SAMPLE_MODES}, got {self.sample_mode!r}")
        if self.sphere_path not in SPHERE_PATHS:
            raise ValueError(f"sphere_path must be one of {SPHERE_PATHS}, got {self.sphere_path!r}")
        if self.set_path not in SET_PATHS:
            raise ValueError(f"set_path must be one of {SET_PATHS}, got {self.set_path!r}")
        if self.mesh_order not in MESH_ORDERS:
            raise ValueError(f"mesh_order must be one of {MESH_ORDERS}, got {self.mesh_order!r}")
        if self.precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {PRECISIONS}, got {self.precision!r}")


class Device:
    """The context every pass draws with (see the module)."""

    def __init__(self, ctx: moderngl.Context, raw: RawGL, programs: ProgramCache, limits: Limits,
                 options: PassOptions):
        self.ctx = ctx
        self.raw = raw
        self.programs = programs
        self.limits = limits
        self.options = options

    def available_memory(self) -> tuple[int, str] | None:
        """(bytes, source) free for GL buffers now, None where the driver does not say."""
        return self.limits.memory if self.limits.memory is not None else self.raw.available_memory()


class Buffers:
    """The GL buffers one pass allocated, for its memory accounting and release."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.all: list[moderngl.Buffer] = []
        self.upload_bytes = 0

    def upload(self, data: np.ndarray) -> moderngl.Buffer:
        buf = self.ctx.buffer(np.ascontiguousarray(data).tobytes())
        self.all.append(buf)
        self.upload_bytes += buf.size
        return buf

    def reserve(self, size: int) -> moderngl.Buffer:
        buf = self.ctx.buffer(reserve=size)
        self.all.append(buf)
        return buf

    def memory_bytes(self) -> int:
        return sum(b.size for b in self.all)

    def __iter__(self):
        return iter(list(self.all))

    def __len__(self):
        return len(self.all)

    def release(self) -> None:
        for b in self.all:
            b.release()
        self.all.clear()


class VertexArrays:
    """Vertex arrays made once per program (moderngl binds a program's attributes at creation)."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self._vaos: dict[int, moderngl.VertexArray] = {}

    def get(self, program, *args, **kwargs) -> moderngl.VertexArray:
        vao = self._vaos.get(id(program))
        if vao is None:
            vao = self._vaos[id(program)] = self.ctx.vertex_array(program.prog, *args, **kwargs)
        return vao

    def release(self) -> None:
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()


__all__ = ["Buffers", "Device", "Limits", "PRECISIONS", "PassOptions", "PointsOptions", "SAMPLE_MODES", "SET_PATHS", "SPHERE_PATHS", "SplatOptions",
           "VertexArrays"]

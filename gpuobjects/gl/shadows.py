"""Shadows on the GPU (docs/shadows.md): per shadowed light, a depth map every pass renders
into with the exact depth it writes into the frame, and exact shadow rays against the
scene's analytic GPU Objects; what a frame's programs read of them (the ``SHADOW_*``
defines, their uniforms, the maps bound to their units). Shaders: lighting/shadows.glsl
and the chunks generated for it (gpuobjects/primitives/generated.py). Twin:
:func:`gpuobjects.reference.light_visibility`.

* A **directional** light's map is orthographic, fitted to the scene's bounds (everything
  that can cast or receive), square, ``shadow_resolution`` texels a side.
* A **point** light's map is a cube of six 90-degree faces (:data:`CUBE_FACES`), each
  ``shadow_resolution`` a side, side by side in one 3 x 2 atlas texture.
* ``shadow = "exact"``: the analytic kinds (:data:`gpuobjects.primitives.kinds.PRIMITIVES`,
  the single sphere and the implicit surface included) and CSG objects (by a walk of their
  trees, shaders/csg/occluder.glsl) are tested by a shadow ray per shaded point, within
  :data:`gpuobjects.primitives.kinds.MAX_EXACT_OCCLUDER_ROWS` rows of them, and sets and
  molecules by a walk of one grid of their members (:mod:`gpuobjects.gl.set_occluders`);
  meshes and CSG objects with an implicit leaf still cast through a map of them alone. Beyond
  the limit the
  light falls back to a map of every object, and the scene says so
  (:func:`gpuobjects.primitives.kinds.exact_fallback`).

A frame without a shadowed light makes none of this: no define, no uniform, no texture.
"""

from __future__ import annotations

import warnings
import weakref

import moderngl
import numpy as np

from .. import precision
from ..camera import Camera, look_at
from ..primitives.base import ViewTransform
from ..primitives import implicit_expr
from ..primitives.implicit import scene_implicit_chunk
from ..primitives.csg import OCCLUDER_HEAD_ROWS, OCCLUDER_LEAF_ROWS
from ..primitives.kinds import PRIMITIVES, exact_fallback, exact_occluders, occluder_rows, set_occluders
from .set_occluders import BINDINGS, DOUBLE_BINDING, OccluderGrid, grid_from_world
from .set_occluders import STORAGE as GRID_STORAGE
from .shaders import gl_matrix, gl_matrix64

UNIT0 = 8
"""Light ``k``'s map is bound to texture unit ``UNIT0 + k`` (units below are the passes')."""

CUBE_FACES = (((1.0, 0.0, 0.0), (0.0, -1.0, 0.0)), ((-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
              ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), ((0.0, -1.0, 0.0), (0.0, 0.0, -1.0)),
              ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0)), ((0.0, 0.0, -1.0), (0.0, -1.0, 0.0)))
"""A point light's faces (forward, up): +X, -X, +Y, -Y, +Z, -Z; face ``f`` is atlas tile
(f % 3, f // 3). The shader picks the face by the major axis (lighting/shadows.glsl)."""


def is_occluder(obj) -> bool:
    """Whether exact shadow rays test ``obj`` itself, not its map (:func:`exact_occluders`)."""
    return bool(exact_occluders([obj]))


def scene_box(objects, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The box holding every object (clipped to ``camera.far`` about its target where an
    object is unbounded): what a directional map covers."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for obj in objects:
        a, b = (np.asarray(v, dtype=np.float64) for v in obj.bounds())
        lo, hi = np.minimum(lo, a), np.maximum(hi, b)
    reach = camera.far
    lo = np.maximum(lo, camera.target - reach)
    hi = np.minimum(hi, camera.target + reach)
    if not np.all(hi >= lo):
        lo = hi = np.asarray(camera.target, dtype=np.float64)
    return lo, hi


def _up_for(direction) -> np.ndarray:
    axes = np.eye(3)
    return axes[int(np.argmin(np.abs(axes @ np.asarray(direction))))]


def directional_camera(light, lo, hi, resolution: int) -> Camera:
    """The orthographic camera of a directional light's map over the box [lo, hi]."""
    center = 0.5 * (lo + hi)
    radius = _map_radius(lo, hi, center)
    d = np.asarray(light.vector, dtype=np.float64)
    near = 0.05 * radius
    eye = center - d * (radius + 2.0 * near)
    return Camera(eye=eye, target=center, up=_up_for(d), projection="orthographic",
                  view_height=2.0 * radius * 1.01, near=near, far=2.0 * radius + 4.0 * near,
                  resolution=(resolution, resolution))


def _map_radius(lo, hi, *points) -> float:
    """Half the diagonal of the box a map covers, at least 1e-9 of the largest coordinate of the
    points it is placed about (a texel of a 2048 map then spans thousands of float64 ulps there),
    1 for a point at the origin. Relative bounds only: an absolute floor of 1e-6 had made every
    map of a scene smaller than that cover a square of 1e-6, and a floor of 1e-6 of the coordinates
    the map of a unit scene 3e8 from the origin a square of 300, its texels far coarser than the
    scene's."""
    half = 0.5 * float(np.linalg.norm(np.asarray(hi) - np.asarray(lo)))
    reach = max(float(np.abs(np.asarray(q, dtype=np.float64)).max()) for q in points)
    return max(half, 1e-9 * reach) or 1.0


def cube_cameras(light, lo, hi, resolution: int) -> list[Camera]:
    """The six 90-degree cameras of a point light's cube (:data:`CUBE_FACES`)."""
    p = np.asarray(light.vector, dtype=np.float64)
    center = 0.5 * (lo + hi)
    radius = _map_radius(lo, hi, center, p)
    far = (float(np.linalg.norm(center - p)) + radius) * 1.01
    near = min(1e-3 * radius, 0.5 * far)
    return [Camera(eye=p, target=p + np.asarray(f), up=np.asarray(u), fov_y=90.0, near=near, far=far,
                   resolution=(resolution, resolution)) for f, u in CUBE_FACES]


def depth_texture(ctx, raw, size):
    texture = ctx.depth_texture(size)
    raw.make_depth_float32(texture)
    texture.compare_func = ""
    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
    texture.repeat_x = texture.repeat_y = False
    return texture


class ShadowMap:
    """One light's depth map texture (a cube's atlas), made once per size, and a framebuffer
    of it alone (a directional light's map is drawn straight into it)."""

    def __init__(self, ctx, raw, size):
        self.size = size
        self.texture = depth_texture(ctx, raw, size)
        self.fbo = ctx.framebuffer(depth_attachment=self.texture)

    def memory_bytes(self) -> int:
        return self.size[0] * self.size[1] * 4

    def release(self) -> None:
        self.fbo.release()
        self.texture.release()


class FrameShadows:
    """What a frame's programs read of its shadows: defines, uniforms, maps to bind."""

    def __init__(self):
        self.defines: dict = {}
        self.uniforms: dict = {}
        self.maps: list[tuple[int, ShadowMap]] = []
        self.storage: list[tuple[int, moderngl.Buffer]] = []
        """Storage buffers the programs read, by binding: the sets' grid (OCC_SETS)."""
        self.map_seconds = 0.0
        self.precise = False
        """Whether this frame's exact shadow rays are cast in double (:meth:`Shadows.precise`):
        every pass casts in double then, and adds ``SHADOW_PRECISE`` to its double variant
        (:attr:`~gpuobjects.gl.view.View.precise_defines`)."""

    def bind(self) -> None:
        for unit, m in self.maps:
            m.texture.use(unit)
        for binding, buf in self.storage:
            buf.bind_to_storage_buffer(binding)


class Shadows:
    """A renderer's shadow maps, rendered before the frame that reads them. A map depends on
    its light, its resolution, the box it covers and the passes drawn into it, never on the
    camera (the box is the scene's; only an unbounded object's reach follows the camera), so
    a map whose inputs are those it was last drawn with is kept, not drawn again: a still
    light over a still scene costs its maps once, however the camera moves."""

    def __init__(self, renderer):
        self.renderer = renderer
        self._maps: dict[tuple, ShadowMap] = {}
        self._drawn: dict[tuple, tuple] = {}     # map key -> (the scene drawn, what was drawn)
        self._warned: set = set()
        self.maps_drawn = 0
        """How many maps (a cube's six faces count one) were drawn, not kept: tests and the benchmark."""
        self.gather = renderer.limits.version >= 400
        """Whether a directional light's map is filtered by textureGather (GLSL 4.00): four texels
        a fetch, the frame bit for bit that of nine texelFetch calls (``shaders/lighting/shadows.glsl``)."""

    def _kept(self, key, gpu_scene, content) -> bool:
        """Whether the map ``key`` holds ``content`` of ``gpu_scene`` already; else marks it as
        about to."""
        held = self._drawn.get(key)
        if held is not None and held[0]() is gpu_scene and held[1] == content:
            return True
        self._drawn[key] = (weakref.ref(gpu_scene), content)
        self.maps_drawn += 1
        return False

    def _map(self, k: int, size) -> ShadowMap:
        key = (k, size)
        m = self._maps.get(key)
        if m is None:
            r = self.renderer
            m = self._maps[key] = ShadowMap(r.ctx, r.raw, size)
        return m

    def memory_bytes(self) -> int:
        return sum(m.memory_bytes() for m in self._maps.values())

    def frame(self, gpu_scene, camera: Camera, lights=None) -> FrameShadows | None:
        """Render the maps of ``gpu_scene``'s shadowed lights for a frame seen by ``camera``;
        None when no light casts shadows."""
        scene = gpu_scene.scene
        lights = scene.lights if lights is None else lights
        shadowed = []
        index = 0
        for light in lights:
            if light.type == "ambient":
                continue
            if light.casts_shadows:
                shadowed.append((len(shadowed), index, light))
            index += 1
        if not shadowed:
            return None
        out = FrameShadows()
        out.defines["USE_SHADOWS"] = None
        view_from_world = camera.view_from_world()
        world_from_view = np.linalg.inv(view_from_world)
        lo, hi = scene_box(scene.objects, camera)
        passes = gpu_scene.passes
        fallback = exact_fallback(scene.objects)
        occluders = [p for p in passes if is_occluder(p.obj)]
        grid = None
        if not fallback and any(light.shadow == "exact" for _, _, light in shadowed):
            grid = self.set_grid(gpu_scene, [p for p in passes if set_occluders([p.obj])])
        gridded = set() if grid is None else {id(p) for p in grid[0]}
        exact_lights = []
        for k, index, light in shadowed:
            out.defines[f"SHADOW_{k}"] = index
            exact = light.shadow == "exact" and not fallback
            casters = [p for p in passes if not (exact and (is_occluder(p.obj) or id(p) in gridded))]
            if exact and (occluders or gridded):
                out.defines[f"SHADOW_EXACT_{k}"] = None
                out.defines["SHADOW_EXACT"] = None
                exact_lights.append(index)
            if not casters:
                continue
            out.defines[f"SHADOW_MAP_{k}"] = None
            R = light.shadow_resolution
            content = (light, lo.tobytes(), hi.tobytes(), tuple(id(p) for p in casters))
            if light.type == "directional":
                if self.gather:
                    out.defines["SHADOW_GATHER"] = None
                cam = directional_camera(light, lo, hi, R)
                m = self._map(k, (R, R))
                if not self._kept((k, m.size), gpu_scene, content):
                    self._render(gpu_scene, casters, cam, m, (0, 0))
                hx, hy = cam.half_extent
                out.uniforms[f"u_shadow_from_view_{k}"] = gl_matrix(cam.view_from_world() @ world_from_view)
                out.uniforms[f"u_shadow_proj_{k}"] = (float(hx), float(hy), float(cam.near), float(cam.far))
            else:
                cams = cube_cameras(light, lo, hi, R)
                m = self._map(k, (3 * R, 2 * R))
                if not self._kept((k, m.size), gpu_scene, content):
                    for f, cam in enumerate(cams):
                        self._render(gpu_scene, casters, cam, m, ((f % 3) * R, (f // 3) * R))
                out.defines[f"SHADOW_CUBE_{k}"] = None
                out.defines["SHADOW_CUBES"] = None
                from_light = np.eye(4)
                from_light[:3, 3] = -np.asarray(light.vector, dtype=np.float64)
                out.uniforms[f"u_shadow_from_view_{k}"] = gl_matrix(from_light @ world_from_view)
                out.uniforms[f"u_shadow_proj_{k}"] = (1.0, 1.0, float(cams[0].near), float(cams[0].far))
                out.uniforms["u_cube_rotation"] = np.concatenate(
                    [gl_matrix(look_at(np.zeros(3), np.asarray(f), np.asarray(u))[:3, :3]).ravel()
                     for f, u in CUBE_FACES])
            out.uniforms[f"u_shadow_map_{k}"] = UNIT0 + k
            out.maps.append((UNIT0 + k, m))
        if "SHADOW_EXACT" in out.defines:
            if len(exact_lights) > 1:
                # one call of the occluders' tests for all of them (generated/shadow_apply.glsl): each call
                # is every occluder's routine inlined, and the first frame's compile grew with each light
                out.defines["SHADOW_EXACT_LOOP"] = len(exact_lights)
                out.uniforms["u_shadow_exact_count"] = len(exact_lights)
                out.uniforms["u_shadow_exact_lights"] = np.array(exact_lights, dtype=np.int32)
            transform = ViewTransform(view_from_world)
            ranked = sorted((p for p in occluders if type(p.obj) in PRIMITIVES),
                            key=lambda p: PRIMITIVES.index(type(p.obj)))
            ordered, ids = [p.obj for p in ranked], [p.object_id for p in ranked]
            if ordered:
                out.defines["OCC_COUNT"] = len(ordered)
                out.uniforms["u_occluders"] = np.concatenate([o.gpu_params(transform) for o in ordered]).astype(
                    np.float64)
                out.uniforms["u_occluder_ids"] = np.array(ids, dtype=np.int32)
            start = 0
            for kind in PRIMITIVES:
                n = sum(1 for o in ordered if type(o) is kind)
                if n:
                    t = kind.TYPE.upper()
                    out.defines[f"OCC_HAS_{t}"] = None
                    out.defines[f"OCC_{t}_BEGIN"] = start
                    out.defines[f"OCC_{t}_END"] = start + n
                    start += n
            csgs = [p for p in occluders if type(p.obj) not in PRIMITIVES]
            if csgs:
                # CSG objects: their rows one after another (shaders/csg/occluder.glsl)
                blocks = [p.obj.occluder_rows(transform) for p in csgs]
                out.defines["OCC_CSG_COUNT"] = len(csgs)
                out.defines["OCC_CSG_VEC4S"] = sum(len(b) for b in blocks)
                out.defines["OCC_CSG_MAX_LEAVES"] = max(len(p.obj.leaves) for p in csgs)
                out.defines["OCC_CSG_HEAD_ROWS"] = OCCLUDER_HEAD_ROWS
                out.defines["OCC_CSG_LEAF_ROWS"] = OCCLUDER_LEAF_ROWS
                for kind in sorted({leaf.TYPE for p in csgs for leaf in p.obj.leaves}):
                    out.defines[f"OCC_CSG_HAS_{kind.upper()}"] = None
                out.uniforms["u_occluder_csg"] = np.concatenate(blocks)
                out.uniforms["u_occluder_csg_at"] = np.cumsum([0] + [len(b) for b in blocks[:-1]]).astype(np.int32)
                out.uniforms["u_occluder_csg_ids"] = np.array([p.object_id for p in csgs], dtype=np.int32)
            if "OCC_HAS_IMPLICIT" in out.defines or "OCC_CSG_HAS_IMPLICIT" in out.defines:
                # the implicit occluders' functions are one chunk in every program of the frame, with a
                # program's own implicit expressions added (the assembler): each object's `which` is its
                # expression's number in any chunk that holds it (gpuobjects/primitives/implicit_expr.py)
                out.defines[implicit_expr.SET_DEFINE] = implicit_expr.set_define(
                    scene_implicit_chunk([p.obj for p in occluders]))
            if grid is not None:
                sets, g, buffers = grid
                out.defines["OCC_SETS"] = len(sets)
                for kind in g.kinds:
                    out.defines[f"OCC_SETS_HAS_{kind.upper()}"] = None
                if len(g.kinds) > 1:
                    out.defines["OCC_SETS_MIXED"] = None
                out.uniforms["u_occ_set_dims"] = g.dims.astype(np.int32)
                out.uniforms["u_occ_set_cell"] = tuple(map(float, g.cell))
                out.uniforms["u_occ_set_ids"] = np.array([p.object_id for p in sets], dtype=np.int32)
                out.uniforms["u_occ_set_firsts"] = g.firsts.astype(np.int32)
                out.uniforms["u_occ_set_from_view"] = gl_matrix64(grid_from_world(g) @ world_from_view)
            out.precise = self.precise(camera, view_from_world, lo, hi, occluder_rows(p.obj for p in occluders))
            if grid is not None:
                if out.precise:
                    if len(buffers) == 3:     # the rows' residuals, made on the first precise frame
                        buffers.append(self.renderer.ctx.buffer(np.ascontiguousarray(g.residuals).tobytes()))
                    out.storage.append((DOUBLE_BINDING, buffers[3]))
                out.storage += list(zip(BINDINGS, buffers))
        return out

    def set_grid(self, gpu_scene, sets):
        """(the passes, :class:`~gpuobjects.gl.set_occluders.OccluderGrid`, its buffers) of the
        sets and molecules ``sets`` (passes) of ``gpu_scene`` cast exactly, made on the first frame
        that needs them and kept on the scene (``GpuScene.occluder_grid``, released with it);
        None without sets, or where the context cannot hold the grid (no fragment storage
        buffers, fewer binding points or fragment storage blocks than the frame would bind
        (:data:`~gpuobjects.gl.set_occluders.STORAGE`), or a buffer beyond its storage block
        size: the sets then cast through the map, and the renderer says so once)."""
        if not sets:
            return None
        key = tuple(id(p) for p in sets)
        held = gpu_scene.occluder_grid
        if held is not None and held[0] == key:
            return held[1]
        for buf in (held[1][2] if held and held[1] else ()):
            buf.release()
        r = self.renderer
        g = OccluderGrid.of([p.obj for p in sets])
        limit = r.limits.storage_block
        largest = max(g.rows.nbytes, g.cells.nbytes, g.entries.nbytes)
        why = None
        bindings, fragment = r.limits.storage[0], r.limits.storage[2]
        if r.limits.version < 430 or not limit:
            why = "it has no fragment storage buffers (GL 4.3)"
        elif bindings < GRID_STORAGE[0]:
            why = f"the grid needs GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS >= {GRID_STORAGE[0]}; it has {bindings}"
        elif fragment < GRID_STORAGE[1]:
            why = f"the grid needs GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS >= {GRID_STORAGE[1]}; it has {fragment}"
        elif largest > limit:
            why = f"their grid's largest buffer ({largest} bytes) is beyond its storage block size ({limit} bytes)"
        made = None
        if why is None:
            buffers = [r.ctx.buffer(np.ascontiguousarray(a).tobytes()) for a in (g.rows, g.cells, g.entries)]
            made = (sets, g, buffers)
        elif why not in self._warned:
            self._warned.add(why)
            warnings.warn(f"sets cast through the map under an exact light on this context "
                          f"({r.gl_renderer}): {why} (docs/shadows.md)", stacklevel=3)
        gpu_scene.occluder_grid = (key, made)
        return made

    def precise(self, camera: Camera, view_from_world, lo, hi, rows: int) -> bool:
        """Whether a frame of exact shadows over the box [lo, hi], its occluders taking ``rows``
        vec4 (:func:`~gpuobjects.primitives.kinds.occluder_rows`), casts its shadow rays in double:
        where float32's rounding of the shaded points, the occluders and the lights' vectors
        would move the shadow's edge past :data:`~gpuobjects.precision.BUDGET_PX`
        (:func:`~gpuobjects.precision.shadow_rounding_px`: zoomed a few hundred times), unless the
        renderer's precision is fixed at float32. It needs doubles and, for the meshes' faces,
        fragment storage buffers (GL 4.3); a context without them keeps float32, and says so."""
        r = self.renderer
        if r.device.options.precision == precision.FLOAT32:
            return False
        error = precision.shadow_rounding_px(camera, view_from_world, lo, hi)
        if error <= precision.BUDGET_PX:
            return False
        vectors = 2 * rows + 256          # the occluders' dvec4 rows, and room for the rest
        limit = int(r.ctx.info.get("GL_MAX_FRAGMENT_UNIFORM_VECTORS", 0) or 0)
        if not (r.limits.fp64 and r.limits.version >= 430):
            why = "it has no doubles or no fragment storage buffers (GL 4.3)"
        elif vectors > limit:
            why = f"its {limit} fragment uniform vectors cannot hold the occluders' {rows} rows in double"
        else:
            return True
        if why not in self._warned:         # once a renderer
            self._warned.add(why)
            warnings.warn(f"exact shadows are cast in float32 on this context ({r.gl_renderer}): {why}; at this "
                          f"zoom float32 may move their edges by up to about {error:.2g} px (docs/shadows.md)",
                          stacklevel=3)
        return False

    def _face(self, size) -> ShadowMap:
        """The depth-only framebuffer a cube's faces are drawn into, one at a time."""
        return self._map(-1, size)

    def _render(self, gpu_scene, casters, cam: Camera, shadow_map: ShadowMap, offset) -> None:
        """Draw ``casters`` seen by ``cam``, depth only (``DEPTH_ONLY``: no shading), into
        ``shadow_map``: straight in when it is the camera's size, else into a face copied in
        at ``offset``."""
        r = self.renderer
        direct = shadow_map.size == cam.resolution
        into = shadow_map if direct else self._face(cam.resolution)
        view = gpu_scene.view(cam, normals=False, mesh_writes_depth=r.depth_mode == "frag_depth", lights=(),
                              depth_only=True)
        into.fbo.use()
        into.fbo.clear(depth=cam.depth_clear)
        r.ctx.viewport = (0, 0, *cam.resolution)
        r._state(cam)
        for p in casters:
            p.draw(view)
        if not direct:
            r.raw.copy_depth(into.texture, shadow_map.texture, cam.width, cam.height, *offset)

    def release(self) -> None:
        for m in self._maps.values():
            m.release()
        self._maps.clear()
        self._drawn.clear()

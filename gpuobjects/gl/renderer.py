"""The renderer: uploads a scene once, draws frames of it into a
:class:`RenderTarget`, and reads them back as :class:`Frame`."""

from __future__ import annotations

from dataclasses import replace

import moderngl
import numpy as np

from .. import precision
from ..camera import Camera
from ..errors import InputError
from ..primitives.kinds import exact_fallback, set_occluders
from .context import GL_CLIP_DISTANCE0, RawGL, get_context
from .device import SET_PATHS, SPHERE_PATHS, Device, Limits, PassOptions, PointsOptions, SplatOptions, VertexArrays
from .frame import Frame, RenderTarget
from .passes import PASSES, EnvironmentPass, View
from .samples import MASK, SHADE, MultisampleTarget, Sampling, check_samples
from .shaders import ProgramCache, ShaderLibrary
from .ambient import AmbientOcclusionPass
from .shadows import Shadows
from .sphere_pass import SpherePass, _size

DEPTH_MODES = ("auto", "clip_control", "frag_depth")


class GpuScene:
    """A scene's objects uploaded to the GPU: one pass per object, file order (``passes``), and
    the order a frame draws them in (``drawn``: :attr:`PassOptions.mesh_order`; file order by
    default)."""

    def __init__(self, scene, passes, environment: EnvironmentPass | None = None, fp64: bool = False,
                 precision: str = "auto", two_float: bool = True, drawn=None):
        self.scene = scene
        self.passes = passes
        self.drawn = list(passes) if drawn is None else drawn
        self.environment = environment
        self.fp64 = fp64
        self.two_float = two_float
        self.precision = precision
        self.occluder_grid = None
        """The sets' grid of exact shadows, made by the first frame under an exact light
        (:meth:`gpuobjects.gl.shadows.Shadows.set_grid`): (its passes' ids, (passes, grid,
        buffers) or None where the context cannot hold it); released with the scene."""

    def _all(self):
        return [*self.passes, *([self.environment] if self.environment else [])]

    def memory_bytes(self) -> int:
        held = self.occluder_grid[1] if self.occluder_grid else None
        return sum(p.memory_bytes() for p in self._all()) + (sum(b.size for b in held[2]) if held else 0)

    def upload_bytes(self) -> int:
        return sum(p.upload_bytes for p in self._all())

    def view(self, camera: Camera, *, normals: bool, mesh_writes_depth: bool, lights=None,
             output_gamma: float | None = None, sampling=None, shadows=None, depth_only: bool = False) -> View:
        """The per-frame state of this scene seen by ``camera`` (lit by the scene's
        lights unless ``lights`` are given); ``sampling``: the multisampled colour pass's;
        ``shadows``: the frame's maps and defines (:mod:`gpuobjects.gl.shadows`)."""
        return View(camera, self.scene.lights if lights is None else lights, normals=normals,
                    mesh_writes_depth=mesh_writes_depth, background=self.scene.background,
                    environment=self.environment, output_gamma=output_gamma, fp64=self.fp64,
                    two_float=self.two_float, precision=self.precision, sampling=sampling, scene=self.scene, shadows=shadows,
                    depth_only=depth_only)

    def release(self) -> None:
        for p in self._all():
            p.release()
        if self.occluder_grid and self.occluder_grid[1]:
            for buf in self.occluder_grid[1][2]:
                buf.release()
        self.occluder_grid = None


class Renderer:
    """Draws scenes headless.

    Parameters
    ----------
    ctx : moderngl.Context, optional
        Defaults to the process-wide EGL context.
    depth_mode : {"auto", "clip_control", "frag_depth"}
        ``clip_control``: reversed-Z with ``glClipControl(LOWER_LEFT,
        ZERO_TO_ONE)``; meshes keep fixed-function depth. ``frag_depth``: the
        fallback for GL < 4.5 without ARB_clip_control; meshes write the same
        reversed-Z mapping to ``gl_FragDepth``. ``auto`` picks the first the
        context supports.
    shader_root : path, optional
        Folder of GLSL chunks (defaults to the shipped ``shaders/``).
    sphere_path : {"auto", "quads", "points", "splat"}
        How sphere sets are drawn (:meth:`SpherePass.path_for`, :class:`PassOptions`).
    set_path : {"auto", "quads", "splat"}
        How cylinder and ellipsoid sets are drawn (:meth:`InstancePass.path_for`,
        :class:`PassOptions`; ``auto``: the compute splat path for a frame whose estimated
        overdraw calls for it, docs/performance.md).
    splat, points : SplatOptions, PointsOptions
        The sphere paths' choices (tests vary them; the defaults are the measured fastest).
    precision : {"auto", "float32", "double"}
        ``auto`` casts each object in float32 where that holds its silhouette to 0.01 px and
        in double where not (:mod:`gpuobjects.precision`); the others fix it (measurements).
    sample_mode : {"auto", "shade", "mask"}
        How a frame of ``camera.samples`` > 1 casts each sample (:mod:`gpuobjects.gl.samples`).
    mesh_order : {"auto", "scene", "last"}
        When a frame draws its meshes (:attr:`PassOptions.mesh_order`; ``auto``: after the
        ray-cast passes where the context tests depth-writing shaders late, llvmpipe).
    limits : Limits, optional
        This context's limits, as read from it by default; a stand-in (``dataclasses.replace``
        of :meth:`Limits.read`) shows what another machine's limits would do.
    """

    SPHERE_PATHS = SPHERE_PATHS
    SET_PATHS = SET_PATHS

    def __init__(self, ctx: moderngl.Context | None = None, *, depth_mode: str = "auto", shader_root=None,
                 sphere_path: str = "auto", splat: SplatOptions = SplatOptions(),
                 points: PointsOptions = PointsOptions(), limits: Limits | None = None, precision: str = "auto",
                 sample_mode: str = "auto", set_path: str = "auto", mesh_order: str = "auto"):
        if sphere_path not in self.SPHERE_PATHS:
            raise ValueError(f"sphere_path must be one of {self.SPHERE_PATHS}, got {sphere_path!r}")
        if set_path not in self.SET_PATHS:
            raise ValueError(f"set_path must be one of {self.SET_PATHS}, got {set_path!r}")
        if depth_mode not in DEPTH_MODES:
            raise ValueError(f"depth_mode must be one of {DEPTH_MODES}, got {depth_mode!r}")
        self.ctx = ctx or get_context()
        self.raw = RawGL(self.ctx)
        limits = limits or Limits.read(self.ctx, self.raw)
        if depth_mode == "auto":
            depth_mode = "clip_control" if limits.clip_control else "frag_depth"
        if depth_mode == "clip_control" and not limits.clip_control:
            raise RuntimeError("this GL context has no glClipControl (GL 4.5 or ARB_clip_control)")
        self.depth_mode = depth_mode
        if "splat" in (sphere_path, set_path) and not limits.has_splat:
            raise RuntimeError(limits.splat_refusal())
        self.programs = ProgramCache(self.ctx, ShaderLibrary(shader_root))
        if sample_mode == SHADE and not limits.sample_shading:
            raise RuntimeError("sample_mode='shade' needs GL 4.0 or ARB_sample_shading")
        self.device = Device(self.ctx, self.raw, self.programs, limits,
                             PassOptions(sphere_path=sphere_path, splat=splat, points=points, precision=precision,
                                         sample_mode=sample_mode, set_path=set_path, mesh_order=mesh_order))
        self._targets: dict[tuple, RenderTarget] = {}
        self._multisample: dict[tuple, MultisampleTarget] = {}
        self._resolve_vaos = VertexArrays(self.ctx)
        self.shadows = Shadows(self)
        self.ambient = AmbientOcclusionPass(self)

    @property
    def limits(self) -> Limits:
        return self.device.limits

    @property
    def sphere_path(self) -> str:
        return self.device.options.sphere_path

    @property
    def has_compute(self) -> bool:
        return self.limits.has_compute

    def with_limits(self, **changes) -> "Renderer":
        """A renderer on the same context whose limits differ by ``changes`` (fields of :class:`Limits`)."""
        options = self.device.options
        return Renderer(self.ctx, depth_mode=self.depth_mode, shader_root=self.programs.library.root,
                        sphere_path=options.sphere_path, splat=options.splat, points=options.points,
                        limits=replace(self.limits, **changes), precision=options.precision,
                        sample_mode=options.sample_mode, set_path=options.set_path)

    def sphere_path_for(self, obj) -> str:
        """The path a sphere set is drawn by (see ``sphere_path``)."""
        return SpherePass.path_for(self.device, obj.as_sphere_set())

    @property
    def storage_block_limit(self) -> int:
        """GL_MAX_SHADER_STORAGE_BLOCK_SIZE, bytes (0 without GL 4.3)."""
        return self.limits.storage_block

    def available_memory(self) -> tuple[int, str] | None:
        """(bytes, source) free for GL buffers now, None where the driver does not say."""
        return self.device.available_memory()

    def check_limits(self, scene, camera: Camera | None = None) -> None:
        """Refuse, before any upload, what this context cannot hold: a frame beyond
        its size limit, an object its pass cannot hold (a storage-buffer limit too
        small for the splat path's windows), a view narrowed beyond what float64
        holds (or, without doubles, beyond float32), buffers beyond the memory available.
        Each :class:`InputError` gives the limit and the value asked."""
        camera = camera or scene.camera
        self._check_resolution(camera.width, camera.height, file=scene.path, where="camera")
        if camera.samples > 1:
            check_samples(camera.samples, self.limits, file=scene.path, where="camera")
        pixels = camera.width * camera.height
        need = pixels * (4 * 4 + 4 + 4)            # colour RGBA32F, ids, depth (normals add 16)
        if camera.samples > 1:
            need += pixels * camera.samples * (16 + 4)      # the multisampled colour and depth
        largest = None
        view_from_world = camera.view_from_world()
        device = self.device_for(scene)
        for i, obj in enumerate(scene.objects):
            where = f"object[{i}] ({obj.TYPE})"
            try:
                bytes_ = PASSES[obj.DRAWN_BY].memory_need(device, obj, camera, where)
                if obj.GPU_OBJECT and self.device.options.precision == "auto":
                    precision.choose(camera, view_from_world, *obj.bounds(), curvature=obj.curvature_radius(),
                                     double_available=self.limits.fp64, where=where)
            except InputError as exc:
                raise exc.located(file=scene.path) from None
            need += bytes_
            if obj.GPU_OBJECT and bytes_ and (largest is None or bytes_ > largest[1]):
                largest = (where, bytes_)
        available = self.available_memory()
        if available is not None and need > available[0]:
            raise InputError(f"the frame and the scene's buffers need {_size(need)} of GPU memory; "
                             f"{_size(available[0])} is available ({available[1]})", file=scene.path,
                             where=largest[0] if largest else "camera", key=None if largest else "resolution")
        try:        # the frame's own framebuffers, made now (and kept) so that one the context
            # cannot make is refused with the scene's file, before any upload
            self.target(camera.width, camera.height, self.needs_normals(scene))
            if camera.samples > 1:
                self.multisample_target(camera.width, camera.height, camera.samples)
        except InputError as exc:
            raise exc.located(file=scene.path) from None

    @property
    def gl_renderer(self) -> str:
        return self.ctx.info.get("GL_RENDERER", "unknown")

    # -- resources --------------------------------------------------------------
    def device_for(self, scene) -> Device:
        """The device ``scene``'s passes are made with: the renderer's, but where an exact light's
        shadow rays walk the grid of the scene's sets (:mod:`gpuobjects.gl.set_occluders`), every
        set of two members or more whose path is ``auto`` takes the splat path (where the context
        runs it), which shades each pixel once: the quads and points shade every fragment a
        member covers, and a set's overdraw then multiplies the walk (10,000 cylinders under an
        exact light on llvmpipe: 392 ms a frame by the quads, 107 by the splat path; 10,000
        spheres 275 and 46: docs/shadows.md). An explicit path is kept."""
        options = self.device.options
        exact = any(light.casts_shadows and light.shadow == "exact" for light in scene.lights)
        if not exact or not set_occluders(scene.objects) or exact_fallback(scene.objects):
            return self.device
        changes = {}
        if options.sphere_path == "auto":     # (a single sphere, a set of one, stays on its quad)
            changes.update(splat_min_spheres=2, splat_small_spheres=0, splat_wide_fraction=float("inf"))
        if options.set_path == "auto":
            changes.update(set_splat_min=1, set_splat_density=(0.0, 0.0))
        if not changes:
            return self.device
        return Device(self.ctx, self.raw, self.programs, self.limits, replace(options, **changes))

    def prepare(self, scene) -> GpuScene:
        """Upload every object of ``scene``; returns the passes to draw."""
        environment = None
        if scene.environment is not None and "envmap" in scene.features:
            w, h = scene.environment.size
            limit = self.limits.max_texture
            if w > limit or h > limit:
                raise InputError(f"environment image {w} x {h} exceeds this GL context's texture limit "
                                 f"of {limit} ({self.gl_renderer})", file=scene.environment.path, key="file")
            environment = EnvironmentPass(self.device, scene.environment)
        device = self.device_for(scene)
        passes = [PASSES[obj.DRAWN_BY](device, obj, i + 1) for i, obj in enumerate(scene.objects)]
        return GpuScene(scene, passes, environment, fp64=self.limits.fp64, precision=self.device.options.precision,
                        two_float=self.limits.two_float, drawn=self.draw_order(passes))

    def draw_order(self, passes) -> list:
        """``passes`` in the order a frame draws them (:attr:`PassOptions.mesh_order`)."""
        order = self.device.options.mesh_order
        if order == "auto":
            order = "last" if self.limits.late_depth_test else "scene"
        if order == "scene":
            return list(passes)
        return [p for p in passes if p.RAY_CAST] + [p for p in passes if not p.RAY_CAST]

    def max_resolution(self) -> int:
        """The largest frame side this context can render (texture and viewport limits)."""
        return self.limits.max_resolution

    def _check_resolution(self, width: int, height: int, **where) -> None:
        limit = self.max_resolution()
        if width > limit or height > limit:
            raise InputError(f"resolution {width} x {height} exceeds this GL context's limit of "
                             f"{limit} x {limit} ({self.gl_renderer})", key="resolution", **where)

    def target(self, width: int, height: int, normals: bool = False) -> RenderTarget:
        self._check_resolution(width, height)
        key = (width, height, normals)
        target = self._targets.get(key)
        if target is None:
            target = self._targets[key] = RenderTarget(self.ctx, self.raw, width, height, normals)
        return target

    # -- drawing ----------------------------------------------------------------
    def draw(self, gpu_scene: GpuScene, camera: Camera, target: RenderTarget, plate=None,
             **extra_defines) -> None:
        """Clear ``target`` and draw every pass into it (no read-back); at ``camera.samples``
        N > 1 then the colour at N samples, resolved into the target's colour
        (:mod:`gpuobjects.gl.samples`).

        ``plate``: a :class:`~gpuobjects.gl.samples.Plate` the colour at N samples is
        composited over per sample (:func:`gpuobjects.composite.composite_samples`).
        ``extra_defines`` go to the analytic primitives' programs (tests and
        measurements: ``OUTPUT_SPANS``); they draw one sample."""
        scene = gpu_scene.scene
        try:
            shadows = self.shadows.frame(gpu_scene, camera)
            view = gpu_scene.view(camera, normals=target.normals,
                                  mesh_writes_depth=self.depth_mode == "frag_depth", shadows=shadows)
            env = gpu_scene.environment
            if env is not None:
                env.bind()
            if shadows is not None:
                shadows.bind()
            self._begin(target, scene.background, camera)
            if scene.shows_environment:
                # Behind everything: no depth test, and the depth buffer stays cleared.
                self.ctx.disable(moderngl.DEPTH_TEST)
                env.draw_background(view)
                self.ctx.enable(moderngl.DEPTH_TEST)
            for p in gpu_scene.drawn:
                if p.RAY_CAST:
                    p.draw(view, **extra_defines)
                else:
                    p.draw(view)
            if camera.samples > 1 and not extra_defines:
                self._draw_samples(gpu_scene, camera, target, plate, shadows)
            if scene.ambient_occlusion is not None and not extra_defines:
                self.ambient.draw(target, camera, view, scene.ambient_occlusion)
        finally:
            self._restore()

    @staticmethod
    def needs_normals(scene) -> bool:
        """Whether frames of ``scene`` need the normals attachment (ambient occlusion reads it)."""
        return scene.ambient_occlusion is not None

    def frame_bytes(self, camera: Camera, normals: bool = False) -> int:
        """Bytes of the frame's attachments at ``camera``'s size and samples (what
        ``bench --json`` reports as ``frame_bytes``)."""
        w, h = camera.width, camera.height
        total = w * h * (16 + 4 + 4 + (16 if normals else 0))
        if camera.samples > 1:
            total += w * h * camera.samples * (16 + 4)
        return total

    def multisample_target(self, width: int, height: int, samples: int) -> MultisampleTarget:
        """The colour pass of frames of ``samples`` per pixel at this size (made once)."""
        check_samples(samples, self.limits)
        mode = self.device.options.sample_mode
        if mode == "auto":
            mode = SHADE if self.limits.sample_shading else MASK
        key = (width, height, samples, mode)
        target = self._multisample.get(key)
        if target is None:
            target = self._multisample[key] = MultisampleTarget(self.ctx, self.raw, width, height, samples, mode)
        return target

    def sampling_of_bound(self, samples: int) -> Sampling:
        """How to cast the ``samples`` of the bound framebuffer (another renderer's)."""
        mode = self.device.options.sample_mode
        if mode == "auto":
            mode = SHADE if self.limits.sample_shading else MASK
        return Sampling(samples, tuple(self.raw.sample_position(i) for i in range(samples)), mode)

    def _draw_samples(self, gpu_scene: GpuScene, camera: Camera, target: RenderTarget, plate=None,
                      shadows=None) -> None:
        """The colour at ``camera.samples`` per pixel, box filtered into ``target``'s colour
        (``shadows``: the frame's, rendered once for both)."""
        scene = gpu_scene.scene
        ms = self.multisample_target(camera.width, camera.height, camera.samples)
        view = gpu_scene.view(camera, normals=False, mesh_writes_depth=self.depth_mode == "frag_depth",
                              sampling=ms.sampling, shadows=shadows)
        ms.clear(scene.background, camera.depth_clear)
        self.ctx.viewport = (0, 0, *ms.size)
        self._state(camera)
        if scene.shows_environment:
            self.ctx.disable(moderngl.DEPTH_TEST)
            gpu_scene.environment.draw_background(view)
            self.ctx.enable(moderngl.DEPTH_TEST)
        self.draw_sampled(gpu_scene.drawn, view)
        self.ctx.disable_direct(GL_CLIP_DISTANCE0)
        target.color_fbo.use()
        self.ctx.viewport = (0, 0, *target.size)
        if plate is None:
            ms.resolve(self.programs, self._resolve_vaos, target.color_fbo)
        else:
            ms.composite(self.programs, self._resolve_vaos, target.color_fbo, plate, camera)
        self.ctx.enable_direct(GL_CLIP_DISTANCE0)

    def draw_sampled(self, passes, view: View) -> None:
        """Every pass into the bound multisampled framebuffer, each sample its own ray: meshes
        by multisampling, ray cast passes in one draw shaded per sample, or one draw per sample
        under the GL sample mask (the ``mask`` mode, and the passes whose depth is cast by
        compute: ``masks_samples``). Meshes that write their depth (``frag_depth``) are drawn
        as the ray cast passes are, their depth at each sample (passes/mesh.frag)."""
        sampling = view.sampling
        for p in passes:
            if not p.RAY_CAST and not view.mesh_writes_depth:
                p.draw(view)
            elif sampling.mode == MASK or p.masks_samples:
                try:
                    for k in range(sampling.count):
                        self.raw.sample_mask(1 << k)
                        p.draw(view.for_sample(k))
                finally:
                    self.raw.sample_mask(None)
            else:
                p.draw(view)

    def draw_over(self, gpu_scene: GpuScene, camera: Camera, framebuffer: moderngl.Framebuffer, *,
                  lights=None, output_gamma: float | None = None, shadows=None) -> None:
        """Draw every pass into ``framebuffer`` without clearing it.

        The framebuffer may be another renderer's (:mod:`gpuobjects.pyrender`):
        its depth buffer already holds that renderer's depth in
        ``camera.depth_mapping`` and every fragment drawn here is depth-tested
        against it, so both occlude each other per pixel. ``output_gamma``
        encodes the colour written as ``pow(linear, 1 / gamma)`` for buffers
        of display values. A multisampled ``framebuffer`` (pyrender's) gets
        one ray per sample, each sample's own depth (:mod:`gpuobjects.gl.samples`).
        The GL state this changes is put back to GL's defaults (:meth:`_restore`). ``shadows``: the frame's
        (:class:`~gpuobjects.gl.shadows.FrameShadows`, the other renderer's maps: its lights'
        shadows on the GPU Objects), bound here.
        """
        if camera.depth_mapping != "reversed" and self.depth_mode != "frag_depth":
            raise ValueError("drawing with another renderer's depth mapping needs depth_mode='frag_depth'")
        ctx = self.ctx
        if gpu_scene.environment is not None:
            gpu_scene.environment.bind()
        framebuffer.use()
        samples = self.raw.framebuffer_samples()
        sampling = self.sampling_of_bound(samples) if samples > 1 else None
        view = gpu_scene.view(camera, normals=False, mesh_writes_depth=self.depth_mode == "frag_depth",
                              lights=lights, output_gamma=output_gamma, sampling=sampling, shadows=shadows)
        if shadows is not None:
            shadows.bind()
        ctx.viewport = (0, 0, camera.width, camera.height)
        self._state(camera)
        try:
            if sampling is not None:
                # another renderer's multisampled framebuffer: every sample its own ray
                self.draw_sampled(gpu_scene.drawn, view)
            else:
                for p in gpu_scene.drawn:
                    p.draw(view)
        finally:
            self._restore()

    def _restore(self) -> None:
        """Put back GL's defaults for the state the passes set, so that the context is as
        other GL code expects it after a frame (:meth:`draw`, :meth:`draw_over`): clip
        distance 0, the sample mask and blending off, no scissor, the depth test on with
        LESS, glClipControl's default depth range (-1 to 1)."""
        ctx = self.ctx
        ctx.disable_direct(GL_CLIP_DISTANCE0)
        self.raw.sample_mask(None)
        ctx.disable(moderngl.BLEND)
        ctx.scissor = None
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        self.raw.clip_control(False)

    def _begin(self, target: RenderTarget, background, camera: Camera, *, depth_test: bool = True) -> None:
        """Bind and clear ``target`` and set the GL state every frame starts from."""
        ctx = self.ctx
        # Bind the target before setting the viewport: moderngl stores the
        # viewport on the framebuffer bound at the time of assignment.
        target.clear(background, camera.depth_clear)
        ctx.viewport = (0, 0, *target.size)
        self._state(camera, depth_test=depth_test)

    def _state(self, camera: Camera, *, depth_test: bool = True) -> None:
        """The GL state every pass expects."""
        ctx = self.ctx
        self.raw.clip_control(self.depth_mode == "clip_control")
        ctx.disable(moderngl.BLEND | moderngl.CULL_FACE)
        if depth_test:
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = camera.depth_test
        else:
            ctx.disable(moderngl.DEPTH_TEST)
        ctx.enable_direct(GL_CLIP_DISTANCE0)

    def time_frames(self, gpu_scene: GpuScene, camera: Camera, target: RenderTarget, frames: int,
                    warmup: int = 0, cameras=None) -> list[float]:
        """Milliseconds of ``frames`` draws after ``warmup`` untimed ones, each
        the wall clock around draw + glFinish (on llvmpipe GL time queries end
        before the deferred rasterisation runs, so they would under-report).
        ``cameras``: a camera per draw, warm-up first, in place of ``camera``
        (a moving view: ``gpuobjects bench --orbit``)."""
        import time

        views = iter(cameras) if cameras is not None else None
        for _ in range(warmup):
            self.draw(gpu_scene, next(views) if views else camera, target)
        self.ctx.finish()
        times = []
        for _ in range(frames):
            view = next(views) if views else camera
            start = time.perf_counter()
            self.draw(gpu_scene, view, target)
            self.ctx.finish()
            times.append((time.perf_counter() - start) * 1e3)
        return times

    def render(self, scene, camera: Camera | None = None, *, normals: bool = False, plate=None) -> Frame:
        """Upload, draw and read back one frame of ``scene`` (``plate``: see :meth:`draw`)."""
        camera = camera or scene.camera
        self.check_limits(scene, camera)
        gpu_scene = self.prepare(scene)
        try:
            target = self.target(camera.width, camera.height, normals or self.needs_normals(scene))
            self.draw(gpu_scene, camera, target, plate)
            return target.read(camera)
        finally:
            gpu_scene.release()

    # -- measurement ------------------------------------------------------------
    def bound_fragments(self, scene, camera: Camera | None = None) -> dict[int, int]:
        """Fragments each object's bounding area invokes, by object id (1-based).

        Each pass is drawn alone with ``BOUND_ONLY`` (the fragment stage
        counts itself with additive blending, no depth test, nothing
        discarded). Divided by the pixels the object covers this is the
        bound's tightness (1 = exact). Meshes are skipped.
        """
        camera = camera or scene.camera
        gpu_scene = self.prepare(scene)
        ctx = self.ctx
        counts = {}
        try:
            target = self.target(camera.width, camera.height)
            view = gpu_scene.view(camera, normals=False, mesh_writes_depth=False)
            if gpu_scene.environment is not None:
                gpu_scene.environment.bind()
            for p in (p for p in gpu_scene.passes if p.RAY_CAST):
                self._begin(target, (0.0, 0.0, 0.0), camera, depth_test=False)
                ctx.enable(moderngl.BLEND)
                ctx.blend_func = moderngl.ONE, moderngl.ONE
                p.bound_only(view)
                ctx.disable(moderngl.BLEND)
                counts[p.object_id] = int(round(float(target.read(camera).color[..., 3].sum())))
        finally:
            ctx.disable(moderngl.BLEND)
            gpu_scene.release()
        return counts

    def spans(self, scene, camera: Camera | None = None) -> np.ndarray:
        """(H, W, 2, 2) entry and exit ``t`` of the first two spans of the
        scene's single closed primitive, per pixel, NaN where none (``OUTPUT_SPANS``).
        ``t`` is the distance along the pixel's unit view ray."""
        camera = camera or scene.camera
        objs = [o for o in scene.objects if o.DRAWN_BY == "primitive" and o.closed]
        if len(scene.objects) != 1 or not objs:
            raise ValueError("spans() needs a scene of exactly one closed primitive")
        gpu_scene = self.prepare(scene)
        try:
            target = self.target(camera.width, camera.height)
            self.draw(gpu_scene, camera, target, OUTPUT_SPANS=None)
            frame = target.read(camera)
        finally:
            gpu_scene.release()
        out = frame.color.astype(np.float64).reshape(camera.height, camera.width, 2, 2)
        out[~frame.coverage] = np.nan
        out[out[..., 0] == -1.0] = np.nan
        return out

    def release(self) -> None:
        for t in self._targets.values():
            t.release()
        self._targets.clear()
        for ms in self._multisample.values():
            ms.release()
        self._multisample.clear()
        self._resolve_vaos.release()
        self.shadows.release()
        self.ambient.release()
        self.programs.release()

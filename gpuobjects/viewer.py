"""``gpuobjects view``: an interactive window (glfw) on a scene.

Mouse: left drag orbits about the target, right (or middle) drag pans,
the wheel dollies, Shift + wheel zooms (the field of view narrowed; ``Z`` and
``X`` zoom in and out tenfold, to 1e7x and beyond, the procedural path exact
throughout: gpuobjects/precision.py). Keys: ``P`` the procedural path, ``M``/``N`` the next /
previous mesh level of the first GPU Object (its subdivision family, as
``zoom --levels`` picks them), ``S`` a screenshot (``gpuobjects_view_N.png``
in the working folder), ``Q`` or Esc quits. The readout (on the picture and
in the title): path, frames per second, triangles, GPU memory, and the
silhouette error estimate: for a mesh level its largest distance from the
surface (measured once, ``primitives.meshing.geometric_error``) over the size of
a pixel at the object's distance; 0 for the procedural path.

Each frame is drawn by the same :class:`~gpuobjects.gl.renderer.Renderer`
as ``render`` into its frame, turned into sRGB 8-bit exactly as a PNG is
written, and shown as a texture; ``--frames N --screenshot F`` (for
scripts and tests) reads the window's own pixels back after N frames.
"""

from __future__ import annotations

import os
import time
from dataclasses import replace

import numpy as np

from .camera import Camera
from .errors import InputError
from .images import to_srgb8, write_srgb8

NO_DISPLAY = ("no display to open a window on ({why}); run it in a desktop session, or headless under "
              "Xvfb (xvfb-run -a gpuobjects view ...); for pictures without a window: gpuobjects render")


def orbit(camera: Camera, dx: float, dy: float) -> Camera:
    """Turn the eye about the target: ``dx`` radians about ``up``, ``dy`` about the right axis."""
    offset = camera.eye - camera.target
    up = camera.up / np.linalg.norm(camera.up)

    def turn(v, axis, angle):
        axis = axis / np.linalg.norm(axis)
        return v * np.cos(angle) + np.cross(axis, v) * np.sin(angle) + axis * (axis @ v) * (1 - np.cos(angle))

    offset = turn(offset, up, -dx)
    right = np.cross(-offset, up)
    if np.linalg.norm(right) > 1e-12:
        turned = turn(offset, right, -dy)
        if np.linalg.norm(np.cross(turned, up)) > 1e-3 * np.linalg.norm(turned):   # not over the pole
            offset = turned
    return replace(camera, eye=camera.target + offset)


def pan(camera: Camera, dx: float, dy: float) -> Camera:
    """Move eye and target in the view plane by ``dx``, ``dy`` of the view's half height."""
    forward = camera.forward
    right = np.cross(forward, camera.up)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    half = camera.half_extent[1] * (1.0 if camera.orthographic else np.linalg.norm(camera.target - camera.eye))
    move = half * (-dx * right + dy * up)
    return replace(camera, eye=camera.eye + move, target=camera.target + move)


def dolly(camera: Camera, steps: float) -> Camera:
    """Towards the target (``steps`` > 0) by 10 % a step; orthographic: the view height."""
    factor = 0.9 ** steps
    if camera.orthographic:
        return replace(camera, view_height=camera.view_height * factor)
    return replace(camera, eye=camera.target + (camera.eye - camera.target) * factor)


def zoom(camera: Camera, steps: float) -> Camera:
    """Narrow the view by 10 % a step (``steps`` > 0), about its centre (:func:`zoom_by`)."""
    return zoom_by(camera, 0.9 ** -steps)


def zoom_by(camera: Camera, factor: float) -> Camera:
    """The view narrowed ``factor`` times about its centre: the field of view (perspective) or
    the view height (orthographic). The eye stays, so a zoom into a silhouette keeps it one."""
    if camera.orthographic:
        return replace(camera, view_height=camera.view_height / factor)
    fov = 2.0 * np.degrees(np.arctan(np.tan(np.radians(camera.fov_y) / 2.0) / factor))
    return replace(camera, fov_y=fov)


def pixel_size(camera: Camera, point) -> float:
    """World size of a pixel at ``point``."""
    if camera.orthographic:
        return camera.view_height / camera.height
    distance = (np.asarray(point) - camera.eye) @ camera.forward
    return 2.0 * distance * camera.half_extent[1] / camera.height


class Viewer:
    """The window, its GL context, the renderer and the paths it switches between."""

    def __init__(self, scene, camera: Camera, levels=(100, 500, 2000, 30_000), show: int = 0):
        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise InputError(NO_DISPLAY.format(why="DISPLAY is not set"))
        import glfw
        import moderngl

        from .gl.renderer import Renderer

        self.glfw = glfw
        if not glfw.init():
            raise InputError(NO_DISPLAY.format(why=f"glfw cannot open {os.environ.get('DISPLAY', 'the display')}"))
        # The newest core context the display gives (4.5 has clip control, 4.1 doubles for deep
        # zooms), down to the 3.3 floor.
        self.window = None
        for major, minor in ((4, 5), (4, 1), (3, 3)):
            glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, major)
            glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, minor)
            glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
            glfw.window_hint(glfw.RESIZABLE, False)
            self.window = glfw.create_window(camera.width, camera.height, "gpuobjects view", None, None)
            if self.window:
                break
        if not self.window:
            glfw.terminate()
            raise InputError(NO_DISPLAY.format(why="the window could not be created (OpenGL 3.3 core)"))
        glfw.make_context_current(self.window)
        glfw.swap_interval(0)
        self.ctx = moderngl.create_context()
        self.renderer = Renderer(self.ctx)
        try:
            self.renderer.check_limits(scene, camera)
        except InputError:
            glfw.terminate()
            raise
        self.camera = camera
        self.start = camera
        self.paths = self._paths(scene, levels)
        if not 0 <= show < len(self.paths):
            raise InputError(f"--show must be 0 (procedural) to {len(self.paths) - 1} (the mesh levels), got {show}")
        self.current = show
        self.gpu = {}
        self.texture = self.ctx.texture((camera.width, camera.height), 3, dtype="f1")
        self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.blit = self.renderer.programs.get("passes/view_blit.vert", "passes/view_blit.frag")
        self.quad = self.ctx.vertex_array(self.blit.prog, [])
        self.fps = 0.0
        self.shots = 0
        self._drag = None
        glfw.set_mouse_button_callback(self.window, self._on_button)
        glfw.set_cursor_pos_callback(self.window, self._on_cursor)
        glfw.set_scroll_callback(self.window, self._on_scroll)
        glfw.set_key_callback(self.window, self._on_key)

    # -- paths ----------------------------------------------------------------------
    def _paths(self, scene, budgets):
        """[(label, scene, triangles, geometric error (world) or 0, subject point)]."""
        subject = next((o for o in scene.objects if o.GPU_OBJECT), None)
        paths = [("procedural", scene, 0, 0.0)]
        self.subject_point = None
        if subject is None:
            return paths
        lo, hi = subject.bounds()
        self.subject_point = 0.5 * (np.asarray(lo) + hi)
        if not subject.MESH_LEVELS:
            return paths
        from .primitives import Mesh
        from .primitives.meshing import geometric_error, pick_levels

        index = scene.objects.index(subject)
        for name, mesh in pick_levels(subject, budgets):
            objects = list(scene.objects)
            objects[index] = Mesh.from_level(mesh, subject.surface_material, name)
            err = geometric_error(subject, mesh, samples=4000)[0]
            paths.append((f"mesh {name}", replace(scene, objects=tuple(objects)), len(mesh.faces), err))
        return paths

    def _gpu(self, k):
        if k not in self.gpu:
            self.gpu[k] = self.renderer.prepare(self.paths[k][1])
        return self.gpu[k]

    def readout(self) -> str:
        label, _, triangles, err = self.paths[self.current]
        memory = self._gpu(self.current).memory_bytes()
        if self.subject_point is None:
            estimate = "n/a"
        elif label == "procedural":
            estimate = "0 px (exact)"
        else:
            estimate = f"{err / pixel_size(self.camera, self.subject_point):.3g} px"
        precision = next((p.precision for p in self._gpu(self.current).passes if hasattr(p, "precision")), None)
        return (f"{label} | {self.fps:.1f} fps | {triangles:,} triangles | {memory / 1e6:.2f} MB | "
                f"silhouette error ~ {estimate} | zoom {self.zoom_factor():.3g}x"
                + (f" | {precision}" if precision else ""))

    def zoom_factor(self) -> float:
        """How many times narrower the view is than the one the viewer opened on."""
        if self.camera.orthographic:
            return self.start.view_height / self.camera.view_height
        return float(np.tan(np.radians(self.start.fov_y) / 2.0) / np.tan(np.radians(self.camera.fov_y) / 2.0))

    # -- drawing --------------------------------------------------------------------
    def draw(self, overlay: bool = True) -> None:
        start = time.perf_counter()
        cam = self.camera
        gpu = self._gpu(self.current)
        target = self.renderer.target(cam.width, cam.height, self.renderer.needs_normals(gpu.scene))
        self.renderer.draw(gpu, cam, target)
        image = to_srgb8(target.read(cam).color)
        if overlay:
            image = _with_text(image, self.readout())
        self.texture.write(np.ascontiguousarray(image[::-1]).tobytes())
        self.ctx.screen.use()
        self.ctx.viewport = (0, 0, cam.width, cam.height)
        self.ctx.disable(self.ctx.DEPTH_TEST)
        self.texture.use(0)
        self.quad.render(vertices=3)
        self.glfw.swap_buffers(self.window)
        self.fps = 1.0 / max(time.perf_counter() - start, 1e-9)
        self.glfw.set_window_title(self.window, f"gpuobjects view: {self.readout()}")

    def screenshot(self, path) -> None:
        """The window's own pixels of a frame drawn without the readout, as a PNG."""
        self.draw(overlay=False)
        self.ctx.screen.use()
        self.ctx.finish()
        w, h = self.camera.width, self.camera.height
        # the front buffer holds what was just shown
        pixels = np.frombuffer(self.ctx.screen.read(viewport=(0, 0, w, h), components=3), dtype=np.uint8)
        write_srgb8(path, pixels.reshape(h, w, 3)[::-1])

    # -- input ----------------------------------------------------------------------
    def _on_button(self, window, button, action, mods):
        glfw = self.glfw
        if action == glfw.PRESS:
            self._drag = (button, glfw.get_cursor_pos(window))
        elif action == glfw.RELEASE:
            self._drag = None

    def _on_cursor(self, window, x, y):
        if self._drag is None:
            return
        button, (x0, y0) = self._drag
        dx, dy = (x - x0) / self.camera.height, (y - y0) / self.camera.height
        if button == self.glfw.MOUSE_BUTTON_LEFT:
            self.camera = orbit(self.camera, 3.0 * dx, 3.0 * dy)
        else:
            self.camera = pan(self.camera, 2.0 * dx, 2.0 * dy)
        self._drag = (button, (x, y))

    def _on_scroll(self, window, dx, dy):
        """The wheel dollies; with Shift it zooms (the view narrowed, to 1e7x and beyond: the
        procedural path stays exact, gpuobjects/precision.py). A step past what float64 holds
        is not taken."""
        shift = self.glfw.get_key(window, self.glfw.KEY_LEFT_SHIFT) == self.glfw.PRESS or \
            self.glfw.get_key(window, self.glfw.KEY_RIGHT_SHIFT) == self.glfw.PRESS
        self.step(zoom(self.camera, dy) if shift else dolly(self.camera, dy))

    def step(self, camera: Camera) -> None:
        """Move to ``camera`` unless its view is narrower than float64 holds for the scene."""
        try:
            self.renderer.check_limits(self.paths[0][1], camera)
        except InputError:
            return
        self.camera = camera

    def _on_key(self, window, key, scancode, action, mods):
        glfw = self.glfw
        if action != glfw.PRESS:
            return
        if key in (glfw.KEY_Q, glfw.KEY_ESCAPE):
            glfw.set_window_should_close(window, True)
        elif key == glfw.KEY_P:
            self.current = 0
        elif key == glfw.KEY_M:
            self.current = (self.current + 1) % len(self.paths)
        elif key == glfw.KEY_N:
            self.current = (self.current - 1) % len(self.paths)
        elif key == glfw.KEY_S:
            self.shots += 1
            self.screenshot(f"gpuobjects_view_{self.shots}.png")
        elif key in (glfw.KEY_Z, glfw.KEY_X):            # zoom in / out by a factor of 10
            self.step(zoom(self.camera, (1.0 if key == glfw.KEY_Z else -1.0) * np.log(10.0) / -np.log(0.9)))

    # -- the loop -------------------------------------------------------------------
    def run(self, frames: int | None = None, screenshot=None) -> None:
        glfw = self.glfw
        try:
            count = 0
            while not glfw.window_should_close(self.window):
                glfw.poll_events()
                self.draw()
                count += 1
                if frames is not None and count >= frames:
                    break
            if screenshot is not None:
                self.screenshot(screenshot)
        finally:
            for gpu in self.gpu.values():
                gpu.release()
            self.renderer.release()
            glfw.terminate()


def _with_text(image, text):
    from PIL import Image, ImageDraw

    img = Image.fromarray(image)
    draw = ImageDraw.Draw(img)
    box = draw.textbbox((4, 4), text)
    draw.rectangle((box[0] - 2, box[1] - 2, box[2] + 2, box[3] + 2), fill=(0, 0, 0))
    draw.text((4, 4), text, fill=(255, 255, 255))
    return np.asarray(img)

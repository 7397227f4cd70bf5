"""The floor probe (gpuobjects/gl/floor.py) draws what it claims: the clear, one
full-screen pass that fills every attachment and depth, and one atomic per
pixel into its buffer (read back, not timed)."""

from __future__ import annotations

import numpy as np
import pytest

from support.scenes import Camera
from gpuobjects.gl import floor


@pytest.mark.parametrize("normals", [False, True])
@pytest.mark.parametrize("orthographic", [False, True])
def test_the_floor_fills_every_attachment_and_depth(renderer, normals, orthographic):
    camera = Camera(eye=[0, 0, 3], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(70, 45),
                    projection="orthographic" if orthographic else "perspective")
    target = renderer.target(*camera.resolution, normals=normals)
    target.clear((0.1, 0.2, 0.3), camera.depth_clear)
    probe = floor.FloorProbe(renderer)
    try:
        probe.draw(target, camera, atomics=renderer.has_compute)
        frame = target.read(camera)
        np.testing.assert_array_equal(frame.color, np.broadcast_to(np.float32(floor.COLOR), frame.color.shape))
        assert (frame.object_id == floor.OBJECT_ID).all()
        assert (frame.window_depth == np.float32(floor.DEPTH)).all()
        if normals:
            np.testing.assert_array_equal(frame.normal, np.broadcast_to(np.float32([0, 0, 1]), frame.normal.shape))
        if renderer.has_compute:
            words = np.frombuffer(probe.words(70 * 45).read(), dtype=np.uint32)
            np.testing.assert_array_equal(words, floor.expected_words(70 * 45))
    finally:
        probe.release()


def test_the_atomics_start_from_a_cleared_buffer_every_floor_frame(renderer):
    if not renderer.has_compute:
        pytest.skip("no compute shaders (GL 4.3)")
    camera = Camera(eye=[0, 0, 3], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(33, 20))
    target = renderer.target(33, 20)
    probe = floor.FloorProbe(renderer)
    try:
        probe.words(33 * 20).write(np.full(33 * 20, 0xFFFFFFF0, dtype=np.uint32).tobytes())
        probe.measure(target, camera, atomics=True, frames=2, warmup=1)
        np.testing.assert_array_equal(np.frombuffer(probe.words(33 * 20).read(), dtype=np.uint32),
                                      floor.expected_words(33 * 20))
    finally:
        probe.release()


def test_the_floor_at_several_samples_fills_the_colour_of_every_sample(renderer):
    counts = renderer.limits.sample_counts
    if 4 not in counts:
        pytest.skip("no 4-sample frames on this context")
    camera = Camera(eye=[0, 0, 3], target=[0, 0, 0], fov_y=40, near=0.1, far=10, resolution=(40, 24)).with_samples(4)
    target = renderer.target(40, 24)
    probe = floor.FloorProbe(renderer)
    try:
        probe.draw(target, camera, atomics=False)
        frame = target.read(camera)
        # the box filter of four equal samples: the colour itself
        np.testing.assert_allclose(frame.color, np.broadcast_to(np.float32(floor.COLOR), frame.color.shape),
                                   rtol=1e-6)
        assert (frame.object_id == floor.OBJECT_ID).all()
    finally:
        probe.release()

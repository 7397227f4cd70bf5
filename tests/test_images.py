"""Image encoding without GL: the table-driven sRGB encoder against its
float64 definition, and PNG files that decode to what was written."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuobjects.images import (
    _BUCKET_SHIFT,
    _ONE_BITS,
    _srgb8_tables,
    read_image,
    srgb8_reference,
    to_srgb8,
    write_frame,
    write_srgb8,
)


def _as_floats(bits) -> np.ndarray:
    return np.asarray(bits, dtype=np.uint32).view(np.float32)


def _both(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rgb = np.repeat(values.reshape(1, -1, 1), 3, axis=2)
    return to_srgb8(rgb), srgb8_reference(rgb)


def test_every_code_edge_and_bucket_start_matches_the_definition():
    """The values where the code changes, and their float32 neighbours, are
    where a wrong table would differ first."""
    _, edge = _srgb8_tables()
    edges = edge[edge != 0xFFFFFFFF].astype(np.int64)
    starts = np.arange(0, _ONE_BITS + 1, 1 << _BUCKET_SHIFT, dtype=np.int64)
    around = np.concatenate([edges, starts])[:, None] + np.arange(-3, 4)
    bits = np.clip(around.ravel(), 0, _ONE_BITS)
    fast, ref = _both(_as_floats(bits))
    assert np.array_equal(fast, ref)
    # every code 0..255 is reached, once a value crosses its edge
    assert set(np.unique(srgb8_reference(_as_floats(bits)))) == set(range(256))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, _ONE_BITS), min_size=1, max_size=64))
def test_random_values_match_the_definition(bits):
    fast, ref = _both(_as_floats(bits))
    assert np.array_equal(fast, ref)


def test_out_of_range_values_clamp_and_nan_is_black():
    x = np.array([[[-0.0, -1.0, -np.inf], [2.0, np.inf, np.nan]]], dtype=np.float32)
    assert to_srgb8(x).tolist() == [[[0, 0, 0], [255, 255, 0]]]
    assert np.array_equal(to_srgb8(x), srgb8_reference(x))


def test_float64_input_and_alpha_channel():
    rng = np.random.default_rng(3)
    rgba = rng.random((5, 7, 4))
    assert np.array_equal(to_srgb8(rgba), srgb8_reference(rgba.astype(np.float32)[..., :3]))


def test_png_round_trip(tmp_path):
    """The faster PNG settings still write the exact codes."""
    rng = np.random.default_rng(4)
    y, x = np.mgrid[0:64, 0:96] / 96.0
    color = np.dstack([x, y, x * y, np.ones_like(x)]).astype(np.float32)
    color[10:20, 30:40, :3] = rng.random((10, 10, 3))
    path = write_frame(tmp_path / "f.png", color, np.zeros((64, 96)))
    read = np.round(read_image(path)[0] * 255).astype(np.uint8)
    assert np.array_equal(read, to_srgb8(color))
    codes = rng.integers(0, 256, (9, 11, 3), dtype=np.uint8)
    again = np.round(read_image(write_srgb8(tmp_path / "c.png", codes))[0] * 255).astype(np.uint8)
    assert np.array_equal(again, codes)


def test_a_frame_converted_in_chunks_is_the_frame_converted_whole(monkeypatch):
    """to_srgb8 converts SRGB8_CHUNK pixels at a time (its temporaries had needed 60 bytes a pixel
    of the whole frame): chunks that split rows, and a last one shorter, give the definition's
    codes, in the frame's shape, from a frame that is a view of another."""
    from gpuobjects import images

    rng = np.random.default_rng(5)
    rgba = rng.normal(0.5, 0.6, (37, 23, 4)).astype(np.float32)
    rgba[3, 4, 1], rgba[30, 2, 0] = np.nan, -np.inf
    view = rgba[::-1, ::2]                              # not contiguous
    monkeypatch.setattr(images, "SRGB8_CHUNK", 50)
    got = to_srgb8(view)
    assert got.shape == (37, 12, 3) and got.dtype == np.uint8
    assert np.array_equal(got, srgb8_reference(view[..., :3]))


def test_an_exr_frame_is_written_in_strips_that_never_hold_the_frame(monkeypatch, tmp_path):
    """The EXR's interleaved RGBA + Z pixels are made a strip of whole 16-scanline blocks at a
    time (made whole, they had added 20 bytes a pixel to the peak): numpy never holds a tenth
    of them at once, and the file reads back as the frame, its last strip shorter."""
    import tracemalloc

    from gpuobjects import images

    rng = np.random.default_rng(8)
    h, w = 250, 96
    color = rng.normal(0.5, 0.6, (h, w, 4)).astype(np.float32)
    depth = rng.uniform(0.1, 50.0, (h, w))
    depth[7, 3] = np.inf
    monkeypatch.setattr(images, "SRGB8_CHUNK", 16 * w)
    tracemalloc.start()
    try:
        tracemalloc.reset_peak()
        path = write_frame(tmp_path / "f.exr", color, depth)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 0.1 * (h * w * 5 * 4), peak
    pixels, names = read_image(path)
    assert names == ("R", "G", "B", "A", "Z")
    assert np.array_equal(pixels[..., :4], color)
    assert np.array_equal(pixels[..., 4], depth.astype(np.float32))

"""Layer 1: the float64 twin of the shading (no GL): Fresnel, Snell's law,
total internal reflection, the two interfaces of a solid, the environment
mapping and its files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuobjects.environment import (Environment, direction_to_uv, sample_bilinear, studio, studio_radiance,
                                    texel_directions, uv_to_direction)
from gpuobjects.images import read_environment, write_environment
from gpuobjects.primitives import Box, Quadric
from gpuobjects.primitives.spheres import paired_sphere_hits
from gpuobjects.shading import dielectric_fresnel, interior_exit, reflect, refract, schlick

iors = st.floats(1.0001, 4.0)
angles = st.floats(0.0, np.pi / 2 - 1e-6)


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def incident(theta):
    """A unit ray meeting the plane z = 0 (normal +z) from above at angle theta."""
    return np.array([[np.sin(theta), 0.0, -np.cos(theta)]])


N = np.array([[0.0, 0.0, 1.0]])


@given(iors)
def test_fresnel_at_normal_incidence_is_f0_from_either_side(n):
    f0 = ((n - 1.0) / (n + 1.0)) ** 2
    assert dielectric_fresnel(1.0, 1.0, n) == pytest.approx(f0, rel=1e-12)
    assert dielectric_fresnel(1.0, n, 1.0) == pytest.approx(f0, rel=1e-12)


@given(iors, st.floats(1e-3, np.pi / 2 - 1e-3))
def test_fresnel_equals_the_angle_form_of_fresnels_equations(n, theta):
    """An independent form: r_s = -sin(i - t) / sin(i + t), r_p = tan(i - t) / tan(i + t)."""
    t = np.arcsin(np.sin(theta) / n)
    rs = -np.sin(theta - t) / np.sin(theta + t)
    rp = np.tan(theta - t) / np.tan(theta + t)
    f = dielectric_fresnel(np.cos(theta), 1.0, n)
    assert f == pytest.approx(0.5 * (rs ** 2 + rp ** 2), rel=1e-9, abs=1e-15)
    assert 0.0 <= f <= 1.0
    # From inside, at the refracted angle: the same share (reciprocity).
    assert dielectric_fresnel(np.cos(t), n, 1.0) == pytest.approx(f, rel=1e-9, abs=1e-15)
    assert dielectric_fresnel(np.cos(theta), 1.0, 1.0) < 1e-12       # rounding of cos_t alone
    assert dielectric_fresnel(0.0, 1.0, n) == pytest.approx(1.0)


def test_schlick_ends():
    assert schlick(1.0, 0.04) == pytest.approx(0.04)
    assert schlick(0.0, 0.04) == pytest.approx(1.0)
    assert schlick(0.5, 1.0) == pytest.approx(1.0)          # a perfect mirror at every angle


@given(iors, angles)
def test_snell_law_and_unit_length(n, theta):
    out, total = refract(incident(theta), N, 1.0 / n)
    assert not total[0]
    assert np.linalg.norm(out) == pytest.approx(1.0, abs=1e-12)
    sin_t = np.hypot(out[0, 0], out[0, 1])
    assert sin_t == pytest.approx(np.sin(theta) / n, abs=1e-12)
    assert out[0, 2] < 0.0                                  # it goes on through


@given(angles)
def test_index_one_goes_straight_through(theta):
    d = incident(theta)
    out, total = refract(d, N, 1.0)
    # GLSL's formula takes |cos| as sqrt(1 - (1 - cos^2)): 1e-16 / cos off.
    assert not total[0] and np.allclose(out, d, rtol=0.0, atol=2e-16 / np.cos(theta))


@given(iors, angles)
def test_total_internal_reflection_beyond_the_critical_angle(n, theta):
    """Inside glass, meeting the surface beyond asin(1/n): everything reflects."""
    critical = np.arcsin(1.0 / n)
    d = np.array([[np.sin(theta), 0.0, np.cos(theta)]])      # inside, towards the surface z = 0 above
    out, total = refract(d, -N, n)
    if theta > critical + 1e-9:
        assert total[0] and np.all(out == 0.0)
        assert dielectric_fresnel(np.cos(theta), n, 1.0) == 1.0
    elif theta < critical - 1e-9:
        assert not total[0]
        assert dielectric_fresnel(np.cos(theta), n, 1.0) < 1.0


@given(angles)
def test_mirror_reflection_keeps_the_angle(theta):
    r = reflect(incident(theta), N)
    assert np.allclose(r, [[np.sin(theta), 0.0, np.cos(theta)]], atol=1e-15)


def sphere_hits(center, radius):
    def hits(o, d, rows):
        return paired_sphere_hits(o, d, np.broadcast_to(center, o.shape), np.full(len(o), radius))
    return hits


@settings(max_examples=60)
@given(iors, st.floats(0.0, 0.999))
def test_two_interfaces_of_a_sphere_deviate_by_twice_the_refraction(n, h):
    """A ray entering a sphere at height h leaves it turned by 2 (theta_i - theta_t)
    (the paper's two interfaces), without total internal reflection."""
    c = np.zeros(3)
    d = np.array([[0.0, 0.0, -1.0]])
    p = np.array([[h, 0.0, np.sqrt(1.0 - h * h)]])          # on the unit sphere, facing the ray
    inward, total = refract(d, p, 1.0 / n)
    assert not total[0]
    out, reflections = interior_exit(sphere_hits(c, 1.0), p, inward, n)
    theta_i = np.arcsin(h)
    theta_t = np.arcsin(h / n)
    turned = np.arctan2(np.linalg.norm(np.cross(out[0], d[0])), out[0] @ d[0])
    assert reflections[0] == 0
    assert turned == pytest.approx(2.0 * (theta_i - theta_t), abs=1e-9)


def test_index_one_leaves_every_solid_unturned():
    rng = np.random.default_rng(3)
    box = Box(np.zeros(3), np.array([0.7, 0.5, 0.4]), np.eye(3))
    ellipsoid = Quadric(np.diag([1.0, 4.0, 9.0, -1.0]))
    for solid in (box, ellipsoid):
        d = unit(rng.normal(size=(200, 3)))
        o = -3.0 * d + 0.2 * rng.normal(size=(200, 3))
        t, _, _ = solid.first_hit(o, d, np.zeros(200), np.full(200, 10.0))
        ok = np.isfinite(t)
        out, reflections = interior_exit(lambda a, b, _: solid.hits(a, b), o[ok] + t[ok, None] * d[ok], d[ok], 1.0)
        assert ok.sum() > 50 and np.all(reflections == 0)
        assert np.allclose(out, d[ok], atol=1e-12)


def test_total_internal_reflection_inside_a_cube():
    """Into the top of a glass cube at 60 degrees: refracted at 35.3 degrees,
    the ray meets a side at 54.7 degrees, beyond the critical 41.8: it
    reflects, reaches the bottom at 35.3 degrees and leaves at 60 degrees,
    mirrored in x (what analysis says, not what a naive refraction gives)."""
    n = 1.5
    cube = Box(np.zeros(3), np.ones(3), np.eye(3))
    theta = np.radians(60.0)
    d = np.array([[np.sin(theta), -np.cos(theta), 0.0]])
    p = np.array([[0.6, 1.0, 0.0]])                         # on the top face, near the +x side
    inward, _ = refract(d, np.array([[0.0, 1.0, 0.0]]), 1.0 / n)
    out, reflections = interior_exit(lambda a, b, _: cube.hits(a, b), p, inward, n)
    assert reflections[0] == 1
    assert np.allclose(out[0], [-np.sin(theta), -np.cos(theta), 0.0], atol=1e-12)


def test_trapped_light_stops_after_max_internal_crossings():
    """Beyond the critical angle (19.5 degrees at n = 3) at every face of a cube it never leaves:
    the path ends after MAX_INTERNAL reflections, still inside."""
    cube = Box(np.zeros(3), np.ones(3), np.eye(3))
    d = unit(np.array([[1.0, 0.6, 0.25]]))                  # 33, 60 and 78 degrees from the faces' normals
    out, reflections = interior_exit(lambda a, b, _: cube.hits(a, b), np.zeros((1, 3)), d, 3.0, max_internal=4)
    assert reflections[0] == 4
    assert np.linalg.norm(out[0]) == pytest.approx(1.0)


# -- the environment -------------------------------------------------------------
@given(st.floats(0.001, 0.999), st.floats(0.001, 0.999))
def test_uv_round_trip(u, v):
    d = uv_to_direction(np.array([u]), np.array([v]))
    assert np.linalg.norm(d) == pytest.approx(1.0)
    uu, vv = direction_to_uv(d)
    assert uu[0] == pytest.approx(u, abs=1e-12) and vv[0] == pytest.approx(v, abs=1e-12)


def test_mapping_orientation():
    u, v = direction_to_uv(np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]))
    assert np.allclose(u[:2], [0.5, 0.75]) and np.allclose(v, [0.5, 0.5, 0.0, 1.0])


def test_bilinear_lookup_returns_texels_at_their_centres_and_wraps_in_u():
    rng = np.random.default_rng(0)
    pixels = rng.random((8, 16, 3)).astype(np.float32)
    j, i = np.meshgrid(np.arange(8), np.arange(16), indexing="ij")
    u = (i.ravel() + 0.5) / 16
    v = (j.ravel() + 0.5) / 8
    assert np.allclose(sample_bilinear(pixels, u, v), pixels.reshape(-1, 3), atol=1e-7)
    # Half-way across the seam: the mean of the last and the first column.
    seam = sample_bilinear(pixels, np.array([0.0, 1.0]), np.array([0.5 / 8, 0.5 / 8]))
    assert np.allclose(seam, 0.5 * (pixels[0, 0] + pixels[0, -1]), atol=1e-7)
    # Beyond the first row's centre towards the pole: clamped to that row.
    assert np.allclose(sample_bilinear(pixels, np.array([0.5 / 16]), np.array([0.0])), pixels[0, 0], atol=1e-7)


def test_studio_image_is_its_analytic_radiance_sampled():
    pixels = studio(64, 32)
    env = Environment(pixels)
    dirs = texel_directions(64, 32).reshape(-1, 3)
    assert np.allclose(env.radiance(dirs), studio_radiance(dirs).reshape(-1, 3), rtol=1e-6, atol=1e-6)
    assert pixels.max() > 4.0                               # high dynamic range: the soft boxes


def test_environment_file_round_trip_and_srgb_png(tmp_path):
    import OpenImageIO as oiio

    pixels = studio(32, 16)
    path = write_environment(tmp_path / "env.exr", pixels)
    back = read_environment(path)
    assert back.shape == (16, 32, 3)
    assert np.allclose(back, pixels, rtol=1e-3, atol=1e-3)  # half floats
    png = tmp_path / "grey.png"
    out = oiio.ImageOutput.create(str(png))
    out.open(str(png), oiio.ImageSpec(4, 2, 1, oiio.UINT8))
    out.write_image(np.full((2, 4, 1), 188, dtype=np.uint8))
    out.close()
    grey = read_environment(png)
    assert grey.shape == (2, 4, 3)
    assert np.allclose(grey, ((188 / 255 + 0.055) / 1.055) ** 2.4, atol=1e-6)   # sRGB decoded to linear


def test_environment_rejects_bad_images():
    from gpuobjects.errors import InputError

    with pytest.raises(InputError, match="finite"):
        Environment(np.full((4, 8, 3), np.nan, dtype=np.float32))
    with pytest.raises(InputError, match="W >= 2"):
        Environment(np.zeros((4, 1, 3), dtype=np.float32))


def test_radiance_hdr_files_read_linear(tmp_path):
    """Radiance .hdr (RGBE) is linear like EXR: values above 1 survive."""
    import OpenImageIO as oiio

    pixels = studio(32, 16)
    path = tmp_path / "env.hdr"
    out = oiio.ImageOutput.create(str(path))
    assert out is not None, oiio.geterror()
    out.open(str(path), oiio.ImageSpec(32, 16, 3, oiio.FLOAT))
    out.write_image(pixels)
    out.close()
    back = read_environment(path)
    assert back.max() > 4.0
    assert np.allclose(back, pixels, rtol=0.02, atol=1e-3)      # RGBE keeps 8 bits of mantissa

"""Layer 2: the shading on GL against its float64 twin: environment
background, mirror reflection, refraction through every closed primitive,
meshes, total internal reflection, Fresnel; and the shader variants."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh

from support.scenes import LIGHTS, Camera, box_mesh, plane_mesh, scene, sphere
from support.frames import compare_colour, interior
from support.tolerances import SHADING_TOL as TOL
from gpuobjects import Material, Mesh
from gpuobjects.environment import Environment, studio, texel_directions
from gpuobjects.primitives import Box, Circle, Quadric
from gpuobjects.reference import trace
from gpuobjects.shading import interior_exit, refract
from support.catalogue import CLOSED, make

pytestmark = pytest.mark.gl

GLASS = Material("glass", (0.9, 0.95, 1.0), 0.5, 60.0, 0.0, 0.9, 1.5)
MIRROR = Material("mirror", (0.0, 0.0, 0.0), 0.0, 1.0, 1.0, 0.0, 1.5)


def analytic_environment(width=256, height=128) -> Environment:
    """A smooth pattern known in closed form: a colour ramp over the sphere
    of directions with a low-frequency ripple in azimuth."""
    w = texel_directions(width, height)
    phi = np.arctan2(w[..., 0], -w[..., 2])
    pixels = np.stack([0.5 + 0.45 * w[..., 0], 0.5 + 0.45 * w[..., 1],
                       0.5 + 0.3 * w[..., 2] + 0.15 * np.cos(3.0 * phi)], axis=-1)
    return Environment(pixels.astype(np.float32))


def with_environment(sc, env):
    return replace(sc, environment=env)


def test_environment_background_matches_twin(renderer):
    cam = Camera(eye=[0.0, 0.0, 0.0], target=[0.3, 0.4, -1.0], fov_y=70.0, resolution=(96, 64))
    sc = with_environment(scene(cam, sphere([0.0, 0.0, -4.0], 0.5)), Environment(studio(256, 128)))
    frame, ref, compared = compare_colour(renderer, sc)
    assert compared[ref.object_id == 0].sum() > 4000
    assert np.all(frame.color[ref.object_id == 0, 3] == 0.0) and np.all(frame.object_id[ref.object_id == 0] == 0)


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_mirror_sphere_matches_twin_per_pixel(renderer, projection):
    """A perfect mirror (reflect = 1, no diffuse) shows the environment in
    the mirror direction; the twin's lookup of the same image is within
    1/255 away from the silhouette, and that lookup is the analytic pattern."""
    cam = Camera(eye=[0.4, 0.8, 4.0], target=[0.0, 0.0, 0.0], projection=projection, fov_y=40.0,
                 view_height=2.6, resolution=(120, 100))
    env = analytic_environment()
    sc = with_environment(scene(cam, sphere([0.0, 0.0, 0.0], 1.0, MIRROR), lights=()), env)
    frame, ref, compared = compare_colour(renderer, sc)
    on_sphere = compared & (ref.object_id == 1)
    assert on_sphere.sum() > 3000
    # The twin's lookup against the closed form at the mirror directions.
    t, k, n, _, o, d, _ = trace(sc)
    hit = k == 0
    r = d[hit] - 2.0 * np.einsum("rk,rk->r", d[hit], n[hit])[:, None] * n[hit]
    phi = np.arctan2(r[:, 0], -r[:, 2])
    exact = np.stack([0.5 + 0.45 * r[:, 0], 0.5 + 0.45 * r[:, 1], 0.5 + 0.3 * r[:, 2] + 0.15 * np.cos(3 * phi)], -1)
    mask = on_sphere.ravel()[hit]
    assert np.abs(ref.color.reshape(-1, 4)[hit][mask, :3] - exact[mask]).max() < 0.01   # the texels' spacing


@pytest.mark.parametrize("kind", CLOSED)
def test_refraction_through_each_closed_primitive_matches_twin(renderer, kind):
    rng = np.random.default_rng(11)
    obj = replace(make(kind, rng), material=GLASS)
    cam = Camera(eye=[0.6, 1.1, 4.2], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(80, 64))
    sc = with_environment(scene(cam, obj), Environment(studio(256, 128)))
    compare_colour(renderer, sc, min_fraction=0.8)


@pytest.mark.parametrize("kind", ["circle", "cylinder open", "mesh sphere"])
def test_refraction_of_thin_surfaces_and_meshes_matches_twin(renderer, kind):
    """Surfaces without inside pass light straight through; a mesh refracts
    once, at the surface the fragment stage sees."""
    cam = Camera(eye=[0.3, 0.9, 4.0], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(80, 64))
    if kind == "mesh sphere":
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        obj = Mesh.from_trimesh(mesh, material=replace(GLASS, reflect=0.2))
    elif kind == "circle":
        obj = Circle(np.zeros(3), 1.0, np.array([0.2, 0.4, 1.0]), GLASS)
    else:
        obj = replace(make(kind, np.random.default_rng(2)), material=GLASS)
    sc = with_environment(scene(cam, obj), Environment(studio(256, 128)))
    compare_colour(renderer, sc, min_fraction=0.8)


def test_refraction_with_index_one_is_the_straight_environment(renderer):
    """ior = 1, all refracted, no highlight: every solid disappears into the
    environment behind it (the background the same camera sees)."""
    clear = Material("clear", (1.0, 0.0, 0.0), 0.0, 1.0, 0.0, 1.0, 1.0)
    cam = Camera(eye=[0.3, 0.5, 4.0], target=[0.0, 0.0, 0.0], fov_y=50.0, resolution=(128, 96))
    env = Environment(studio(256, 128))
    objects = (sphere([-1.3, 0.0, 0.0], 0.7, clear), replace(make("box", np.random.default_rng(1), 0.6), material=clear),
               replace(make("tetrahedron", np.random.default_rng(4), 0.7, (1.4, 0.3, 0.0)), material=clear))
    empty = renderer.render(with_environment(scene(cam), env))
    frame = renderer.render(with_environment(scene(cam, *objects), env))
    inside = interior(frame.object_id, 1) & frame.coverage
    assert inside.sum() > 1000
    assert np.abs(frame.color[inside, :3] - empty.color[inside, :3]).max() <= TOL


def step_environment(width=64, height=32) -> Environment:
    """White behind the camera (+z), black ahead (-z): at the centre of a
    sphere straight ahead the mirror sees 1, the refracted ray sees 0."""
    w = texel_directions(width, height)
    return Environment(np.repeat((w[..., 2:3] > 0.0).astype(np.float32), 3, axis=2))


@pytest.mark.parametrize("ior", [1.33, 1.5, 2.4])
def test_fresnel_at_normal_incidence_on_gl(renderer, ior):
    """The centre ray meets the sphere head on and passes undeviated: the
    colour is the Fresnel weight alone, ((n - 1) / (n + 1))^2."""
    cam = Camera(eye=[0.0, 0.0, 5.0], target=[0.0, 0.0, 0.0], fov_y=30.0, resolution=(33, 33))
    glass = Material("g", (0.0, 0.0, 0.0), 0.0, 1.0, 0.0, 1.0, ior)
    frame = renderer.render(with_environment(scene(cam, sphere([0.0, 0.0, 0.0], 1.0, glass), lights=()),
                                             step_environment()))
    assert frame.color[16, 16, :3] == pytest.approx(np.full(3, ((ior - 1) / (ior + 1)) ** 2), abs=1e-5)


def test_mirror_weight_is_schlick_of_reflect(renderer):
    cam = Camera(eye=[0.0, 0.0, 5.0], target=[0.0, 0.0, 0.0], fov_y=30.0, resolution=(33, 33))
    metal = Material("m", (0.0, 0.0, 0.0), 0.0, 1.0, 0.3, 0.0, 1.5)
    frame = renderer.render(with_environment(scene(cam, sphere([0.0, 0.0, 0.0], 1.0, metal), lights=()),
                                             step_environment()))
    assert frame.color[16, 16, :3] == pytest.approx(np.full(3, 0.3), abs=1e-5)


def test_total_internal_reflection_in_a_glass_cube_matches_twin(renderer):
    """Seen obliquely, much of a glass cube's light reflects totally off its
    sides on the way through; those pixels match the twin."""
    cube = Box(np.zeros(3), np.full(3, 0.8), np.eye(3), replace(GLASS, refract=1.0, specular=0.0))
    cam = Camera(eye=[2.2, 2.6, 3.4], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(96, 80))
    sc = with_environment(scene(cam, cube), Environment(studio(256, 128)))
    frame, ref, compared = compare_colour(renderer, sc, min_fraction=0.8)
    t, k, n, _, o, d, _ = trace(sc)
    hit = k == 0
    p = o[hit] + t[hit, None] * d[hit]
    inward, _ = refract(d[hit], n[hit], 1.0 / 1.5)
    _, reflections = interior_exit(lambda a, b, _: cube.hits(a, b), p, inward, 1.5)
    tir = np.zeros(hit.shape, dtype=bool)
    tir[np.flatnonzero(hit)[reflections > 0]] = True
    tir = tir.reshape(ref.object_id.shape) & compared
    assert tir.sum() > 0.2 * (compared & (ref.object_id == 1)).sum(), f"only {tir.sum()} TIR pixels"


def test_eye_inside_a_glass_sphere_matches_twin(renderer):
    """From off-centre inside, rays meet the surface beyond the critical
    angle on one side (all mirror) and refract out on the other."""
    cam = Camera(eye=[0.75, 0.0, 0.0], target=[0.75, 0.0, -1.0], fov_y=100.0, near=0.01, resolution=(80, 60))
    glass = replace(GLASS, specular=0.0)
    sc = with_environment(scene(cam, sphere([0.0, 0.0, 0.0], 1.0, glass)), Environment(studio(256, 128)))
    frame, ref, compared = compare_colour(renderer, sc, margin_px=1)
    t, k, n, _, o, d, _ = trace(sc)
    cos = -np.einsum("rk,rk->r", n, d)                      # n is outward, the eye inside
    assert (cos[k == 0] < np.sqrt(1.0 - 1.0 / 1.5 ** 2)).mean() > 0.1   # some pixels beyond the critical angle


def test_mixed_scene_meshes_and_primitives_share_the_environment(renderer):
    """A reflective mesh plane under a glass sphere and a mirror ellipsoid."""
    cam = Camera(eye=[0.0, 1.6, 5.0], target=[0.0, 0.0, 0.0], fov_y=45.0, resolution=(96, 64))
    floor = plane_mesh(size=3.0, height=-1.0, material=Material("floor", (0.4, 0.4, 0.4), 0.2, 20.0, 0.3))
    # (x - 1.3)^2 / 0.5^2 + y^2 / 0.9^2 + z^2 / 0.5^2 <= 1
    a = np.diag([4.0, 1.0 / 0.81, 4.0])
    c = np.array([1.3, 0.0, 0.0])
    q = np.block([[a, (-a @ c)[:, None]], [(-a @ c)[None, :], np.array([[c @ a @ c - 1.0]])]])
    ellipsoid = Quadric(q, None, True, MIRROR)
    sc = with_environment(scene(cam, floor, sphere([-0.9, 0.0, 0.0], 0.8, GLASS), ellipsoid, lights=LIGHTS),
                          Environment(studio(256, 128)))
    compare_colour(renderer, sc, min_fraction=0.8)


# -- shader variants ---------------------------------------------------------------
ENV_CODE = ("environment(", "u_env_map", "u_env_color", "schlick", "dielectric_fresnel", "transmitted_direction",
            "refract(", "reflect(")


def code(program) -> str:
    """A program's assembled source without its comments."""
    import re

    return re.sub(r"//[^\n]*|/\*.*?\*/", "", program.source, flags=re.S)


def programs_of(renderer, sc):
    from gpuobjects.gl.renderer import Renderer

    fresh = Renderer(renderer.ctx)
    try:
        fresh.render(sc)
        return list(fresh.programs)
    finally:
        fresh.release()


def test_plain_scene_compiles_no_environment_or_refraction_code(renderer):
    cam = Camera(eye=[0.0, 0.0, 4.0], target=[0.0, 0.0, 0.0], resolution=(32, 24))
    plain = scene(cam, sphere([0.0, 0.0, 0.0], 1.0), box_mesh([1.0, 0.0, 0.0], [0.5, 0.5, 0.5]),
                  make("box", np.random.default_rng(0)))
    programs = programs_of(renderer, plain)
    assert len(programs) == 3
    for program in programs:
        for word in ENV_CODE:
            assert word not in code(program), word
        assert not {"USE_REFRACTION", "USE_REFLECTION", "HAS_ENVMAP"} & set(program.defines)
    # An environment the scene only shows adds the background program alone.
    shown = programs_of(renderer, with_environment(plain, Environment(studio(32, 16))))
    assert len(shown) == 4
    assert sum("u_env_map" in code(p) for p in shown) == 1


def test_each_feature_adds_only_its_code(renderer):
    cam = Camera(eye=[0.0, 0.0, 4.0], target=[0.0, 0.0, 0.0], resolution=(32, 24))
    mirror_only = programs_of(renderer, scene(cam, sphere([0.0, 0.0, 0.0], 1.0, MIRROR)))
    assert len(mirror_only) == 1
    src = code(mirror_only[0])
    assert "schlick" in src and "u_env_color" in src
    assert "transmitted_direction" not in src and "dielectric_fresnel" not in src and "u_env_map" not in src
    glass = programs_of(renderer, with_environment(
        scene(cam, replace(make("box", np.random.default_rng(0)), material=GLASS)),
        Environment(studio(32, 16), background=False)))
    assert len(glass) == 1
    src = code(glass[0])
    assert "transmitted_direction" in src and "hits_box" in src and "u_env_map" in src
    assert {"USE_REFRACTION", "HAS_ENVMAP", "PRIM_HITS"} <= set(glass[0].defines)


def test_program_cache_holds_one_program_per_variant(renderer):
    from gpuobjects.gl.renderer import Renderer

    cam = Camera(eye=[0.0, 0.0, 6.0], target=[0.0, 0.0, 0.0], resolution=(32, 24))
    sc = scene(cam, sphere([-1.0, 0.0, 0.0], 0.5, GLASS), sphere([1.0, 0.0, 0.0], 0.5, GLASS),
               sphere([0.0, 1.0, 0.0], 0.5))
    fresh = Renderer(renderer.ctx)
    try:
        fresh.render(sc)
        first = {id(p) for p in fresh.programs}
        fresh.render(sc)
        assert len(fresh.programs) == 2 and {id(p) for p in fresh.programs} == first
    finally:
        fresh.release()


def test_hidden_environment_with_intensity_still_lights_the_mirror(renderer):
    """``background = false``: the background colour shows behind the
    objects while the mirror sees the image, scaled by ``intensity``."""
    cam = Camera(eye=[0.0, 0.5, 4.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(64, 48))
    env = Environment(studio(128, 64), intensity=2.0, background=False)
    sc = replace(with_environment(scene(cam, sphere([0.0, 0.0, 0.0], 1.0, MIRROR), lights=()), env),
                 background=(0.2, 0.1, 0.05))
    frame, ref, compared = compare_colour(renderer, sc)
    assert np.allclose(frame.color[frame.object_id == 0, :3], (0.2, 0.1, 0.05))
    assert ref.color[ref.object_id == 1, :3].max() > 2.0          # HDR soft boxes, doubled

"""compare: tessellation levels, their measured error against analysis, the
sweep's claims (error falls with triangles, procedural below every mesh
level at every zoom), memory accounting, the outputs and the command line."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from support.scenes import Camera, scene
from gpuobjects import Material, Mesh
from gpuobjects.compare.metrics import silhouette_error
from gpuobjects.compare.sweep import Settings, cheapest, object_rows
from gpuobjects.primitives import Box, Circle, Cylinder, Sphere
from gpuobjects.primitives.meshing import (decimation_levels, distance_to_mesh, edge_samples, geometric_error,
                                           point_triangle_distance)
from gpuobjects.resources import scene_dir


def sagitta(mesh, radius=1.0):
    """The analytic chord error of a mesh inscribed in a sphere: over its
    faces, the sphere's height above the face plane at the circumcentre,
    r - sqrt(r^2 - R_c^2) with R_c the face's circumradius."""
    a, b, c = (np.linalg.norm(mesh.triangles[:, i] - mesh.triangles[:, (i + 1) % 3], axis=1) for i in range(3))
    area = mesh.area_faces
    circum = a * b * c / (4.0 * area)
    return float((radius - np.sqrt(radius ** 2 - circum ** 2)).max())


@pytest.mark.parametrize("family", ["icosphere", "uv"])
def test_sphere_chord_error_matches_the_analytic_formula(family):
    ball = Sphere.make([0.0, 0.0, 0.0], 1.0)
    levels = ball.mesh_levels() if family == "icosphere" else ball.mesh_families()["uv sphere"]
    for name, mesh in levels[:6]:
        assert np.allclose(np.linalg.norm(mesh.vertices, axis=1), 1.0)        # inscribed
        measured = geometric_error(ball, mesh, samples=200000)[0]
        expected = sagitta(mesh)
        # vertices and face centres are sampled, not circumcentres: within 10 %, never above
        assert expected * 0.9 <= measured <= expected * (1 + 1e-9), (name, measured, expected)
    ico0 = ball.mesh_levels()[0][1]
    r_in = np.sqrt(3.0) * (3.0 + np.sqrt(5.0)) / (3.0 * np.sqrt(10.0 + 2.0 * np.sqrt(5.0)))
    assert geometric_error(ball, ico0)[0] == pytest.approx(1.0 - r_in, rel=1e-9)   # icosahedron: 1 - inradius


def test_levels_span_six_decades_and_error_falls():
    for obj in (Sphere.make([0.0, 0.0, 0.0], 1.0), Cylinder.make([0, -1, 0], [0, 1, 0], 0.5),
                Box([0.0, 0.0, 0.0], [0.5, 0.4, 0.3])):
        levels = obj.mesh_levels()
        tris = [len(m.faces) for _, m in levels]
        assert len(levels) >= 6 and tris[0] <= 20 and tris[-1] >= 5e5 and tris == sorted(tris)
        errs = [geometric_error(obj, m)[0] for _, m in levels[:5]]
        if obj.TYPE == "box":
            assert max(errs) < 1e-12                     # exact at every level
        else:
            assert all(b < a for a, b in zip(errs, errs[1:])), errs
    # a cylinder of n sections: the chord error r (1 - cos(pi / n)), exactly
    rod = Cylinder.make([0, -1, 0], [0, 1, 0], 0.5)
    for name, mesh in rod.mesh_levels()[:5]:
        n = int(name.split()[0])
        assert geometric_error(rod, mesh)[0] == pytest.approx(0.5 * (1 - np.cos(np.pi / n)), rel=0.05), name
    # the decimated family: the densest level simplified to each coarser level's count, then the densest
    levels = Sphere.make([0, 0, 0], 1.0).mesh_levels()[:6]
    dec = decimation_levels(levels)
    targets = [len(m.faces) for _, m in levels[:-1]]
    got = [len(m.faces) for _, m in dec[:-1]]
    assert len(got) == len(targets) and all(abs(g - t) <= 0.1 * t for g, t in zip(got, targets)), (got, targets)
    assert dec[-1][1] is levels[-1][1]


def test_distances():
    box = Box([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
    pts = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0], [0.5, 0.2, 0.0]])
    assert np.allclose(box.distance(pts), [1.0, 1.0, np.sqrt(2.0), 0.5])
    mesh = trimesh.creation.box(extents=[2, 2, 2])
    assert np.allclose(distance_to_mesh(mesh, pts), [1.0, 1.0, np.sqrt(2.0), 0.5])


def test_distance_to_mesh_is_the_nearest_triangle_of_all():
    # against every triangle, brute force, on a lumpy mesh: the AABB tree's nearest is the nearest
    rng = np.random.default_rng(3)
    mesh = trimesh.creation.icosphere(2)
    mesh.vertices *= rng.uniform(0.6, 1.4, (len(mesh.vertices), 1))
    pts = rng.normal(size=(300, 3)) * rng.uniform(0.1, 2.0, (300, 1))
    brute = point_triangle_distance(np.repeat(mesh.triangles, len(pts), axis=0),
                                    np.tile(pts, (len(mesh.faces), 1))).reshape(len(mesh.faces), -1).min(axis=0)
    assert np.allclose(distance_to_mesh(mesh, pts), brute, rtol=1e-12, atol=1e-15)
    # trimesh's closest point agrees on well-shaped triangles
    tri = mesh.triangles[rng.integers(0, len(mesh.faces), 300)]
    theirs = np.linalg.norm(trimesh.triangles.closest_point(tri, pts) - pts, axis=1)
    assert np.allclose(point_triangle_distance(tri, pts), theirs, rtol=1e-9, atol=1e-12)


def test_point_triangle_distance_loses_nothing_on_slivers():
    # a fan triangle of a 65,536-gon: a point inside it is on it, one beside it off by its offset
    # (barycentric solutions, libigl's and trimesh's, read 3e-9 here)
    theta = 2 * np.pi / 65536
    tri = np.array([[[0.0, 0.0, 0.0], [0.55, 0.0, 0.0], [0.55 * np.cos(theta), 0.55 * np.sin(theta), 0.0]]])
    inside = np.array([[0.2 * np.cos(0.42 * theta), 0.2 * np.sin(0.42 * theta), 0.0]])
    assert point_triangle_distance(tri, inside)[0] < 1e-16
    above = inside + [0.0, 0.0, 1e-12]
    assert point_triangle_distance(tri, above)[0] == pytest.approx(1e-12, rel=1e-6)
    beside = np.array([[0.3, -1e-11, 0.0]])                 # 1e-11 below the first spoke, in the plane
    assert point_triangle_distance(tri, beside)[0] == pytest.approx(1e-11, rel=1e-4)


@pytest.mark.parametrize("kind", ["cylinder", "circle"])
def test_geometric_error_is_the_chord_error_at_every_level(kind):
    # the sagitta r (1 - cos(pi / n)) of n sections, up to 16,384: a cylinder's long thin sides
    # (candidate triangles under surface samples missed the nearest from 4,096 sections, reading
    # up to 5,000 times too large) and a circle's segments beyond its n-gon, which random rays
    # seldom hit (the 256-gon read 5e-14 against 4.1e-5): the edge samples find them
    r = 0.55
    obj = (Cylinder.make([0.3, -0.5, 0.2], [0.1, 0.5, -0.3], r) if kind == "cylinder"
           else Circle(np.array([-1.0, 0.75, 2.6]), r, np.array([0.2, 0.3, 1.0])))
    for name, mesh in obj.mesh_levels()[:7]:
        n = int(name.split()[0].split("-")[0])
        assert geometric_error(obj, mesh)[0] == pytest.approx(r * (1 - np.cos(np.pi / n)), rel=1e-6), name


def test_edge_samples_lie_on_the_surfaces_edge():
    disk = Circle(np.array([0.4, -0.2, 1.0]), 0.8, np.array([1.0, 2.0, -0.5]))
    for _, mesh in disk.mesh_levels()[:4]:
        pts = edge_samples(disk, mesh, np.random.default_rng(0))
        assert len(pts) == 3 * len(mesh.faces)            # a quarter, half and three quarters along each rim edge
        assert np.allclose(np.linalg.norm(pts - disk.center, axis=1), 0.8, rtol=1e-12)
        assert np.abs(disk.distance(pts)).max() < 1e-14
    assert len(edge_samples(Sphere.make([0, 0, 0], 1.0), trimesh.creation.icosphere(1), None)) == 0   # closed


def test_silhouette_error_is_subpixel():
    truth = np.zeros((20, 20), dtype=bool)
    truth[:, :10] = True
    shifted = np.zeros_like(truth)
    shifted[:, :13] = True
    assert silhouette_error(shifted, truth) == (2.5, 1.5)     # whole pixels, less half a pixel
    assert silhouette_error(truth, truth) == (0.0, 0.0)


@pytest.mark.gl
def test_sweep_claims_and_memory_accounting(renderer):
    ball = Sphere.make([0.0, 0.0, 0.0], 1.0, Material("grey", (0.7, 0.7, 0.7), 0.3, 20.0))
    sc = scene(Camera(eye=[0.0, 0.0, 4.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(64, 64)), ball)
    rows = object_rows(renderer, sc, ball, Settings(resolution=(64, 64), zooms=(1.0, 100.0, 10000.0), frames=1,
                                                    warmup=0, decimation=False, max_triangles=6000))
    mesh = [r for r in rows if r["path"] == "mesh" and r["family"] == "subdivision"]
    proc = {r["zoom"]: r for r in rows if r["path"] == "procedural"}
    for zoom in (1.0, 100.0, 10000.0):
        here = [r for r in mesh if r["zoom"] == zoom]
        assert all(r["silhouette_err_px"] >= proc[zoom]["silhouette_err_px"] for r in here), zoom
        assert max(r["silhouette_err_px"] for r in here) > proc[zoom]["silhouette_err_px"]
        assert proc[zoom]["depth_err_rel_max"] < 1e-5
    at1 = sorted((r for r in mesh if r["zoom"] == 1.0), key=lambda r: r["triangles"])
    errs = [r["silhouette_err_px"] for r in at1]
    assert all(b < a or b == a == 0.0 for a, b in zip(errs, errs[1:])), errs
    assert all(b["geom_err_max"] < a["geom_err_max"] for a, b in zip(at1, at1[1:]))
    # Memory: what the GL buffers hold, read back from the moderngl objects.
    levels = dict(ball.mesh_levels().up_to(6000))       # built once, not once a row; the big ones not at all
    for r in at1:
        level = levels[r["level"]]
        drawn = Mesh.from_level(level)
        gpu = renderer.prepare(scene(sc.camera, drawn))
        try:
            sizes = sum(b.size for p in gpu.passes for b in p.buffers)
            assert r["memory_bytes"] == sizes == gpu.memory_bytes()
            assert sizes == len(drawn.vertices) * 24 + len(drawn.faces) * 12
        finally:
            gpu.release()
        assert r["vertices"] == 3 * r["triangles"]
    assert proc[1.0]["memory_bytes"] == 16 and proc[1.0]["vertices"] == 6      # one vec4, one quad
    from gpuobjects.compare.pyrender_timing import available

    if available():                     # the same meshes through pyrender, timed in its own process
        assert all(r["pyrender_ms"] > 0.0 for r in at1)
        assert all(r["pyrender_ms"] is None for r in mesh if r["zoom"] != 1.0)
    best = cheapest(rows, 0.5)
    first = next(t for t in best if t["zoom"] == 1.0)
    assert first["mesh"] is not None and first["mesh"]["silhouette_err_px"] <= 0.5
    assert all(r["triangles"] >= first["mesh"]["triangles"] for r in at1 if r["silhouette_err_px"] <= 0.5)
    assert next(t for t in best if t["zoom"] == 10000.0)["mesh"] is None     # no level holds 0.5 px at 1e4x


@pytest.mark.gl
def test_compare_command_writes_every_output(tmp_path, renderer):
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "gpuobjects", "compare", str(scene_dir() / "compare_sphere.toml"),
                        "-o", str(out), "--width", "48", "--zooms", "1,100", "--frames", "1",
                        "--max-triangles", "2000", "--no-decimation", "--target-error", "1"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names = {p.name for p in out.iterdir()}
    assert {"results.csv", "results.json", "summary.md", "pareto_error_vs_time.png", "memory_vs_error.png",
            "silhouette_error_vs_zoom.png"} <= names
    assert not any(n.startswith(".") for n in names)                      # no temporary left
    rows = list(csv.DictReader(open(out / "results.csv")))
    for key in ("object", "path", "level", "triangles", "zoom", "silhouette_err_px", "depth_err_rel_max",
                "normal_err_deg_max", "memory_bytes", "upload_bytes", "frame_ms"):
        assert key in rows[0]
    assert {row["path"] for row in rows} == {"procedural", "mesh"}
    data = json.loads((out / "results.json").read_text())
    assert len(data["rows"]) == len(rows) and data["target"]
    assert "Cheapest mesh level" in (out / "summary.md").read_text()


@pytest.mark.parametrize("args, words", [
    (["--zooms", "0.5"], "--zooms"), (["--zooms", "a,b"], "--zooms"), (["--target-error", "0"], "--target-error"),
])
def test_compare_bad_options_exit_2(tmp_path, args, words):
    r = subprocess.run([sys.executable, "-m", "gpuobjects", "compare", "-o", str(tmp_path / "o"), *args],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_compare_refuses_an_object_out_of_view_before_any_work(tmp_path):
    """An object the camera shows none of (behind it) has no silhouette to zoom into: compare
    ended in a ValueError traceback from the sweep. Now exit 2 naming the object, before any mesh
    level is built (the fuzzer found it with a CSG whose shapes no longer meet)."""
    (tmp_path / "s.toml").write_text(
        '[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\nresolution = [32, 32]\n'
        '[[object]]\ntype = "sphere"\ncenter = [0, 0, 0]\nradius = 1\n'
        '[[object]]\ntype = "torus"\ncenter = [0, 0, 9]\nmajor_radius = 0.5\nminor_radius = 0.2\n')
    r = subprocess.run([sys.executable, "-m", "gpuobjects", "compare", "s.toml", "-o", str(tmp_path / "o"),
                        "--zooms", "1"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "s.toml: object[1] (torus): the camera (32 x 32) shows none of it" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_coverage_error_at_equal_samples(renderer):
    """The coverage column: at one sample alpha is 0 or 1, off the true area coverage by about
    a quarter on silhouette pixels; at 4 samples the procedural path's error falls by half
    or more, and the coarsest mesh level's stays above the procedural's at the same count."""
    ball = Sphere.make([0.0, 0.0, 0.0], 1.0, Material("grey", (0.7, 0.7, 0.7), 0.3, 20.0))
    by = {}
    for samples in (1, 4):
        cam = Camera(eye=[0.0, 0.0, 4.0], target=[0.0, 0.0, 0.0], fov_y=40.0, resolution=(64, 64), samples=samples)
        sc = scene(cam, ball)
        rows = object_rows(renderer, sc, ball, Settings(resolution=(64, 64), zooms=(1.0,), frames=1, warmup=0,
                                                        decimation=False, max_triangles=200, pyrender=False))
        assert all(r["samples"] == samples for r in rows)
        by[samples] = rows
    proc = {n: next(r for r in rows if r["path"] == "procedural") for n, rows in by.items()}
    assert 0.08 < proc[1]["coverage_err_mean"] < 0.35
    assert proc[4]["coverage_err_mean"] < 0.5 * proc[1]["coverage_err_mean"]
    coarse = min((r for r in by[4] if r["path"] == "mesh"), key=lambda r: r["triangles"])
    assert coarse["coverage_err_mean"] > proc[4]["coverage_err_mean"]


def test_plots_put_each_row_where_it_was_measured():
    """The report's log axes: a frame under a millisecond stays where it was measured (a floor
    of 1 once drew every procedural frame of the gallery at 1 ms), memory of 0 B goes to 1."""
    from gpuobjects.compare.report import log_axis_values

    rows = [{"frame_ms": 0.56, "memory_bytes": 0}, {"frame_ms": 13.45, "memory_bytes": 5_449_056}]
    assert log_axis_values(rows, "frame_ms") == [0.56, 13.45]
    assert log_axis_values(rows, "memory_bytes") == [1.0, 5_449_056.0]

"""USD stages in and out (docs/usd.md): each implicit prim read exactly (its solid against
USD's definition, its frame against the twin per pixel), with and without non-uniform scale;
the same stage Y-up and Z-up; cameras, lights, materials; points and instancers as sphere
sets; meshes; what is skipped and what is refused; the export's round trip."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from support.cli import run
from support.frames import check_against_twin, interior
from gpuobjects.reference import unstable_pixels
from gpuobjects.scene import load_scene, parse_scene
from gpuobjects import SphereSet

pxr = pytest.importorskip("pxr")

HEADER = """#usda 1.0
(
    metersPerUnit = 1
    upAxis = "{up}"
)
"""
CAMERA = """
def Camera "Cam"
{{
    float focalLength = 35
    float horizontalAperture = 24
    float verticalAperture = 18
    float2 clippingRange = (0.05, 100)
    double3 xformOp:translate = ({eye})
    float3 xformOp:rotateXYZ = ({turn})
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateXYZ"]
}}
"""
LIGHT = """
def DistantLight "Sun"
{
    float inputs:intensity = 1
    float3 xformOp:rotateXYZ = (-40, 30, 0)
    uniform token[] xformOpOrder = ["xformOp:rotateXYZ"]
}
"""
SCALES = {"": "", "scaled": "float3 xformOp:scale = (1.3, 0.6, 0.8)"}
"""A prim's own transform: a turn and a shift, and in the scaled form a non-uniform scale
after the turn (along the parent's axes, not the prim's: a shear of the prim's frame)."""


def stage_text(body, up="Y", eye="0.4, 0.8, 5", turn="-9, 4, 0", lights=LIGHT):
    return HEADER.format(up=up) + CAMERA.format(eye=eye, turn=turn) + lights + body


def prim_text(kind, attrs, scale="", name="P"):
    ops = ['"xformOp:translate"'] + (['"xformOp:scale"'] if scale else []) + ['"xformOp:rotateXYZ"']
    return f"""
def {kind} "{name}"
{{
    {attrs}
    double3 xformOp:translate = (0.1, -0.05, 0.2)
    float3 xformOp:rotateXYZ = (23, -31, 12)
    {scale}
    uniform token[] xformOpOrder = [{", ".join(ops)}]
}}
"""


def bound(text, name="P"):
    """``text`` with its prim ``name`` given the MaterialBindingAPI its binding needs."""
    return text.replace(f'"{name}"\n{{', f'"{name}" (\n    prepend apiSchemas = ["MaterialBindingAPI"]\n)\n{{', 1)


def write(tmp_path, text, name="s.usda"):
    path = tmp_path / name
    path.write_text(text)
    return path


# The prims and USD's own definition of each solid (its schema), in the prim's local frame with
# its axis along z: inside(c) for canonical points c (N, 3).
def _axial_inside(r0, r1, h):
    return lambda c: (np.abs(c[:, 2]) <= h / 2) & (np.hypot(c[:, 0], c[:, 1]) <= r0 + (r1 - r0) * (c[:, 2] / h + 0.5))


def _capsule_inside(r0, r1, h):
    def inside(c):
        a, b = np.array([0, 0, -h / 2]), np.array([0, 0, h / 2])
        hull = np.zeros(len(c), dtype=bool)
        for s in np.linspace(0.0, 1.0, 2001):        # the hull of the spheres: the union along the spine
            p = a + s * (b - a)
            hull |= np.linalg.norm(c - p, axis=1) <= r0 + s * (r1 - r0)
        return hull
    return inside


PRIMS = {
    "Sphere": ("double radius = 0.9", lambda c: np.linalg.norm(c, axis=1) <= 0.9, 0.9),
    "Cube": ("double size = 1.4", lambda c: np.abs(c).max(axis=1) <= 0.7, 0.7),
    "Cylinder": ("uniform token axis = \"X\"\n    double radius = 0.5\n    double height = 1.6",
                 _axial_inside(0.5, 0.5, 1.6), 0.8),
    "Cone": ("uniform token axis = \"Y\"\n    double radius = 0.6\n    double height = 1.5",
             _axial_inside(0.6, 0.0, 1.5), 0.75),
    "Capsule": ("double radius = 0.4\n    double height = 1.0", _capsule_inside(0.4, 0.4, 1.0), 0.9),
    "Cylinder_1": ("double radiusBottom = 0.6\n    double radiusTop = 0.3\n    double height = 1.4",
                   _axial_inside(0.6, 0.3, 1.4), 0.7),
    "Capsule_1": ("uniform token axis = \"X\"\n    double radiusBottom = 0.5\n    double radiusTop = 0.25\n"
                  "    double height = 0.9", _capsule_inside(0.5, 0.25, 0.9), 0.95),
}
AXIS_OF = {"Cylinder": "X", "Cone": "Y", "Capsule_1": "X"}
TO_LOCAL = {"Z": np.eye(3), "X": np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]]),
            "Y": np.array([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]])}


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("kind", PRIMS)
def test_each_implicit_prim_is_usds_solid(tmp_path, kind, scale):
    """Points of USD's definition of the solid (the schema's attributes, axis, height without a
    capsule's caps, the cone's apex towards +axis), carried to world by USD's own composed
    transform, are inside the object read, and points outside it are outside."""
    from pxr import Usd, UsdGeom

    attrs, inside, size = PRIMS[kind]
    path = write(tmp_path, stage_text(prim_text(kind, attrs, SCALES[scale])))
    obj = load_scene(path).objects[0]
    expected = {"Sphere": ("sphere", "quadric"), "Cube": ("box", "parallelepiped"), "Cylinder": ("cylinder", "csg"),
                "Cone": ("cone", "csg"), "Capsule": ("capsule", "csg"), "Cylinder_1": ("cone", "csg"),
                "Capsule_1": ("csg", "csg")}[kind][bool(scale)]
    assert obj.TYPE == expected
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath("/P")
    m = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default())).T
    rng = np.random.default_rng(len(kind))
    c = rng.uniform(-1.2 * size, 1.2 * size, (6000, 3))
    local = c @ TO_LOCAL[AXIS_OF.get(kind, "Z")].T
    world = local @ m[:3, :3].T + m[:3, 3]
    want = inside(c)
    # leave out points within 1e-3 of the surface (the hull's sampled spine is coarser than that)
    shrunk, grown = inside(c * 1.003), inside(c / 1.003)
    clear = shrunk == grown
    assert want[clear].any() and (~want[clear]).any()
    np.testing.assert_array_equal(obj.contains(world)[clear], want[clear])


@pytest.mark.gl
@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("kind", [*PRIMS, "Plane"])
def test_each_implicit_prim_matches_the_twin(renderer, tmp_path, kind, scale):
    """The frame of each prim read from a stage against the twin of what was read, per pixel:
    depth within 1e-5, coverage off the 1e-3 px band."""
    attrs = PRIMS[kind][0] if kind != "Plane" else "uniform token axis = \"X\"\n    double width = 1.5\n" \
                                                    "    double length = 1.1"
    path = write(tmp_path, stage_text(prim_text(kind, attrs, SCALES[scale])))
    sc = load_scene(path)
    sc = sc.with_camera(sc.camera.with_resolution(96, 72))
    check_against_twin(renderer, sc, depth_rtol=1e-5, min_pixels=200)


@pytest.mark.parametrize("axis", ["X", "Y", "Z"])
def test_a_planes_width_and_length_lie_as_usd_says(tmp_path, axis):
    """The parallelogram read from a Plane is the rectangle of USD's own extent for it (width
    along x for axis Z or Y and z for X; length along y for Z or X and z for Y)."""
    from pxr import Usd, UsdGeom

    attrs = f'uniform token axis = "{axis}"\n    double width = 1.5\n    double length = 0.5'
    path = write(tmp_path, stage_text(prim_text("Plane", attrs, SCALES["scaled"])))
    obj = load_scene(path).objects[0]
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath("/P")
    extent = np.array(UsdGeom.Boundable.ComputeExtentFromPlugins(UsdGeom.Boundable(prim), Usd.TimeCode.Default()))
    m = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(Usd.TimeCode.Default())).T
    corners = obj.corner + np.array([[0, 0], [1, 0], [0, 1], [1, 1]]) @ np.stack([obj.edge1, obj.edge2])
    local = (corners - m[:3, 3]) @ np.linalg.inv(m[:3, :3]).T
    np.testing.assert_allclose(local.min(axis=0), extent[0], atol=1e-12)
    np.testing.assert_allclose(local.max(axis=0), extent[1], atol=1e-12)


def _frames_equal(renderer, a, b, depth_rtol=1e-6, color_tol=1e-5):
    fa, fb = renderer.render(a), renderer.render(b)
    unstable = unstable_pixels(a, eps_px=1e-3)
    assert not ((fa.object_id != fb.object_id) & ~unstable).any()
    m = interior(fa.object_id, 1) & (fa.object_id > 0)
    assert m.sum() > 200
    rel = np.abs(fa.depth[m] - fb.depth[m]) / fa.depth[m]
    assert rel.max() <= depth_rtol, rel.max()
    assert np.abs(fa.color[m] - fb.color[m]).max() <= color_tol
    return fa, fb


GROUP = "".join(prim_text(k, PRIMS[k][0], SCALES["scaled"] if i % 2 else "", name=f"P{i}").replace(
    "(0.1, -0.05, 0.2)", f"({1.9 * (i % 4) - 2.8}, {1.6 * (i // 4) - 0.8}, 0)") for i, k in enumerate(PRIMS))


@pytest.mark.gl
def test_the_same_stage_y_up_and_z_up_draws_the_same(renderer, tmp_path):
    """A Z-up stage holding the Y-up one under a quarter turn about x (what Y-up content is in
    Z-up coordinates), its camera and lights included, gives the Y-up stage's frame."""
    body = CAMERA.format(eye="0.2, 0.3, 9", turn="-3, 2, 0") + LIGHT + GROUP
    y_up = write(tmp_path, HEADER.format(up="Y") + body, "y.usda")
    z_up = write(tmp_path, HEADER.format(up="Z") + 'def Xform "Root"\n{\n    float3 xformOp:rotateXYZ = (90, 0, 0)\n'
                 '    uniform token[] xformOpOrder = ["xformOp:rotateXYZ"]\n' + body + "\n}\n", "z.usda")
    a, b = load_scene(y_up), load_scene(z_up, camera="/Root/Cam")
    assert np.allclose(a.camera.eye, b.camera.eye) and np.allclose(a.camera.up, b.camera.up)
    assert np.allclose(a.lights[0].vector, b.lights[0].vector)
    small = a.camera.with_resolution(128, 96)
    _frames_equal(renderer, a.with_camera(small), b.with_camera(b.camera.with_resolution(128, 96)))


def test_units_scale_the_world_to_metres(tmp_path):
    """metersPerUnit = 0.01 with every length 100 times larger is the same scene in metres."""
    small = stage_text(prim_text("Sphere", "double radius = 0.9"))
    big = small.replace("metersPerUnit = 1", "metersPerUnit = 0.01").replace("double radius = 0.9",
                                                                             "double radius = 90")
    big = big.replace("(0.1, -0.05, 0.2)", "(10, -5, 20)").replace("(0.4, 0.8, 5)", "(40, 80, 500)")
    big = big.replace("(0.05, 100)", "(5, 10000)")
    a, b = load_scene(write(tmp_path, small, "a.usda")).objects[0], load_scene(write(tmp_path, big, "b.usda"))
    assert np.allclose(b.objects[0].center, a.center) and np.isclose(b.objects[0].radius, a.radius)
    assert np.isclose(b.camera.near, 0.05) and np.allclose(b.camera.eye, [0.4, 0.8, 5.0])


def test_a_cameras_fov_comes_from_its_apertures(tmp_path):
    text = stage_text("")
    sc = load_scene(write(tmp_path, text))
    assert sc.camera.fov_y == pytest.approx(np.degrees(2 * np.arctan(9.0 / 35.0)), rel=1e-12)
    assert sc.camera.resolution == (512, 384)       # the apertures' 4 : 3, so both angles hold
    half_w = np.tan(np.radians(sc.camera.fov_y) / 2) * sc.camera.aspect
    assert half_w == pytest.approx(12.0 / 35.0, rel=1e-12)
    assert sc.camera.near == pytest.approx(0.05) and sc.camera.far == pytest.approx(100.0)
    ortho = text.replace("float focalLength = 35", 'token projection = "orthographic"\n    float focalLength = 35')
    cam = load_scene(write(tmp_path, ortho, "o.usda")).camera
    assert cam.orthographic and cam.view_height == pytest.approx(1.8)   # tenths of a unit
    assert cam.forward == pytest.approx(load_scene(write(tmp_path, ortho, "o.usda")).camera.forward)


def test_the_camera_is_chosen_and_without_one_the_stage_is_framed(tmp_path):
    two = stage_text(prim_text("Sphere", "double radius = 1") + CAMERA.format(eye="0, 0, 20", turn="0, 0, 0")
                     .replace('"Cam"', '"Far"'))
    path = write(tmp_path, two)
    assert load_scene(path).camera.eye == pytest.approx([0.4, 0.8, 5.0])
    assert load_scene(path, camera="/Far").camera.eye == pytest.approx([0.0, 0.0, 20.0])
    none = HEADER.format(up="Y") + prim_text("Sphere", "double radius = 1")
    sc = load_scene(write(tmp_path, none, "n.usda"))
    obj = sc.objects[0]
    assert sc.camera.forward @ (obj.center - sc.camera.eye) / np.linalg.norm(obj.center - sc.camera.eye) > 0.9999


def test_time_codes_read_animated_attributes(tmp_path):
    text = stage_text("""
def Sphere "Ball"
{
    double radius.timeSamples = { 1: 0.5, 10: 2 }
    double3 xformOp:translate.timeSamples = { 1: (0, 0, 0), 10: (3, 0, 0) }
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
""").replace("upAxis", "startTimeCode = 1\n    endTimeCode = 10\n    upAxis")
    path = write(tmp_path, text)
    first = load_scene(path).objects[0]
    assert first.radius == pytest.approx(0.5) and first.center == pytest.approx([0, 0, 0])
    mid = load_scene(path, time=5.5).objects[0]
    assert mid.radius == pytest.approx(1.25) and mid.center == pytest.approx([1.5, 0, 0])


def test_visibility_and_purpose(tmp_path):
    body = prim_text("Sphere", "double radius = 1", name="Shown")
    body += prim_text("Sphere", 'double radius = 1\n    token visibility = "invisible"', name="Hidden")
    body += prim_text("Cube", 'uniform token purpose = "proxy"', name="Proxy")
    body += prim_text("Cube", 'uniform token purpose = "guide"', name="Guide")
    body += prim_text("Cube", 'uniform token purpose = "render"', name="Render")
    body += 'def Xform "Off"\n{\n    token visibility = "invisible"\n' + prim_text("Sphere", "", name="Child") + "}\n"
    sc = load_scene(write(tmp_path, stage_text(body)))
    assert [o.name for o in sc.objects] == ["/Shown", "/Render"]
    assert sc.warnings == ()


# -- sphere sets ------------------------------------------------------------------------------------
CENTERS = [[-1.0, 0.25, 0.0], [-0.5, 0.5, 0.125], [0.0, 0.75, -0.25], [0.5, 0.5, 0.25], [1.0, 0.25, 0.0]]
RADII = [0.25, 0.375, 0.5, 0.375, 0.25]


def _toml_set():
    return parse_scene(f"""
[camera]
eye = [0.4, 0.8, 5.0]
target = [0.4, 0.6, 0.0]
resolution = [96, 72]
[[light]]
type = "directional"
direction = [-0.3, -1.0, -0.5]
[[material]]
name = "orange"
color = [0.875, 0.5, 0.125]
[[object]]
type = "spheres"
centers = {CENTERS}
radius = {RADII}
material = "orange"
""")


def _points(points):
    return ", ".join(f"({x}, {y}, {z})" for x, y, z in points)


@pytest.mark.gl
@pytest.mark.parametrize("form", ["Points", "PointInstancer"])
def test_points_and_instancers_equal_the_toml_sphere_set(renderer, tmp_path, form):
    """The same centres and radii (widths are diameters; an instance's scale times its
    prototype's radius) and the displayColor give the TOML set's frame, pixel for pixel."""
    if form == "Points":
        body = f"""
def Points "Set"
{{
    point3f[] points = [{_points(CENTERS)}]
    float[] widths = [{", ".join(str(2 * r) for r in RADII)}] (interpolation = "vertex")
    color3f[] primvars:displayColor = [(0.875, 0.5, 0.125)]
}}
"""
    else:
        body = f"""
def PointInstancer "Set"
{{
    rel prototypes = [</Set/Protos/Ball>]
    int[] protoIndices = [0, 0, 0, 0, 0]
    point3f[] positions = [{_points(np.array(CENTERS) - [0, 0, 1])}]
    float3[] scales = [{_points([[r, r, r] for r in RADII])}]
    color3f[] primvars:displayColor = [(0.875, 0.5, 0.125)] (interpolation = "constant")
    double3 xformOp:translate = (0, 0, 1)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def Scope "Protos"
    {{
        def Sphere "Ball"
        {{
            double radius = 1
        }}
    }}
}}
"""
    text = stage_text(body)
    sc = load_scene(write(tmp_path, text))
    toml = _toml_set()
    (obj,) = sc.objects
    assert obj.TYPE == "spheres" and obj.material.color == pytest.approx((0.875, 0.5, 0.125))
    np.testing.assert_allclose(obj.centers, CENTERS, rtol=0, atol=1e-15)
    np.testing.assert_allclose(obj.radii, RADII, rtol=1e-15)
    usd = replace(toml, objects=(replace(obj, material=toml.objects[0].material),))
    fa, fb = renderer.render(toml), renderer.render(usd)
    np.testing.assert_array_equal(fa.object_id, fb.object_id)
    np.testing.assert_array_equal(fa.depth, fb.depth)
    np.testing.assert_array_equal(fa.color, fb.color)


def test_per_point_colours_are_each_spheres(tmp_path, renderer):
    """A Points prim's per-point displayColor: each sphere's own colour (the set's per-sphere
    colour, sRGB8), equal to the TOML set with `colors`; no warning."""
    body = f"""
def Points "Set"
{{
    point3f[] points = [{_points(CENTERS)}]
    float[] widths = [0.5]
    color3f[] primvars:displayColor = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1)] (interpolation = "vertex")
}}
"""
    sc = load_scene(write(tmp_path, stage_text(body)))
    want = np.array([(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1)], dtype=np.float64)
    np.testing.assert_array_equal(sc.objects[0].colors, want)
    assert np.all(sc.objects[0].radii == 0.25)
    assert not any("/Set" in w and "colour" in w for w in sc.warnings)
    frame = renderer.render(sc)
    red = frame.color[..., 0] > 2.0 * np.maximum(frame.color[..., 1], frame.color[..., 2])
    blue = frame.color[..., 2] > 2.0 * np.maximum(frame.color[..., 0], frame.color[..., 1])
    assert red.sum() > 10 and blue.sum() > 10
    s = sc.objects[0]
    toml = replace(sc, objects=(SphereSet(s.centers, s.radii, s.material, "toml", colors=want),))
    np.testing.assert_array_equal(renderer.render(toml).color, frame.color)


# -- meshes ---------------------------------------------------------------------------------------
MESH = """
def Mesh "M"
{{
    uniform token subdivisionScheme = "{scheme}"
    uniform token orientation = "{orientation}"
    uniform bool doubleSided = {double}
    int[] faceVertexCounts = [4, 3, 4]
    int[] faceVertexIndices = [{indices}]
    point3f[] points = [(-1, -1, 0), (1, -1, 0), (1, 1, 0.2), (-1, 1, 0), (0, 1.8, 0.4), (-1.6, 0.2, 0.1),
                        (-1.4, -0.6, -0.2)]
    double3 xformOp:translate = (0, 0, 0.5)
    float3 xformOp:rotateXYZ = ({turn}, 10, 0)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateXYZ"]
}}
"""
CCW = "0, 1, 2, 3, 3, 2, 4, 0, 3, 5, 6"      # counter-clockwise seen from +z
CW = "3, 2, 1, 0, 4, 2, 3, 6, 5, 3, 0"       # the same faces the other way round


@pytest.mark.gl
@pytest.mark.parametrize("orientation", ["rightHanded", "leftHanded"])
@pytest.mark.parametrize("double", [1, 0])
def test_meshes_are_triangulated_oriented_and_culled(renderer, tmp_path, orientation, double):
    """Quads and pentagons fanned into triangles; a left-handed mesh's faces turned; a
    single-sided mesh shows only its front (back faces culled, as the twin does): seen from
    the front it covers, from behind it vanishes."""
    indices = CCW if orientation == "rightHanded" else CW
    for turn, front in ((0, True), (180, False)):
        body = MESH.format(scheme="none", orientation=orientation, double=double, indices=indices, turn=turn)
        sc = load_scene(write(tmp_path, stage_text(body)))
        (mesh,) = sc.objects
        assert len(mesh.faces) == 2 + 1 + 2 and mesh.double_sided == bool(double)
        sc = sc.with_camera(sc.camera.with_resolution(96, 72))
        if front or double:
            frame, ref, _ = check_against_twin(renderer, sc, min_pixels=200)
            assert frame.coverage.sum() > 1000
        else:
            assert not renderer.render(sc).coverage.any()
            from gpuobjects import render_reference
            assert not render_reference(sc).coverage.any()


def test_subdivision_surfaces_are_drawn_as_their_base_mesh_and_say_so(tmp_path):
    body = MESH.format(scheme="catmullClark", orientation="rightHanded", double=1, indices=CCW, turn=0)
    sc = load_scene(write(tmp_path, stage_text(body)))
    assert len(sc.objects[0].faces) == 5
    assert sc.warnings == ("subdivision surfaces (catmullClark) are drawn as their base mesh: /M",)


def test_authored_face_varying_normals_are_kept(tmp_path):
    body = MESH.format(scheme="none", orientation="rightHanded", double=1, indices=CCW, turn=0).replace(
        "    uniform token[]", "    normal3f[] normals = [" + ", ".join(["(0, 0.6, 0.8)"] * 11)
        + '] (interpolation = "faceVarying")\n    uniform token[]')
    mesh = load_scene(write(tmp_path, stage_text(body))).objects[0]
    assert len(mesh.vertices) == 11 and np.allclose(mesh.normals, [0, 0.6, 0.8])


# -- materials and lights -------------------------------------------------------------------------
def test_preview_surface_maps_by_the_documented_rules(tmp_path):
    from gpuobjects.usd.looks import roughness_from_shininess, shininess_from_roughness

    body = """
def Material "Look"
{
    token outputs:surface.connect = </Look/S.outputs:surface>
    def Shader "S"
    {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor = (0.5, 0.25, 0.125)
        float inputs:roughness = 0.5
        float inputs:metallic = 0.25
        float inputs:opacity = 0.75
        float inputs:ior = 1.25
        color3f inputs:emissiveColor = (1, 0, 0)
        token outputs:surface
    }
}
""" + bound(prim_text("Sphere", 'rel material:binding = </Look>'))
    sc = load_scene(write(tmp_path, stage_text(body)))
    m = sc.objects[0].material
    assert m.color == (0.5, 0.25, 0.125) and m.reflect == 0.25 and m.refract == 0.25 and m.ior == 1.25
    assert m.shininess == pytest.approx(30.0)                       # 2 / 0.25^2 - 2
    assert m.specular == pytest.approx(0.75 * (0.25 / 2.25) ** 2 + 0.25 * np.mean([0.5, 0.25, 0.125]))
    assert any("emissiveColor" in w and "/Look/S" in w for w in sc.warnings)
    for n in (0.0, 8.0, 32.0, 500.0):
        assert shininess_from_roughness(roughness_from_shininess(n)) == pytest.approx(n, rel=1e-9, abs=1e-9)


def test_lights_map_to_the_scene_lights(tmp_path):
    lights = """
def DistantLight "Sun"
{
    float inputs:intensity = 2
    float inputs:exposure = 1
    color3f inputs:color = (1, 0.5, 0.25)
    float3 xformOp:rotateXYZ = (-90, 0, 0)
    uniform token[] xformOpOrder = ["xformOp:rotateXYZ"]
}
def SphereLight "Lamp"
{
    float inputs:intensity = 0.5
    double3 xformOp:translate = (1, 2, 3)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def DomeLight "Sky"
{
    float inputs:intensity = 0.2
}
def RectLight "Panel"
{
}
"""
    sc = load_scene(write(tmp_path, stage_text("", lights=lights)))
    sun, lamp, sky = sc.lights
    assert sun.type == "directional" and sun.intensity == 4.0 and sun.color == (1.0, 0.5, 0.25)
    assert sun.vector == pytest.approx((0.0, -1.0, 0.0), abs=1e-12)         # -z turned to point down
    assert lamp.type == "point" and lamp.vector == pytest.approx((1, 2, 3)) and lamp.intensity == 0.5
    assert sky.type == "ambient" and sky.intensity == pytest.approx(0.2)
    assert sc.warnings == ("skipped RectLight prims (not drawn): /Panel",)


def test_a_dome_texture_is_the_environment_in_usds_orientation(tmp_path):
    """USD's latlong dome has +Z at the image centre (OpenEXR's map), the environment -Z: the
    radiance from each direction is the image's at that direction in USD's mapping."""
    from gpuobjects.environment import sample_bilinear
    from gpuobjects.images import read_environment
    from gpuobjects.resources import scene_dir

    exr = scene_dir() / "env" / "studio.exr"
    lights = f'def DomeLight "Sky"\n{{\n    asset inputs:texture:file = @{exr}@\n    float inputs:intensity = 0.5\n}}\n'
    sc = load_scene(write(tmp_path, stage_text("", lights=lights)))
    rng = np.random.default_rng(3)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    pixels = read_environment(exr)
    u_usd = 0.5 + np.arctan2(d[:, 0], d[:, 2]) / (2 * np.pi)     # OpenEXR: longitude atan2(x, z), +Z centred
    u_usd = 1.0 - u_usd                                            # ... and growing to the left
    v = np.arccos(np.clip(d[:, 1], -1, 1)) / np.pi
    want = 0.5 * sample_bilinear(pixels, u_usd, v)
    np.testing.assert_allclose(sc.environment.radiance(d), want, rtol=1e-5, atol=1e-6)


# -- what is skipped, what is refused ----------------------------------------------------------
def test_unknown_prims_are_skipped_with_one_line_per_type(tmp_path):
    body = prim_text("Sphere", "double radius = 1")
    for name in ("A", "B", "C"):
        body += f'def BasisCurves "{name}"\n{{\n}}\n'
    body += 'def Volume "V"\n{\n}\n'
    path = write(tmp_path, stage_text(body))
    assert load_scene(path).warnings == ("skipped BasisCurves prims (not drawn): /A (and 2 more)",
                                         "skipped Volume prims (not drawn): /V")
    r = run("render", path, "-o", tmp_path / "out.png", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = [line for line in r.stderr.splitlines() if "warning" in line]
    assert len(lines) == 2 and "/A (and 2 more)" in lines[0] and str(path) in lines[0]


BAD = [
    ("syntax", 'def Sphere "P"\n{\n    double radius = hello\n}\n', "</P.radius>"),
    ("radius", prim_text("Sphere", "double radius = -1"), "/P: key 'radius'"),
    ("type", prim_text("Cylinder", 'string height = "tall"'), "/P: key 'height'"),
    ("axis", prim_text("Cone", 'uniform token axis = "W"'), "/P: key 'axis'"),
    ("singular", prim_text("Cube", "", scale='float3 xformOp:scale = (1, 0, 1)'), "/P: key 'xformOp'"),
    # overflowed the singularity test (numpy's warnings on stderr, then "singular"): the fuzzer's
    ("huge scale", prim_text("Sphere", "", scale='double3 xformOp:scale = (1e200, 1e200, 1e200)'),
     "/P: key 'xformOp': the world transform reaches"),
    ("faces", 'def Mesh "M"\n{\n    int[] faceVertexCounts = [3]\n    int[] faceVertexIndices = [0, 1, 7]\n'
              '    point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]\n}\n', "/M: key 'faceVertexIndices'"),
    ("points", 'def Points "S"\n{\n    string[] points = ["a", "b"]\n}\n', "/S: key 'points'"),
    ("huge", prim_text("Sphere", "double radius = 1e35"), "/P: key 'radius'"),
    ("widths", 'def Points "S"\n{\n    point3f[] points = [(0, 0, 0), (1, 0, 0)]\n    float[] widths = [1, 2, 3]\n}\n',
     "/S: key 'widths'"),
    ("texture", 'def DomeLight "D"\n{\n    asset inputs:texture:file = @missing.exr@\n}\n',
     "/D: key 'inputs:texture:file'"),
    ("roughness", 'def Material "L"\n{\n    token outputs:surface.connect = </L/S.outputs:surface>\n'
                  '    def Shader "S"\n    {\n        uniform token info:id = "UsdPreviewSurface"\n'
                  '        float inputs:roughness = 3\n        token outputs:surface\n    }\n}\n'
                  + bound(prim_text("Sphere", "rel material:binding = </L>")), "/L/S: key 'inputs:roughness'"),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_stages_are_refused_with_exit_2_naming_the_prim_and_attribute(tmp_path, case):
    _, body, where = case
    path = write(tmp_path, stage_text(body))
    out = tmp_path / "out.png"
    r = run("render", path, "-o", out, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("gpuobjects: error: ") and str(path) in r.stderr and where in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not out.exists()


def test_unreadable_files_and_options_are_refused(tmp_path):
    r = run("render", tmp_path / "none.usda", "-o", tmp_path / "o.png", cwd=tmp_path)
    assert r.returncode == 2 and "scene file not found" in r.stderr
    (tmp_path / "junk.usdc").write_bytes(b"\x00not a crate file")
    r = run("render", tmp_path / "junk.usdc", "-o", tmp_path / "o.png", cwd=tmp_path)
    assert r.returncode == 2 and "junk.usdc: not a readable USD stage" in r.stderr
    (tmp_path / "latin1.usda").write_bytes(b'#usda 1.0\ndef Sphere "Ball\xe9\xd2" {\n}\n')   # USD quotes the bytes
    r = run("render", tmp_path / "latin1.usda", "-o", tmp_path / "o.png", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert "latin1.usda: not a readable USD stage: bytes that are not UTF-8 text" in r.stderr, r.stderr
    path = write(tmp_path, stage_text(""))
    r = run("render", path, "-o", tmp_path / "o.png", "--camera", "/Nope", cwd=tmp_path)
    assert r.returncode == 2 and "no camera at /Nope (cameras on the stage: /Cam)" in r.stderr
    r = run("render", "x.toml", "-o", tmp_path / "o.png", "--time", "2", cwd=tmp_path)
    assert r.returncode == 2 and "--time" in r.stderr


# -- export -------------------------------------------------------------------------------------------
KINDS_TOML = """
[camera]
eye = [1.5, 3.0, 9.0]
target = [0.0, 0.3, 0.0]
fov_y = 40
resolution = [160, 96]

[environment]
file = "{env}"
intensity = 0.8

[[material]]
name = "red"
color = [0.9, 0.2, 0.1]
shininess = 40
specular = 0.4
[[material]]
name = "mirror"
color = [0.7, 0.7, 0.75]
reflect = 0.5
shininess = 100
[[material]]
name = "glass"
color = [0.9, 0.9, 1.0]
refract = 0.7
ior = 1.4

[[light]]
type = "ambient"
intensity = 0.1
[[light]]
type = "directional"
direction = [-0.3, -1.0, -0.4]
[[light]]
type = "point"
position = [2, 4, 3]
intensity = 0.4
color = [1.0, 0.9, 0.8]

[[object]]
type = "sphere"
center = [-4, 0.5, 0]
radius = 0.6
material = "red"
[[object]]
type = "box"
center = [-2.6, 0.5, 0]
half_extents = [0.4, 0.5, 0.3]
rotation = [0, 1, 0, 30]
[[object]]
type = "parallelepiped"
corner = [-1.8, 0, -0.4]
edge1 = [0.8, 0, 0]
edge2 = [0.3, 0.9, 0]
edge3 = [0, 0.2, 0.7]
material = "mirror"
[[object]]
type = "cylinder"
start = [0, 0, 0]
end = [0.2, 1.2, 0.1]
radius = 0.4
[[object]]
type = "cone"
start = [1.2, 0, 0]
end = [1.2, 1.2, 0.2]
start_radius = 0.5
end_radius = 0.0
material = "red"
[[object]]
type = "cone"
start = [2.4, 1.2, 0]
end = [2.4, 0, 0]
start_radius = 0.0
end_radius = 0.45
[[object]]
type = "cone"
start = [3.6, 0, 0]
end = [3.6, 1.0, 0]
start_radius = 0.5
end_radius = 0.25
material = "glass"
[[object]]
type = "capsule"
start = [-3, 0.4, -2]
end = [-1.5, 1.0, -2.2]
radius = 0.35
[[object]]
type = "quadric"
matrix = [[1, 0, 0, 0], [0, 4, 0, 0], [0, 0, 2, 0], [0, 0, 0, -0.5]]
origin = [0.5, 1.5, -2]
material = "mirror"
[[object]]
type = "parallelogram"
corner = [2, 0.2, -2.5]
edge1 = [1.2, 0, 0.3]
edge2 = [0.2, 1.0, 0]
[[object]]
type = "spheres"
centers = [[-1, 2.2, -1], [-0.5, 2.4, -1.2], [0, 2.6, -1.1]]
radius = [0.2, 0.25, 0.3]
material = "red"
[[object]]
type = "mesh"
file = "{box}"
transform = [[0.4, -0.2, 0, 3], [0.2, 0.4, 0, 2], [0, 0, 0.5, -1], [0, 0, 0, 1]]
"""


@pytest.mark.gl
def test_export_round_trips_every_kind_usd_has(renderer, tmp_path):
    """TOML -> USD -> render equals the TOML render: the same object at every pixel off the
    band, depth within 1e-5, and the colour (materials, lights, the environment) alike."""
    from gpuobjects.resources import scene_dir

    toml = tmp_path / "kinds.toml"
    toml.write_text(KINDS_TOML.format(env=scene_dir() / "env" / "studio.exr", box=scene_dir() / "meshes" / "box.obj"))
    out = tmp_path / "kinds.usda"
    r = run("export", toml, "-o", out, cwd=tmp_path)
    assert r.returncode == 0 and r.stderr.strip().splitlines()[-1].startswith(f"wrote {out}"), r.stderr
    a, b = load_scene(toml), load_scene(out)
    assert [o.TYPE for o in a.objects] == [o.TYPE for o in b.objects] and b.warnings == ()
    assert len(a.lights) == len(b.lights)
    for x, y in zip(a.lights, b.lights):
        assert x.type == y.type and np.allclose(x.vector, y.vector) and np.allclose(x.color, y.color)
        assert x.intensity == pytest.approx(y.intensity, rel=1e-7)
    assert b.camera.resolution == a.camera.resolution and b.background == a.background
    _frames_equal(renderer, a, b, depth_rtol=1e-5, color_tol=1e-4)


def test_export_writes_kinds_usd_lacks_as_their_cheapest_mesh_level(tmp_path):
    from pxr import Usd

    toml = tmp_path / "t.toml"
    toml.write_text("""
[camera]
eye = [0, 0, 6]
target = [0, 0, 0]
resolution = [64, 64]
[[object]]
type = "tetrahedron"
vertices = [[0, 1, 0], [-1, -1, 0.5], [1, -1, 0.5], [0, -0.5, -1]]
[[object]]
type = "circle"
center = [0, 0, 0]
normal = [0, 0, 1]
radius = 1
""")
    out = tmp_path / "t.usda"
    r = run("export", toml, "-o", out, "--target-error", "0.5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    stage = Usd.Stage.Open(str(out))
    prims = {p.GetName(): p for p in stage.Traverse() if p.GetTypeName() == "Mesh"}
    tet, disk = prims["tetrahedron_0"], prims["circle_1"]
    assert len(tet.GetAttribute("faceVertexCounts").Get()) == 4         # exact at its first level
    n = len(disk.GetAttribute("faceVertexCounts").Get())
    # the coarsest n-gon whose sagitta r (1 - cos(pi / n)) is within 0.5 px of 64 px over 2 tan(22.5) 6
    pixel = 2 * 6 * np.tan(np.radians(22.5)) / 64
    assert 1 - np.cos(np.pi / n) <= 0.5 * pixel and 1 - np.cos(np.pi / (n / 4)) > 0.5 * pixel
    r = run("export", toml, "-o", tmp_path / "nope" / "t.usda", cwd=tmp_path)
    assert r.returncode == 2 and "parent folder does not exist" in r.stderr


def test_stage_example_reads_without_warnings_and_compare_runs_on_it(tmp_path):
    from gpuobjects.resources import scene_dir

    sc = load_scene(scene_dir() / "stage.usda")
    kinds = [o.TYPE for o in sc.objects]
    assert sc.warnings == () and {"sphere", "box", "cylinder", "cone", "capsule", "csg", "parallelogram", "quadric",
                                  "spheres", "mesh"} <= set(kinds)
    assert sc.environment is not None and [light.type for light in sc.lights] == ["directional", "point", "ambient"]


@pytest.mark.gl
def test_compare_takes_a_stage(tmp_path):
    """The sweep reads a stage like a TOML scene: one prim, one zoom, the coarse levels."""
    path = write(tmp_path, stage_text(prim_text("Capsule", "double radius = 0.5\n    double height = 0.8")))
    r = run("compare", path, "-o", tmp_path / "out", "--width", "48", "--zooms", "1", "--frames", "1",
            "--max-triangles", "600", "--no-decimation", "--no-pyrender", "--target-error", "0.5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rows = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert len(rows) > 3 and all(",capsule," in row for row in rows[1:])


@pytest.mark.gl
@pytest.mark.slow
def test_compare_runs_on_the_example_stage(tmp_path):
    """``gpuobjects compare scenes/stage.usda``: every GPU Object of the hand-written stage swept
    (about two minutes on two cores with these settings)."""
    from gpuobjects.resources import scene_dir

    r = run("compare", scene_dir() / "stage.usda", "-o", tmp_path / "out", "--width", "64", "--zooms", "1",
            "--frames", "1", "--max-triangles", "3000", "--no-decimation", "--no-pyrender", "--target-error", "0.5",
            cwd=tmp_path, timeout=900)
    assert r.returncode == 0, r.stderr
    objects = {row.split(",")[0] for row in (tmp_path / "out" / "results.csv").read_text().splitlines()[1:]}
    assert len(objects) == 10


def test_native_instances_are_drawn_and_broken_references_refused(tmp_path):
    """Prims inside instanceable references are read through instance proxies, each with its
    instance's transform; a reference that does not resolve is a broken stage (exit 2, the
    prim), not USD's own warning."""
    body = """
def Xform "Proto"
{
    def Sphere "Ball"
    {
        double radius = 0.5
        double3 xformOp:translate = (0, 1, 0)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
}
def Xform "A" (
    instanceable = true
    prepend references = </Proto>
)
{
    double3 xformOp:translate = (2, 0, 0)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"""
    sc = load_scene(write(tmp_path, stage_text(body)))
    centers = sorted(tuple(o.center) for o in sc.objects)
    assert centers == [(0.0, 1.0, 0.0), (2.0, 1.0, 0.0)]
    broken = write(tmp_path, stage_text('def Xform "R" (\n    prepend references = @./missing.usda@\n)\n{\n}\n'), "b.usda")
    r = run("render", broken, "-o", tmp_path / "o.png", cwd=tmp_path)
    assert r.returncode == 2 and "/R: the stage does not compose: Could not open asset" in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_packages_and_crates_read_as_the_text_stage(tmp_path):
    """The example stage packed as .usdz (its texture inside the package) and written as a
    binary .usdc crate reads as the .usda does."""
    from pxr import Sdf, Usd, UsdUtils

    from gpuobjects.resources import scene_dir

    text = scene_dir() / "stage.usda"
    usdz = tmp_path / "stage.usdz"
    assert UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(str(text)), str(usdz))
    usdc = tmp_path / "stage.usdc"
    stage = Usd.Stage.Open(str(text))
    stage.GetRootLayer().Export(str(usdc))
    (tmp_path / "env").symlink_to(scene_dir() / "env")
    a = load_scene(text)
    for other in (load_scene(usdz), load_scene(usdc)):
        assert [(o.TYPE, o.name) for o in other.objects] == [(o.TYPE, o.name) for o in a.objects]
        for x, y in zip(a.objects, other.objects):
            np.testing.assert_array_equal(x.bounds()[0], y.bounds()[0])
        np.testing.assert_array_equal(other.environment.pixels, a.environment.pixels)
        assert np.array_equal(other.camera.eye, a.camera.eye) and other.camera.fov_y == a.camera.fov_y


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_export_keeps_the_camera(tmp_path, projection):
    from gpuobjects.usd.write import export_scene

    lens = "fov_y = 33" if projection == "perspective" else "height = 4.5"
    sc = parse_scene(f"""
[camera]
projection = "{projection}"
eye = [3.0, 2.0, 7.0]
target = [0.5, 0.25, -0.5]
up = [0.1, 1.0, 0.0]
{lens}
near = 0.25
far = 60
resolution = [200, 120]
[[object]]
type = "sphere"
center = [0, 0, 0]
radius = 1
""")
    export_scene(sc, tmp_path / "c.usda")
    a, b = sc.camera, load_scene(tmp_path / "c.usda").camera
    assert b.projection == a.projection and b.resolution == a.resolution
    assert np.allclose(b.eye, a.eye) and np.allclose(b.forward, a.forward, atol=1e-12)
    assert np.allclose(b.view_from_world(), a.view_from_world(), atol=1e-12)
    assert np.allclose(b.target, a.target) and b.near == pytest.approx(a.near) and b.far == pytest.approx(a.far)
    if projection == "orthographic":
        assert b.view_height == pytest.approx(a.view_height, rel=1e-7)
    else:
        assert b.fov_y == pytest.approx(a.fov_y, rel=1e-7)


@pytest.mark.parametrize("lens, key", [("fov_y = 1e-40", "fov_y"), ("near = 1e-300", "near"),
                                       ('projection = "orthographic"\nheight = 1e-39', "height")])
def test_export_refuses_a_camera_usds_float32_cannot_hold(tmp_path, lens, key):
    """Written as is, each would round to 0 in the stage's float32 attributes, a stage its own
    reader refuses (found by the fuzzer): exit 2 naming the scene's camera key, nothing written."""
    (tmp_path / "s.toml").write_text(f"[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n{lens}\n"
                                     "[[object]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n")
    r = run("export", "s.toml", "-o", tmp_path / "s.usda", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert f"s.toml: camera: key '{key}'" in r.stderr and "float32" in r.stderr, r.stderr
    assert not (tmp_path / "s.usda").exists() and not list(tmp_path.glob(".s*"))


def test_export_refuses_a_transform_a_stage_cannot_hold(tmp_path):
    """A quadric whose x coefficient is 1e-300 renders (an ellipsoid 1e150 long, centred at 2.4e300,
    out of view), but its axes overflow: export wrote inf and nan into the stage and said it wrote
    it, a stage its own reader refuses (found by the fuzzer). Exit 2 naming the object and its
    key, nothing written; the same quadric at 1e-3 exports and reads back."""
    for coefficient, written in (("1e-300", False), ("1e-3", True)):
        (tmp_path / "s.toml").write_text(
            "[camera]\neye = [0, 0.6, 6]\ntarget = [0, 0.1, 0]\n[[object]]\ntype = \"quadric\"\nname = \"e\"\n"
            f"matrix = [[{coefficient}, 0, 0, -2.44898], [0, 0.826446, 0, 0], [0, 0, 2.040816, 0], "
            "[-2.44898, 0, 0, 1.938776]]\n")
        assert run("render", "s.toml", "-o", tmp_path / "s.png", "--width", "32", "--height", "20",
                   cwd=tmp_path).returncode == 0
        r = run("export", "s.toml", "-o", tmp_path / "s.usda", cwd=tmp_path)
        if written:
            assert r.returncode == 0, r.stderr
            assert run("render", "s.usda", "-o", tmp_path / "b.png", "--width", "32", "--height", "20",
                       cwd=tmp_path).returncode == 0
        else:
            assert r.returncode == 2, r.stderr
            assert "s.toml: object[0] (quadric): key 'matrix':" in r.stderr and "not finite" in r.stderr, r.stderr
            assert not (tmp_path / "s.usda").exists() and not list(tmp_path.glob(".s*"))


def test_material_subsets_and_holes_split_a_mesh(tmp_path):
    """A materialBind GeomSubset draws its faces with its own material, the others keep the
    mesh's; holeIndices leave faces out."""
    looks = "".join(f"""
def Material "{n}"
{{
    token outputs:surface.connect = </{n}/S.outputs:surface>
    def Shader "S"
    {{
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor = {c}
        token outputs:surface
    }}
}}
""" for n, c in (("Red", "(1, 0, 0)"), ("Blue", "(0, 0, 1)")))
    mesh = MESH.format(scheme="none", orientation="rightHanded", double=1, indices=CCW, turn=0).replace(
        '    uniform token[]', '    int[] holeIndices = [1]\n    rel material:binding = </Blue>\n    uniform token[]').replace(
        '"M"\n{', '"M" (\n    prepend apiSchemas = ["MaterialBindingAPI"]\n)\n{')
    subset = '''    def GeomSubset "Front" (
        prepend apiSchemas = ["MaterialBindingAPI"]
    )
    {
        uniform token elementType = "face"
        uniform token familyName = "materialBind"
        int[] indices = [0]
        rel material:binding = </Red>
    }
}
'''
    mesh = mesh[:mesh.rindex("}")] + subset
    sc = load_scene(write(tmp_path, stage_text(looks + mesh)))
    front, rest = sc.objects
    assert front.name == "/M:Front" and front.material.color == (1.0, 0.0, 0.0) and len(front.faces) == 2
    assert rest.name == "/M" and rest.material.color == (0.0, 0.0, 1.0) and len(rest.faces) == 2   # face 1 a hole


def test_an_unauthored_light_intensity_takes_usds_fallback_and_says_so(tmp_path):
    sc = load_scene(write(tmp_path, stage_text("", lights='def DistantLight "Sun"\n{\n}\n')))
    assert sc.lights[0].intensity == 50000.0
    assert sc.warnings == ("DistantLight inputs:intensity is not authored: USD's fallback 50000 is used as the "
                           "light's intensity: /Sun",)


SETS_TOML = """
[camera]
eye = [0.6, 1.2, 7.0]
target = [0.0, 0.0, 0.0]
fov_y = 40
resolution = [160, 120]
[[light]]
type = "directional"
direction = [-0.4, -0.7, -0.6]
[[object]]
type = "spheres"
centers = [[-2.2, 0.9, 0], [-1.6, 1.2, 0.3], [-1.9, 0.4, -0.2]]
radius = [0.35, 0.25, 0.3]
colors = [[0.9, 0.1, 0.1], [0.1, 0.8, 0.2], [0.2, 0.3, 0.9]]
[[object]]
type = "ellipsoids"
centers = [[0.2, 1.0, 0], [1.4, 0.9, 0.2]]
axes = [[0.6, 0.3, 0.2], [0.25, 0.5, 0.35]]
rotations = [[0.2, 0.1, 0.3, 0.93], [-0.4, 0.2, 0.1, 0.88]]
colors = [[0.8, 0.7, 0.1], [0.1, 0.6, 0.7]]
[[object]]
type = "cylinders"
starts = [[-2.0, -1.0, 0], [-0.6, -1.4, 0.2]]
ends = [[-0.8, -0.4, 0.3], [0.4, -0.5, -0.4]]
radius = [0.22, 0.15]
colors = [[[0.9, 0.2, 0.2], [0.2, 0.2, 0.9]], [[0.9, 0.9, 0.2], [0.2, 0.9, 0.9]]]
[[object]]
type = "cylinders"
starts = [[1.0, -1.2, 0.3], [1.1, -0.2, -0.2]]
ends = [[2.2, -0.6, -0.2], [2.0, -1.6, 0.4]]
radius = 0.2
capped = false
"""


@pytest.mark.gl
def test_export_round_trips_the_instanced_sets(renderer, tmp_path):
    """Sphere, ellipsoid and cylinder sets, with per-member colours and bonds coloured by
    halves, written as Points and point instancers and read back: the same sets (a bond
    by halves as two half cylinders), the same frame off the band, depth within 1e-5."""
    toml = tmp_path / "sets.toml"
    toml.write_text(SETS_TOML)
    out = tmp_path / "sets.usda"
    r = run("export", toml, "-o", out, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    a, b = load_scene(toml), load_scene(out)
    assert [o.TYPE for o in b.objects] == ["spheres", "ellipsoids", "cylinders", "cylinders"] and b.warnings == ()
    assert [len(o) for o in b.objects] == [3, 2, 4, 2]
    assert b.objects[2].capped and not b.objects[3].capped
    # the same semi-axes (their order is the decomposition's, largest first)
    np.testing.assert_allclose(np.sort(b.objects[1].axes), np.sort(a.objects[1].axes), rtol=1e-6)
    # the first bond's halves: start to middle in its start colour, middle to end in its end colour
    mid = 0.5 * (a.objects[2].starts[0] + a.objects[2].ends[0])
    np.testing.assert_allclose(b.objects[2].starts[[0, 2]], [a.objects[2].starts[0], mid], atol=1e-6)
    np.testing.assert_allclose(b.objects[2].ends[[0, 2]], [mid, a.objects[2].ends[0]], atol=1e-6)
    np.testing.assert_allclose(b.objects[2].colors[[0, 2]], a.objects[2].colors[0], atol=1e-7)
    _frames_equal(renderer, a, b, depth_rtol=1e-5, color_tol=1e-4)


@pytest.mark.gl
def test_export_writes_a_molecule_as_its_atoms_and_bonds(renderer, tmp_path):
    """A molecule has no USD prim: it is written as Points (atoms, coloured by element) and a
    point instancer of cylinders (bonds by halves) under one Xform, and draws the same."""
    from gpuobjects.resources import scene_dir

    sc = load_scene(scene_dir() / "molecule_ball_and_stick.toml")
    sc = sc.with_camera(sc.camera.with_resolution(128, 128))
    out = tmp_path / "m.usda"
    from gpuobjects.usd.write import export_scene

    export_scene(sc, out)
    b = load_scene(out)
    (mol,) = sc.objects
    assert [o.TYPE for o in b.objects] == ["spheres", "cylinders"] and b.warnings == ()
    assert len(b.objects[0]) == len(mol.atoms) and len(b.objects[1]) == 2 * len(mol.sticks)
    fa, fb = renderer.render(sc), renderer.render(b)
    differ = (fa.object_id > 0) != (fb.object_id > 0)
    # the band is cast only where there is a difference for it to excuse: it takes nine casts of the
    # twin through 6,691 members (about 80 s), and the two frames usually agree at every pixel
    if differ.any():
        assert not (differ & ~unstable_pixels(sc, eps_px=1e-3)).any()
    m = interior(fa.object_id > 0, 1) & (fb.object_id > 0)
    assert m.sum() > 500
    assert (np.abs(fa.depth[m] - fb.depth[m]) / fa.depth[m]).max() <= 1e-5
    assert np.abs(fa.color[m] - fb.color[m]).max() <= 1e-3


def test_an_instancer_of_unevenly_scaled_spheres_and_of_cylinders(tmp_path):
    """Instances that scale a unit sphere unevenly are ellipsoids with those semi-axes (turned
    by the instance's quaternion); instances of a cylinder prototype are cylinders from
    -height/2 to +height/2 along its axis, the radius scaled across it."""
    body = """
def PointInstancer "Set"
{
    rel prototypes = [</Set/Protos/Ball>, </Set/Protos/Rod>]
    int[] protoIndices = [0, 1]
    point3f[] positions = [(1, 2, 3), (-1, 0, 0)]
    quatf[] orientationsf = [(0.70710678, 0, 0, 0.70710678), (1, 0, 0, 0)]
    float3[] scales = [(2, 1, 0.5), (0.5, 3, 0.5)]
    def Scope "Protos"
    {
        def Sphere "Ball"
        {
            double radius = 0.5
        }
        def Cylinder "Rod"
        {
            double radius = 0.2
            double height = 2
            uniform token axis = "Y"
        }
    }
}
"""
    sc = load_scene(write(tmp_path, stage_text(body)))
    ell, rods = sc.objects
    assert ell.TYPE == "ellipsoids" and rods.TYPE == "cylinders" and sc.warnings == ()
    # a quarter turn about z: the x semi-axis (2 x 0.5) lies along y, the y one (1 x 0.5) along x
    frame = ell.frames[0]
    np.testing.assert_allclose(sorted(np.linalg.norm(frame, axis=0)), [0.25, 0.5, 1.0], rtol=1e-6)
    big = frame[:, np.argmax(np.linalg.norm(frame, axis=0))]
    np.testing.assert_allclose(np.abs(big), [0, 1.0, 0], atol=1e-6)
    np.testing.assert_allclose(ell.centers[0], [1, 2, 3], atol=1e-6)
    # the rod: along y, half height 2/2 x 3, radius 0.2 x 0.5
    np.testing.assert_allclose(rods.starts[0], [-1, -3, 0], atol=1e-6)
    np.testing.assert_allclose(rods.ends[0], [-1, 3, 0], atol=1e-6)
    np.testing.assert_allclose(rods.radii, [0.1], rtol=1e-6)

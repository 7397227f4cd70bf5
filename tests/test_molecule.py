"""Molecules (gpuobjects/primitives/molecule.py): bonds by the distance rule and by CONECT
records, styles, colours by element, chain and B-factor, drawn against the twin, bad files and
keys (exit 2 naming file, object and key)."""

from __future__ import annotations

import numpy as np
import pytest

from support.frames import EdgeBand, interior
from support.scenes import CAMERA, Camera, error_of, plane_mesh, scene
from gpuobjects import colors as set_colors
from gpuobjects import load_scene, render_reference
from gpuobjects.compare.stress_checks import surface_ids
from gpuobjects.loaders import VDW_RADII, read_pdb_atoms
from gpuobjects.primitives import Molecule
from gpuobjects.primitives.molecule import bonds_by_distance
from gpuobjects.resources import scene_dir

ETHANOL = {  # heavy atoms and hydrogens (A), with the bonds chemistry gives
    "positions": [[-1.17, 0.0, 0.0], [0.35, 0.0, 0.0], [0.85, 1.33, 0.0], [-1.54, -1.03, 0.0], [-1.54, 0.51, 0.89],
                  [-1.54, 0.51, -0.89], [0.72, -0.51, 0.89], [0.72, -0.51, -0.89], [1.82, 1.30, 0.0]],
    "elements": ("C", "C", "O", "H", "H", "H", "H", "H", "H"),
    "bonds": [(0, 1), (0, 3), (0, 4), (0, 5), (1, 2), (1, 6), (1, 7), (2, 8)],
}


def pdb_line(serial, name, residue, chain, number, xyz, element, bfactor=0.0, record="ATOM  "):
    return (f"{record}{serial:5d} {name:<4s} {residue:>3s} {chain}{number:4d}    "
            f"{xyz[0]:8.3f}{xyz[1]:8.3f}{xyz[2]:8.3f}{1.0:6.2f}{bfactor:6.2f}          {element:>2s}\n")


def ethanol_pdb(tmp_path, conect="", water=False):
    lines = [pdb_line(i + 1, e + str(i), "EOH", "A", 1, p, e, bfactor=10.0 * i)
             for i, (p, e) in enumerate(zip(ETHANOL["positions"], ETHANOL["elements"]))]
    if water:
        lines += [pdb_line(10, "OW", "HOH", "B", 2, (5.0, 5.0, 5.0), "O"),
                  pdb_line(11, "HW1", "HOH", "B", 2, (5.96, 5.0, 5.0), "H"),
                  pdb_line(12, "HW2", "HOH", "B", 2, (4.76, 5.93, 5.0), "H")]
    path = tmp_path / "ethanol.pdb"
    path.write_text("".join(lines) + conect + "END\n")
    return path


def test_the_distance_rule_finds_ethanols_bonds():
    bonds = bonds_by_distance(np.array(ETHANOL["positions"]), ETHANOL["elements"])
    assert [tuple(b) for b in bonds] == ETHANOL["bonds"]


def test_conect_records_are_honoured_and_water_dropped(tmp_path):
    # atoms 1 and 9 (C and the hydroxyl H) are 3 A apart: bonded only by the CONECT record;
    # a record naming an atom the file lacks is skipped
    path = ethanol_pdb(tmp_path, "CONECT    1    9\nCONECT    2   99\n", water=True)
    atoms = read_pdb_atoms(path)
    assert atoms["conect"].tolist() == [[0, 8]]
    scene_file = tmp_path / "m.toml"
    scene_file.write_text(CAMERA + '[[object]]\ntype = "molecule"\nfile = "ethanol.pdb"\n')
    mol = load_scene(scene_file).objects[0]
    assert len(mol.positions) == 12 and len(mol.bonds) == 8 + 1 + 2     # ethanol, the record, the water's two
    assert (0, 8) in {tuple(b) for b in mol.bonds}
    scene_file.write_text(CAMERA + '[[object]]\ntype = "molecule"\nfile = "ethanol.pdb"\nwater = false\n')
    mol = load_scene(scene_file).objects[0]
    assert len(mol.positions) == 9 and {tuple(b) for b in mol.bonds} == set(ETHANOL["bonds"]) | {(0, 8)}


def test_styles_radii_and_colours(tmp_path):
    ethanol_pdb(tmp_path)
    scene_file = tmp_path / "m.toml"
    got = {}
    for style in ("spacefill", "ball_and_stick", "licorice"):
        scene_file.write_text(CAMERA + f'[[object]]\ntype = "molecule"\nfile = "ethanol.pdb"\nstyle = "{style}"\n')
        got[style] = load_scene(scene_file).objects[0]
    vdw = np.array([VDW_RADII[e] for e in ETHANOL["elements"]])
    np.testing.assert_allclose(got["spacefill"].atoms.radii, vdw)
    assert got["spacefill"].sticks is None
    np.testing.assert_allclose(got["ball_and_stick"].atoms.radii, 0.25 * vdw)
    assert np.all(got["ball_and_stick"].sticks.radii == 0.15) and np.all(got["licorice"].atoms.radii == 0.15)
    mol = got["ball_and_stick"]
    np.testing.assert_allclose(mol.colors[0], set_colors.srgb_decode(np.array([144, 144, 144]) / 255.0))  # Jmol C
    np.testing.assert_allclose(mol.colors[2], set_colors.srgb_decode(np.array([255, 13, 13]) / 255.0))    # Jmol O
    # each bond's halves: its two atoms' colours
    i, j = mol.bonds[:, 0], mol.bonds[:, 1]
    np.testing.assert_array_equal(mol.sticks.colors[:, 0], mol.colors[i])
    np.testing.assert_array_equal(mol.sticks.colors[:, 1], mol.colors[j])
    scene_file.write_text(CAMERA + '[[object]]\ntype = "molecule"\nfile = "ethanol.pdb"\ncolor_by = "bfactor"\n')
    b = load_scene(scene_file).objects[0].colors
    np.testing.assert_allclose(b, set_colors.colormap(10.0 * np.arange(9), "viridis"))


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_ball_and_stick_matches_the_twin(renderer, projection):
    mol = Molecule(np.array(ETHANOL["positions"]), ETHANOL["elements"], ETHANOL["bonds"], "ball_and_stick")
    cam = Camera(eye=[0.5, 1.0, 6.0], target=[0.0, 0.2, 0.0], projection=projection, view_height=4.2, fov_y=40,
                 near=0.1, far=50, resolution=(96, 72))
    sc = scene(cam, mol, plane_mesh(3.0, 0.1))
    frame = renderer.render(sc)
    ref = render_reference(sc)
    band = EdgeBand(sc, raster_eps_px=1.0 / 256)
    assert band.off(frame.object_id != ref.object_id).sum() == 0
    keep = interior(surface_ids(sc, ref), 1) & (ref.object_id == 1)
    assert keep.sum() > 300
    rel = np.abs(frame.depth[keep] - ref.depth[keep]) / ref.depth[keep]
    assert rel.max() <= 1e-5
    # colour off the bonds' middles (where the halves meet) and off the edges
    colour_err = np.abs(frame.color[..., :3] - ref.color[..., :3]).max(axis=-1)
    assert np.median(colour_err[keep]) <= 1.0 / 255 and (colour_err[keep] > 2.0 / 255).mean() < 0.02


def test_the_shipped_ball_and_stick_scene():
    sc = load_scene(scene_dir() / "molecule_ball_and_stick.toml")
    (mol,) = sc.objects
    assert mol.TYPE == "molecule" and mol.style == "ball_and_stick"
    atoms = read_pdb_atoms(scene_dir() / "data/adk_oplsaa.pdb.gz")
    water = atoms["residues"] == "SOL"
    # 11,084 TIP4P waters of three atoms each (their massless sites are no atoms); 3,341 + 4 ions
    assert water.sum() == 33252 and len(mol.positions) == len(water) - water.sum() == 3345
    length = np.linalg.norm(mol.positions[mol.bonds[:, 0]] - mol.positions[mol.bonds[:, 1]], axis=1)
    assert 3300 < len(mol.bonds) < 3500 and length.max() < 2.2 and length.min() > 0.9


def _molecule(extra):
    return CAMERA + f'[[object]]\ntype = "molecule"\n{extra}\n'


@pytest.mark.parametrize("extra, key, words", [
    ('file = "ethanol.pdb"\nstyle = "sticks"', "style", "must be one of"),
    ('file = "ethanol.pdb"\ncolor_by = "mood"', "color_by", "must be one of"),
    ('file = "ethanol.pdb"\nbond_radius = 0.0', "bond_radius", "> 0"),
    ('file = "m.toml"', "file", ".pdb or .pdb.gz"),
    ('file = "ethanol.pdb"\ncolour = "red"', "colour", "unknown key"),
])
def test_bad_keys_name_file_object_and_key(tmp_path, extra, key, words):
    ethanol_pdb(tmp_path)
    (tmp_path / "m.toml").write_text("")
    err = error_of(_molecule(extra), tmp_path)
    assert err.exit_status == 2 and err.file.endswith("bad.toml") and err.where == "object[0] (molecule)"
    assert err.key == key and words in err.message, err


def test_a_damaged_pdb_is_named(tmp_path):
    (tmp_path / "bad.pdb").write_text("ATOM      1  C   EOH A   1      xx.xxx   0.000   0.000  1.00  0.00           C\n")
    err = error_of(_molecule('file = "bad.pdb"'), tmp_path)
    assert err.exit_status == 2 and err.key == "file" and "bad.pdb" in err.message + str(err.file)
    assert "line 1" in err.message and err.where == "object[0] (molecule)"


def test_the_vtk_peer_gets_our_atoms_radii_and_bonds():
    """compare/peers.py --molecules hands VTK the very atoms, radii, elements and bonds we draw,
    and its table counts each row against our best of its case."""
    from gpuobjects.compare import peers

    name, sc, arrays = next(peers.molecule_cases())
    (mol,) = sc.objects
    np.testing.assert_array_equal(arrays["points"], mol.positions)
    np.testing.assert_array_equal(arrays["radii"], mol.atoms.radii)
    np.testing.assert_array_equal(arrays["bonds"], mol.bonds)
    assert list(arrays["elements"]) == list(mol.elements) and float(arrays["bond_radius"]) == 0.15
    rows = [{"case": name, "members": 9, "peer": "gpuobjects (atoms: splat)", "median_ms": 10.0, "renderer": "gl",
             "times_ours": 1.0},
            {"case": name, "members": 9, "peer": "VTK", "median_ms": 25.0, "times_ours": 2.5},
            {"case": name, "members": 9, "peer": "VTK", "error": "No module named 'vtk'"}]
    text = peers.molecules_markdown(rows, 5, "python -m gpuobjects.compare.peers --molecules")
    assert "| 25.0 | 2.5 |" in text and "No module named 'vtk'" in text and "GL_RENDERER: gl" in text

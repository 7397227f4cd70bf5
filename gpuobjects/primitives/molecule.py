"""Molecules (``type = "molecule"``): a structure file's atoms as a sphere set and its bonds
as a cylinder set, drawn as one object (``DRAWN_BY = "parts"``: each part by its own pass,
:class:`~gpuobjects.gl.passes.PartsPass`, under the molecule's object id).

Styles: ``spacefill``, van der Waals spheres (:data:`gpuobjects.loaders.VDW_RADII`);
``ball_and_stick``, spheres at 0.25 of the van der Waals radius and bonds of
``bond_radius`` (0.15 A); ``licorice``, bonds and spheres of the bond radius.
Bonds: the file's CONECT records and, between atoms closer than the sum of their
covalent radii + 0.45 A (:data:`COVALENT_RADII`, pairs found by a k-d tree), the
distance rule (:func:`bonds_by_distance`). Each bond is coloured by its two atoms,
one half each. Atoms are coloured by ``color_by``: ``element`` (Jmol's CPK colours,
the default), ``chain``, ``residue`` or ``bfactor`` (:func:`gpuobjects.loaders.atom_colors`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from .. import colors as set_colors
from .. import loaders
from ..errors import InputError
from ..fields import Fields
from ..lighting import Material
from .base import GpuObject, MeshLevels, Placement, perturb
from .cylinders import CylinderSet
from .spheres import SphereSet

COVALENT_RADII = {"H": 0.31, "C": 0.76, "N": 0.71, "O": 0.66, "F": 0.57, "P": 1.07, "S": 1.05, "CL": 1.02,
                  "BR": 1.20, "I": 1.39, "SE": 1.20, "B": 0.84, "SI": 1.11, "NA": 1.66, "K": 2.03, "MG": 1.41,
                  "CA": 1.76, "ZN": 1.22, "FE": 1.32, "CU": 1.32, "LI": 1.28, "MN": 1.39, "CO": 1.26, "NI": 1.24}
"""Covalent radii in Angstrom (Cordero et al. 2008, carbon sp3); others take 0.76."""
BOND_TOLERANCE = 0.45
"""Two atoms are bonded by distance when closer than the sum of their covalent radii + this (A)."""
MIN_BOND = 0.4
"""Atoms closer than this (A) are not bonded by distance (alternate locations of one atom)."""
NO_DISTANCE_BONDS = {"NA", "K", "MG", "CA", "LI", "ZN", "FE", "CU", "MN", "CO", "NI"}
"""Metal ions: bonded by CONECT records only (else every ion bonds to the waters around it)."""
WATER = {"HOH", "WAT", "SOL", "H2O", "DOD", "TIP", "TIP3", "TIP4", "TIP5", "SPC", "T3P", "T4P"}
"""Residue names of water (``water = false`` drops them)."""
STYLES = ("spacefill", "ball_and_stick", "licorice")
BALL_SCALE = 0.25
"""Ball-and-stick spheres: this share of the van der Waals radius."""
BOND_RADIUS = 0.15


def bonds_by_distance(positions, elements) -> np.ndarray:
    """(M, 2) int64 pairs (i < j, sorted) of atoms closer than the sum of their covalent radii +
    :data:`BOND_TOLERANCE` and farther than :data:`MIN_BOND`; metal ions take no part."""
    from scipy.spatial import cKDTree

    elements = [e.upper() for e in elements]
    radii = np.array([COVALENT_RADII.get(e, 0.76) for e in elements])
    ion = np.array([e in NO_DISTANCE_BONDS for e in elements])
    reach = 2.0 * radii[~ion].max(initial=0.0) + BOND_TOLERANCE if (~ion).any() else 0.0
    pairs = cKDTree(positions).query_pairs(reach, output_type="ndarray").astype(np.int64).reshape(-1, 2)
    if len(pairs) == 0:
        return pairs
    pairs.sort(axis=1)
    d = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
    keep = (d < radii[pairs[:, 0]] + radii[pairs[:, 1]] + BOND_TOLERANCE) & (d > MIN_BOND) & \
        ~ion[pairs[:, 0]] & ~ion[pairs[:, 1]]
    out = pairs[keep]
    return out[np.lexsort((out[:, 1], out[:, 0]))]


def merge_bonds(*lists) -> np.ndarray:
    """The union of (M, 2) pair lists, each pair once (i < j), sorted."""
    pairs = np.concatenate([np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in lists])
    pairs.sort(axis=1)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    return np.unique(pairs, axis=0) if len(pairs) else pairs


@dataclass(frozen=True, eq=False)
class Molecule(GpuObject):
    """Atoms and bonds, drawn as a sphere set and a cylinder set (see the module).

    Parameters
    ----------
    positions : (N, 3) float64, Angstrom
    elements : (N,) element symbols
    bonds : (M, 2) int atom indices
    style : one of :data:`STYLES`
    colors : (N, 3) linear RGB per atom (bonds take their atoms' halves); None: by element
    bond_radius : float, Angstrom
    angstrom : float
        One Angstrom in the scene's units (radii are in Angstrom; positions in scene units).
    """

    TYPE = "molecule"
    DRAWN_BY = "parts"
    MESH_LEVELS = False
    closed = True
    EXAMPLES = ("", "spacefill", "licorice")
    FLOAT32_LIMITED = {"inside": "the eye inside one atom, its neighbours cutting the wall seen from within",
                       "grazing": None, "on surface": None}

    positions: np.ndarray
    elements: tuple
    bonds: np.ndarray
    style: str = "ball_and_stick"
    colors: np.ndarray | None = None
    bond_radius: float = BOND_RADIUS
    material: Material = field(default_factory=Material)
    name: str = ""
    angstrom: float = 1.0

    def __post_init__(self):
        positions = np.ascontiguousarray(self.positions, dtype=np.float64).reshape(-1, 3)
        if len(positions) == 0:
            raise InputError("a molecule needs at least one atom", key="file")
        if len(self.elements) != len(positions):
            raise InputError(f"{len(self.elements)} elements for {len(positions)} atoms", key="elements")
        if self.style not in STYLES:
            raise InputError(f"must be one of {', '.join(map(repr, STYLES))}, got {self.style!r}", key="style")
        if not (np.isfinite(self.angstrom) and self.angstrom > 0.0):
            raise InputError(f"must be finite and > 0, got {self.angstrom:g}", key="angstrom")
        if not (np.isfinite(self.bond_radius) and self.bond_radius > 0.0):
            raise InputError(f"must be finite and > 0, got {self.bond_radius:g}", key="bond_radius")
        bonds = np.asarray(self.bonds, dtype=np.int64).reshape(-1, 2)
        if len(bonds) and (bonds.min() < 0 or bonds.max() >= len(positions)):
            raise InputError("a bond names an atom the molecule does not hold", key="bonds")
        if len(bonds):
            length = np.linalg.norm(positions[bonds[:, 0]] - positions[bonds[:, 1]], axis=1)
            bonds = bonds[length > 0.0]
        colors = set_colors.element_colors(self.elements) if self.colors is None else \
            set_colors.check_colors(self.colors, len(positions))
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "elements", tuple(str(e).upper() for e in self.elements))
        object.__setattr__(self, "bonds", bonds)
        object.__setattr__(self, "colors", colors)
        object.__setattr__(self, "bond_radius", float(self.bond_radius))

    # -- the parts ------------------------------------------------------------------------
    @functools.cached_property
    def radii(self) -> np.ndarray:
        """Each atom's sphere radius in this style (scene units)."""
        if self.style == "licorice":
            return np.full(len(self.positions), self.bond_radius * self.angstrom)
        vdw = self.angstrom * np.array([loaders.VDW_RADII.get(e, loaders.DEFAULT_VDW) for e in self.elements])
        return vdw if self.style == "spacefill" else BALL_SCALE * vdw

    @functools.cached_property
    def atoms(self) -> SphereSet:
        return SphereSet(self.positions, self.radii, self.material, self.name, self.colors)

    @functools.cached_property
    def sticks(self) -> CylinderSet | None:
        """The bonds as cylinders (start: the first atom, end: the second), None in spacefill
        or without bonds."""
        if self.style == "spacefill" or len(self.bonds) == 0:
            return None
        i, j = self.bonds[:, 0], self.bonds[:, 1]
        return CylinderSet(self.positions[i], self.positions[j], self.bond_radius * self.angstrom, False, self.material,
                           self.name,
                           np.stack([self.colors[i], self.colors[j]], axis=1))

    @property
    def parts(self) -> tuple:
        """The objects drawn for it, each by its own pass."""
        return (self.atoms,) if self.sticks is None else (self.atoms, self.sticks)

    # -- the twin: the nearest of the parts ---------------------------------------------------
    def _nearest(self, origins, dirs, t_min, t_max):
        """t, normal, part (-1: none) and index within the part, per ray."""
        best_t = np.full(len(origins), np.inf)
        best_n = np.full((len(origins), 3), np.nan)
        part = np.full(len(origins), -1, dtype=np.int64)
        index = np.full(len(origins), -1, dtype=np.int64)
        for k, p in enumerate(self.parts):
            t, n, i = p.first_hit_index(origins, dirs, t_min, t_max)
            better = t < best_t
            best_t[better], best_n[better], part[better], index[better] = t[better], n[better], k, i[better]
        return best_t, best_n, part, index

    def bounds(self):
        los, his = zip(*(p.bounds() for p in self.parts))
        return np.min(los, axis=0), np.max(his, axis=0)

    def first_hit(self, origins, dirs, t_min, t_max):
        t, n, _, _ = self._nearest(origins, dirs, t_min, t_max)
        return t, n, n

    def first_hit_index(self, origins, dirs, t_min, t_max):
        """t, normal and the surface hit: an atom's index, or the atom count + a bond's."""
        t, n, part, index = self._nearest(origins, dirs, t_min, t_max)
        return t, n, np.where(part == 1, len(self.positions) + index, index)

    def surface_index(self, origins, dirs, t_min, t_max) -> np.ndarray:
        return self.first_hit_index(origins, dirs, t_min, t_max)[2]

    def instance_albedo(self, origins, dirs, t_min, t_max):
        t, _, part, index = self._nearest(origins, dirs, t_min, t_max)
        out = np.zeros((len(origins), 3))
        atom = part == 0
        out[atom] = self.atoms.albedo[index[atom]]
        if self.sticks is not None:
            bond = np.flatnonzero(part == 1)
            p = origins[bond] + t[bond, None] * dirs[bond]
            out[bond] = self.sticks.albedo[index[bond], self.sticks.half_at(p, index[bond])]
        return out

    def first_surface(self, origins, dirs, t_min, t_max):
        _, _, part, index = self._nearest(origins, dirs, t_min, t_max)
        makers = [p.hits_of(np.where(part == k, index, 0)) for k, p in enumerate(self.parts)]

        def hits(o, d, rows):
            t = np.full((len(rows), 2), np.inf)
            n = np.zeros((len(rows), 2, 3))
            for k, make in enumerate(makers):
                at = np.flatnonzero(part[rows] == k)
                if len(at):
                    t[at], n[at] = make(o[at], d[at], rows[at])
            return t, n
        return hits

    def instance_spheres(self):
        centers, radii = zip(self.atoms.instance_spheres(), *((self.sticks.instance_spheres(),) if self.sticks else ()))
        return np.concatenate(centers), np.concatenate(radii)

    def subset(self, keep) -> "Molecule":
        """The atoms and bonds whose bounding spheres ``keep`` (a mask or indices over the atoms,
        then the bonds drawn) selects: those atoms, every atom a kept bond names, and the bonds
        between kept atoms."""
        mask = np.zeros(len(self.instance_spheres()[1]), dtype=bool)
        mask[keep] = True
        keep = mask
        n = len(self.positions)
        atoms = keep[:n].copy()
        if self.sticks is not None:
            kept = self.bonds[keep[n:]]
            atoms[kept.ravel()] = True
        index = np.cumsum(atoms) - 1
        bonds = self.bonds[atoms[self.bonds[:, 0]] & atoms[self.bonds[:, 1]]] if len(self.bonds) else self.bonds
        return replace(self, positions=self.positions[atoms], elements=tuple(np.array(self.elements)[atoms]),
                       bonds=index[bonds], colors=self.colors[atoms])

    def curvature_radius(self) -> float:
        return min(p.curvature_radius() for p in self.parts)

    def interior_point(self):
        return self.positions[len(self.positions) // 2] + 0.05 * self.radii[len(self.positions) // 2]

    def contains(self, points):
        return np.any([np.linalg.norm(points - c, axis=1) <= r for c, r in zip(self.positions, self.radii)], axis=0)

    def mesh_levels(self) -> MeshLevels:
        return MeshLevels()

    def distance(self, points) -> np.ndarray:
        return np.min([p.distance(points) for p in self.parts], axis=0)

    # -- the catalogue --------------------------------------------------------------------
    @classmethod
    def example(cls, variant="", *, scale=1.0, offset=(0.0, 0.0, 0.0), rotation=None, jitter=(1.0, 1.0, 1.0),
                degenerate=False, material=None):
        """Ethanol (9 atoms, 8 bonds by the distance rule), scaled so its size is ~2 ``scale``."""
        at = Placement(scale, offset, rotation)
        local = np.array([[-1.17, 0.0, 0.0], [0.35, 0.0, 0.0], [0.85, 1.33 * jitter[0], 0.0],
                          [-1.54, -1.03, 0.0], [-1.54, 0.51, 0.89], [-1.54, 0.51, -0.89],
                          [0.72, -0.51, 0.89], [0.72, -0.51, -0.89], [1.82, 1.30 * jitter[0], 0.0]])
        elements = ("C", "C", "O", "H", "H", "H", "H", "H", "H")
        bonds = bonds_by_distance(local, elements)
        unit = 1.0 / 1.8                                # ~3.6 A across: ~2 scale
        points = np.array([at.point(unit * p) for p in local])
        return cls(points, elements, bonds, variant or "ball_and_stick", None, BOND_RADIUS * jitter[1],
                   material or Material(), "", unit * scale)

    def perturbed(self, eye, rng, ulp):
        return perturb(self, eye, rng, ulp, points=("positions",), lengths=())

    def textbook_crossings(self, o, d, A) -> list:
        out = []
        for p in self.parts:
            out += p.textbook_crossings(o, d, A)
        return out

    # -- the scene ------------------------------------------------------------------------
    @classmethod
    def from_fields(cls, f: Fields, context) -> "Molecule":
        material = context.material(f)
        path = f.path("file")
        if not loaders.is_pdb(path):
            raise f.error("file", f"a molecule is read from a .pdb or .pdb.gz file, got '{path.name}'")
        style = f.string("style", "ball_and_stick", choices=STYLES)
        color_by = f.string("color_by", "element", choices=loaders.COLOR_BY)
        water = f.boolean("water", True)
        bond_radius = f.positive("bond_radius", BOND_RADIUS)
        angstrom = f.positive("angstrom", 1.0)
        name = f.string("name", "")
        try:
            atoms = loaders.read_pdb_atoms(path)
        except InputError as exc:
            raise exc.located(file=f.file, where=f.where, key="file") from None
        keep = np.ones(len(atoms["positions"]), dtype=bool)
        if not water:
            keep = ~np.isin(atoms["residues"], sorted(WATER))
            if not keep.any():
                raise f.error("water", f"{path.name} holds only water")
        colors = loaders.atom_colors(atoms, color_by)[keep]
        positions = atoms["positions"][keep]
        elements = tuple(atoms["elements"][keep])
        index = np.cumsum(keep) - 1
        conect = atoms["conect"]
        conect = index[conect[keep[conect[:, 0]] & keep[conect[:, 1]]]] if len(conect) else conect
        bonds = merge_bonds(conect, bonds_by_distance(positions / angstrom, elements)) \
            if style != "spacefill" else conect
        f.finish()
        try:
            return cls(positions, elements, bonds, style, colors, bond_radius, material, name, angstrom)
        except InputError as exc:
            raise exc.located(file=f.file, where=f.where) from None


__all__ = ["COVALENT_RADII", "Molecule", "bonds_by_distance", "merge_bonds"]

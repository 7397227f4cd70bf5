"""Readers for point sets (sphere centres and optional radii).

Supported: ``.npy`` of shape (N, 3) or (N, 4) (4th column = radius),
``.xyz`` text (``x y z`` or ``x y z r`` per line, ``#`` comments),
``.ply`` vertices (read by trimesh), and ``.pdb`` (or ``.pdb.gz``) atoms,
with per-element van der Waals radii (:data:`VDW_RADII`). Every failure is
an :class:`InputError` naming the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError
from .fields import MAX_MAGNITUDE


def load_points(path) -> tuple[np.ndarray, np.ndarray | None]:
    """Centres (N, 3) float64 and radii (N,) float64 or None."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".gz" and path.stem.lower().endswith(".pdb"):
        suffix = ".pdb"
    readers = {".npy": _read_npy, ".xyz": _read_xyz, ".ply": _read_ply, ".pdb": _read_pdb}
    if suffix not in readers:
        raise InputError(f"unsupported point file type '{suffix}' (supported: {', '.join(readers)})",
                         file=path)
    try:
        data = readers[suffix](path)
    except InputError:
        raise
    except Exception as exc:  # a damaged file: zlib, the .npy header's parser, struct, ... raise their own
        reason = str(exc).strip() or type(exc).__name__
        raise InputError(f"cannot read point data ({type(exc).__name__}): {reason}", file=path) from None
    data = np.asarray(data)
    if data.ndim != 2 or data.shape[1] not in (3, 4) or data.shape[0] == 0:
        raise InputError(f"point data must have shape (N, 3) or (N, 4) with N >= 1, got {data.shape}",
                         file=path)
    if not np.issubdtype(data.dtype, np.number):
        raise InputError(f"point data must be numeric, got dtype {data.dtype}", file=path)
    data = data.astype(np.float64)
    if not np.all(np.isfinite(data)):
        row = int(np.argmax(~np.isfinite(data).all(axis=1)))
        raise InputError(f"row {row} is not finite: {data[row].tolist()}", file=path)
    if np.abs(data).max() > MAX_MAGNITUDE:
        row = int(np.argmax(np.abs(data).max(axis=1)))
        raise InputError(f"row {row} holds a value beyond +-{MAX_MAGNITUDE:g}: {data[row].tolist()}", file=path)
    radii = data[:, 3].copy() if data.shape[1] == 4 else None
    return np.ascontiguousarray(data[:, :3]), radii


def _read_npy(path):
    return np.load(path, allow_pickle=False)


def _read_xyz(path):
    rows = []
    with open(path, encoding="utf-8") as fh:
        for number, line in enumerate(fh, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.split()
            try:
                rows.append([float(p) for p in parts])
            except ValueError:
                raise InputError(f"line {number}: expected numbers, got {line[:40]!r}", file=path) from None
            if len(rows[-1]) != len(rows[0]):
                raise InputError(f"line {number}: {len(rows[-1])} columns, the first line had {len(rows[0])}",
                                 file=path)
    return np.array(rows, dtype=np.float64).reshape(len(rows), -1 if rows else 3)


def _read_ply(path):
    import trimesh

    try:
        geometry = trimesh.load(path, process=False)
    except Exception as exc:  # trimesh raises many types for a corrupt file
        raise InputError(f"cannot read PLY: {exc}", file=path) from None
    vertices = getattr(geometry, "vertices", None)
    if vertices is None:
        raise InputError("PLY file holds no vertices", file=path)
    return np.asarray(vertices)


VDW_RADII = {"H": 1.20, "C": 1.70, "N": 1.55, "O": 1.52, "F": 1.47, "P": 1.80, "S": 1.80, "CL": 1.75,
             "BR": 1.85, "I": 1.98, "NA": 2.27, "K": 2.75, "MG": 1.73, "CA": 2.31, "ZN": 1.39, "FE": 1.94,
             "SE": 1.90, "LI": 1.82, "CU": 1.40}
"""Van der Waals radii in Angstrom (Bondi 1964; Ca, Fe, Zn, Cu from Rowland and Taylor 1996)."""
DEFAULT_VDW = 1.70
"""Radius of an element missing from :data:`VDW_RADII` (carbon's)."""
_IONS = {"NA", "CL", "K", "MG", "CA", "ZN", "FE", "LI", "CU", "BR", "SE", "SOD", "CLA", "POT"}


def pdb_element(line: str) -> str:
    """The element of an ATOM/HETATM record: columns 77-78, or else from the atom name
    (columns 13-16): two letters for an ion whose residue names it, else its first letter."""
    element = line[76:78].strip().upper()
    if element:
        return element
    name = line[12:16].strip().upper().lstrip("0123456789")
    residue = line[17:20].strip().upper().rstrip("+-")      # "NA+", "CL-": the ion by its charge
    aliases = {"SOD": "NA", "CLA": "CL", "POT": "K"}
    if residue in _IONS and name[:2] in (residue[:2], aliases.get(residue, "")):
        return aliases.get(residue, name[:2])
    return name[:1]


VIRTUAL_SITES = ("MW", "EP", "LP")
"""Atom names (their start) of a water model's massless sites with no element column: TIP4P's
charge site (MW) and TIP5P's lone pairs (EP, LP). They are no atoms, so no spheres."""


def is_virtual_site(line: str) -> bool:
    """Whether an ATOM/HETATM record is a water model's virtual site (:data:`VIRTUAL_SITES`)."""
    return not line[76:78].strip() and line[12:16].strip().upper().lstrip("0123456789").startswith(VIRTUAL_SITES)


def _read_pdb(path):
    import gzip

    opener = gzip.open if path.suffix.lower() == ".gz" else open
    rows = []
    with opener(path, "rt", encoding="ascii", errors="replace") as fh:
        for number, line in enumerate(fh, 1):
            record = line[:6]
            if record.startswith("ENDMDL"):
                break                      # the first model only
            if record not in ("ATOM  ", "HETATM") or is_virtual_site(line):
                continue
            try:
                x, y, z = float(line[30:38]), float(line[38:46]), float(line[46:54])
            except ValueError:
                raise InputError(f"line {number}: atom coordinates (columns 31-54) are not numbers: "
                                 f"{line[30:54]!r}", file=path) from None
            rows.append((x, y, z, VDW_RADII.get(pdb_element(line), DEFAULT_VDW)))
    if not rows:
        raise InputError("PDB file holds no ATOM or HETATM records", file=path)
    return np.array(rows, dtype=np.float64)


GENERATORS = ("blob", "cube")
MAX_GENERATED = 100_000_000


def generate_points(kind: str, count: int, seed: int = 0, extent: float = 1.0) -> np.ndarray:
    """``count`` sphere centres (float64), made on the fly and the same for the same seed:

    * ``blob``: uniform inside two overlapping ellipsoids of ``extent`` (a large and a
      small subunit, the shape and size class of a ribosome);
    * ``cube``: uniform in the cube ``[-extent, extent]^3``.
    """
    rng = np.random.default_rng(seed)
    if kind == "cube":
        return rng.uniform(-extent, extent, (count, 3))
    if kind != "blob":
        raise ValueError(kind)
    parts = [(np.array([0.0, -0.18, 0.0]), np.array([1.0, 0.62, 0.85]), 0.62),
             (np.array([0.12, 0.52, 0.05]), np.array([0.78, 0.42, 0.62]), 0.38)]
    out = []
    for center, axes, share in parts:
        n = int(round(share * count)) if center is not parts[-1][0] else count - sum(len(o) for o in out)
        u = rng.normal(size=(n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        out.append(extent * (center + axes * u * rng.uniform(0.0, 1.0, (n, 1)) ** (1.0 / 3.0)))
    return np.concatenate(out)


def is_pdb(path) -> bool:
    """Whether ``path`` names a PDB file (``.pdb`` or ``.pdb.gz``)."""
    name = Path(path).name.lower()
    return name.endswith(".pdb") or name.endswith(".pdb.gz")


def read_pdb_atoms(path) -> dict:
    """The atoms of a PDB file's first model, and its CONECT records.

    Returns a dict of arrays, one row per ATOM/HETATM record in file order (a water model's
    virtual sites skipped, :func:`is_virtual_site`):
    ``positions`` (N, 3) float64, ``elements``, ``names``, ``residues``
    (residue names), ``chains`` (str), ``residue_numbers`` (int), ``bfactors``
    (float64, 0 where the column is blank), ``serials`` (int, -1 where blank),
    and ``conect``: (M, 2) int64 pairs of atom indices (rows here) that CONECT
    records bond, each pair once, smaller index first (records naming atoms
    not in the first model are skipped). Every failure is an
    :class:`InputError` naming the file and line.
    """
    import gzip

    path = Path(path)
    opener = gzip.open if path.suffix.lower() == ".gz" else open
    rows, elements, names, residues, chains, numbers, bfactors, serials = [], [], [], [], [], [], [], []
    conect = []
    in_model = True
    try:
        with opener(path, "rt", encoding="ascii", errors="replace") as fh:
            for number, line in enumerate(fh, 1):
                record = line[:6]
                if record.startswith("ENDMDL"):
                    in_model = False            # the first model's atoms only; CONECT records follow
                    continue
                if record == "CONECT":
                    try:
                        fields = [line[c:c + 5].strip() for c in (6, 11, 16, 21, 26)]
                        ids = [int(v) for v in fields if v]
                    except ValueError:
                        raise InputError(f"line {number}: CONECT serials (columns 7-31) are not integers: "
                                         f"{line[6:31].rstrip()!r}", file=path) from None
                    conect += [(ids[0], other) for other in ids[1:]]
                    continue
                if record not in ("ATOM  ", "HETATM") or not in_model or is_virtual_site(line):
                    continue
                try:
                    rows.append((float(line[30:38]), float(line[38:46]), float(line[46:54])))
                except ValueError:
                    raise InputError(f"line {number}: atom coordinates (columns 31-54) are not numbers: "
                                     f"{line[30:54]!r}", file=path) from None
                elements.append(pdb_element(line))
                names.append(line[12:16].strip())
                residues.append(line[17:20].strip())
                chains.append(line[21:22].strip())
                try:
                    numbers.append(int(line[22:26]) if line[22:26].strip() else 0)
                    bfactors.append(float(line[60:66]) if line[60:66].strip() else 0.0)
                    serials.append(int(line[6:11]) if line[6:11].strip() else -1)
                except ValueError:
                    raise InputError(f"line {number}: the serial, residue number or B-factor is not a number",
                                     file=path) from None
    except InputError:
        raise
    except Exception as exc:  # a damaged file
        raise InputError(f"cannot read PDB file ({type(exc).__name__}): {exc}", file=path) from None
    if not rows:
        raise InputError("PDB file holds no ATOM or HETATM records", file=path)
    positions = np.array(rows, dtype=np.float64)
    if not np.all(np.isfinite(positions)) or np.abs(positions).max() > MAX_MAGNITUDE:
        raise InputError("atom coordinates must be finite and within range", file=path)
    serials = np.array(serials, dtype=np.int64)
    index = {int(s): i for i, s in enumerate(serials) if s >= 0}
    pairs = {tuple(sorted((index[a], index[b]))) for a, b in conect if a in index and b in index and a != b}
    return dict(positions=positions, elements=np.array(elements), names=np.array(names),
                residues=np.array(residues), chains=np.array(chains),
                residue_numbers=np.array(numbers, dtype=np.int64), bfactors=np.array(bfactors), serials=serials,
                conect=np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2))


COLOR_BY = ("element", "chain", "residue", "bfactor")
"""What a structure's atoms may be coloured by (``color_by``)."""


def atom_colors(atoms: dict, by: str = "element") -> np.ndarray:
    """(N, 3) linear RGB of :func:`read_pdb_atoms`' atoms: by ``element`` (Jmol's CPK colours),
    ``chain`` or ``residue`` (name; a qualitative cycle, :func:`gpuobjects.colors.category_colors`)
    or ``bfactor`` (viridis over the data's range)."""
    from . import colors

    if by == "element":
        return colors.element_colors(atoms["elements"])
    if by == "chain":
        return colors.category_colors(atoms["chains"])
    if by == "residue":
        return colors.category_colors(atoms["residues"])
    if by == "bfactor":
        return colors.colormap(atoms["bfactors"], "viridis")
    raise ValueError(by)

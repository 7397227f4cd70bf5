"""Readers for point sets (sphere centres and optional radii).

Supported: ``.npy`` of shape (N, 3) or (N, 4) (4th column = radius),
``.xyz`` text (``x y z`` or ``x y z r`` per line, ``#`` comments), and
``.ply`` vertices (read by trimesh). Every failure is an :class:`InputError`
naming the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError


def load_points(path) -> tuple[np.ndarray, np.ndarray | None]:
    """Centres (N, 3) float64 and radii (N,) float64 or None."""
    path = Path(path)
    suffix = path.suffix.lower()
    readers = {".npy": _read_npy, ".xyz": _read_xyz, ".ply": _read_ply}
    if suffix not in readers:
        raise InputError(f"unsupported point file type '{suffix}' (supported: {', '.join(readers)})",
                         file=path)
    try:
        data = readers[suffix](path)
    except InputError:
        raise
    except (OSError, ValueError, EOFError) as exc:
        raise InputError(f"cannot read point data: {exc}", file=path) from None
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

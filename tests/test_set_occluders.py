"""The sets' occluder grid (gpuobjects/gl/set_occluders.py), on the CPU: every member is
listed in every cell its bounding sphere reaches, so a shadow ray walking the cells it crosses
meets every member it can meet; an entry names the member's kind and first row, and the rows
are its kind's; and the lists are short, so the walk tests a few members, not the set. The
walk on the GPU against the twin: tests/test_shadows.py."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gpuobjects import CylinderSet, SphereSet
from gpuobjects.gl.set_occluders import KIND_SHIFT, KINDS, OccluderGrid, member_sets
from gpuobjects.primitives.ellipsoids import EllipsoidSet
from gpuobjects.primitives.molecule import Molecule


def _set(rng, kind, n, spread, flat):
    centers = rng.uniform(-1.0, 1.0, (n, 3)) * spread
    if flat:
        centers[:, 1] = 0.0                      # a layer: one cell deep, the others fine
    radii = rng.uniform(0.01, 0.2, n) * np.where(rng.random(n) < 0.05, 10.0, 1.0)
    if kind == "spheres":
        return SphereSet(centers, radii)
    if kind == "cylinders":
        return CylinderSet(centers, centers + rng.normal(size=(n, 3)) * radii[:, None] * 3.0, radii, bool(n % 2))
    if kind == "ellipsoids":
        q = rng.normal(size=(n, 4))
        return EllipsoidSet(centers, radii[:, None] * rng.uniform(0.3, 1.0, (n, 3)), q / np.linalg.norm(q, axis=1,
                                                                                                       keepdims=True))
    atoms = Molecule(centers * 3.0, ["C"] * n, [(i, i + 1) for i in range(n - 1)], "ball_and_stick")
    return atoms


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(2, 300), spread=st.floats(0.1, 1e3),
       flat=st.booleans(), kinds=st.lists(st.sampled_from(["spheres", "cylinders", "ellipsoids", "molecule"]),
                                          min_size=1, max_size=3))
def test_every_member_is_listed_in_every_cell_it_reaches(seed, n, spread, flat, kinds):
    """Points on and inside every member's bounding sphere: the cell each lies in lists the
    member, by its kind and first row; and its rows are its kind's, float32 and residual adding
    up to float64's."""
    rng = np.random.default_rng(seed)
    objects = [_set(rng, k, n, spread, flat) for k in kinds]
    g = OccluderGrid.of(objects)
    assert np.all(g.dims >= 1) and np.all(g.dims <= 128)
    words, centers, radii, at = [], [], [], 0
    for i, obj in enumerate(objects):
        assert g.firsts[i] == at
        for s in member_sets(obj):
            rows = s.occluder_rows(g.origin).reshape(len(s), -1, 4)
            two = g.rows[at:at + rows.size // 4].astype(np.float64) + g.residuals[at:at + rows.size // 4]
            assert np.all(np.abs(two - rows.reshape(-1, 4)) <= 2.0 ** -46 * np.abs(rows.reshape(-1, 4)))
            words.append((at + rows.shape[1] * np.arange(len(s))) | (KINDS.index(s.TYPE) << KIND_SHIFT))
            c, r = s.instance_spheres()
            centers.append(c)
            radii.append(r)
            at += rows.size // 4
    assert g.firsts[-1] == at == len(g.rows)
    words, centers, radii = np.concatenate(words), np.concatenate(centers), np.concatenate(radii)
    for i in rng.choice(len(centers), size=min(len(centers), 40), replace=False):
        u = rng.normal(size=(64, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        points = centers[i] + radii[i] * np.concatenate([u, u * rng.random((64, 1))])
        cells = np.clip(np.floor((points - g.origin) / g.cell), 0, g.dims - 1).astype(int)
        for c in cells:
            assert words[i] in g.listed(c), (i, c.tolist())
    # where several kinds share the grid, a cell's entries come kind by kind, a count for each
    present = {KINDS.index(s.TYPE) for obj in objects for s in member_sets(obj)}
    assert g.cells.shape[1] == (2 if len(present) == 1 else 1 + len(KINDS))
    if len(present) > 1:
        for row in g.cells[rng.choice(len(g.cells), size=min(len(g.cells), 200), replace=False)]:
            kinds_listed = g.entries[row[0]:row[0] + row[1:].sum()] >> KIND_SHIFT
            assert np.array_equal(kinds_listed, np.repeat(np.arange(len(KINDS)), row[1:])), row


def test_the_cells_list_a_few_members_each():
    """20,000 small spheres in a cube: half a sphere's centre a cell (CELL_MEMBERS), each sphere
    listed in the five or so cells its box reaches (its diameter is 0.7 of a cell), so a cell
    lists two or three."""
    rng = np.random.default_rng(3)
    g = OccluderGrid.of([SphereSet(rng.uniform(-1.0, 1.0, (20000, 3)), 0.02)])
    assert np.prod(g.dims) > 20000
    counts = g.cells[:, 1].astype(int)
    assert counts.mean() < 4.0 and counts.max() < 24, (counts.mean(), counts.max())
    assert len(g.entries) < 6 * 20000

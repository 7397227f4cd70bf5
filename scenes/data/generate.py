"""Write the small point sets of scenes/data/ (run from anywhere).

    python scenes/data/generate.py

helix.npy: 400 spheres on a double helix, (N, 4) float64 (x, y, z, radius).
blob.npy: 37,706 sphere centres filling two overlapping ellipsoids (the
    generator ``blob`` of gpuobjects.loaders, seed 2), (N, 3) float16: the
    bunny's count of spheres filling a volume where the bunny's lie on a
    surface (issue 32's blob; scenes/blob_spheres.toml draws them at radius
    0.025). float16 keeps the file at 226 KB; its rounding, under 0.0005 at
    an extent of 1, is the set's definition.
"""

from pathlib import Path

import numpy as np

from gpuobjects.loaders import generate_points

HERE = Path(__file__).resolve().parent


def helix(n=400, turns=3.0, radius=0.9, height=2.4) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n // 2)
    angle = 2.0 * np.pi * turns * s
    strands = []
    for phase in (0.0, np.pi):
        strands.append(np.stack([radius * np.cos(angle + phase), height * (s - 0.5) + 1.3,
                                 radius * np.sin(angle + phase), 0.06 + 0.04 * np.cos(8 * angle) ** 2], axis=1))
    return np.concatenate(strands)


def blob(n=37_706, seed=2) -> np.ndarray:
    return generate_points("blob", n, seed).astype(np.float16)


if __name__ == "__main__":
    np.save(HERE / "helix.npy", helix())
    print(f"wrote {HERE / 'helix.npy'}")
    np.save(HERE / "blob.npy", blob())
    print(f"wrote {HERE / 'blob.npy'}")

"""Write the small point sets of scenes/data/ (run from anywhere).

    python scenes/data/generate.py

helix.npy: 400 spheres on a double helix, (N, 4) float64 (x, y, z, radius).
"""

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def helix(n=400, turns=3.0, radius=0.9, height=2.4) -> np.ndarray:
    s = np.linspace(0.0, 1.0, n // 2)
    angle = 2.0 * np.pi * turns * s
    strands = []
    for phase in (0.0, np.pi):
        strands.append(np.stack([radius * np.cos(angle + phase), height * (s - 0.5) + 1.3,
                                 radius * np.sin(angle + phase), 0.06 + 0.04 * np.cos(8 * angle) ** 2], axis=1))
    return np.concatenate(strands)


if __name__ == "__main__":
    np.save(HERE / "helix.npy", helix())
    print(f"wrote {HERE / 'helix.npy'}")

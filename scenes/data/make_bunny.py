"""Write scenes/data/bunny.npy: the Stanford Bunny's 37,706 vertices as sphere centres.

    python scenes/data/make_bunny.py [path/to/libcgal-demo_*.deb]

Source: the Stanford Bunny (Stanford University Computer Graphics Laboratory,
Stanford 3D Scanning Repository), as shipped in CGAL's data archive:
Debian's ``libcgal-demo`` package (5.5.1-2), file
``usr/share/doc/libcgal-dev/data.tar.gz`` -> ``data/meshes/bunny00.off``.
Without an argument the package is fetched with ``apt-get download``.
The vertices are stored as float32 (N, 3), 452 KB; see scenes/data/README.md
for the licence.
"""

import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def read_off_vertices(text: str) -> np.ndarray:
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if lines[0].strip() != "OFF":
        raise ValueError("not an OFF file")
    n = int(lines[1].split()[0])
    return np.array([[float(v) for v in ln.split()[:3]] for ln in lines[2:2 + n]])


def bunny_from_deb(deb: Path) -> np.ndarray:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["dpkg-deb", "-x", str(deb), tmp], check=True)
        archive = Path(tmp) / "usr/share/doc/libcgal-dev/data.tar.gz"
        with tarfile.open(archive) as tar:
            text = tar.extractfile("data/meshes/bunny00.off").read().decode()
    return read_off_vertices(text)


def main():
    if len(sys.argv) > 1:
        deb = Path(sys.argv[1])
        vertices = bunny_from_deb(deb)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run(["apt-get", "download", "libcgal-demo"], cwd=tmp, check=True)
            vertices = bunny_from_deb(next(Path(tmp).glob("libcgal-demo_*.deb")))
    np.save(HERE / "bunny.npy", vertices.astype(np.float32))
    print(f"wrote {HERE / 'bunny.npy'}: {len(vertices)} vertices")


if __name__ == "__main__":
    main()

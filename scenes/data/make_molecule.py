"""Write scenes/data/adk_oplsaa.pdb.gz: a real molecule, 47,681 records (36,597 atoms and the
TIP4P water's 11,084 massless sites).

    python scenes/data/make_molecule.py [path/to/mdanalysistests-*.tar.gz]

Source: ``MDAnalysisTests/data/adk_oplsaa.pdb`` from PyPI's MDAnalysisTests
(2.11.0): adenylate kinase (E. coli, PDB 4AKE chain A) in a box of water,
OPLS-AA. Without an argument the sdist is fetched with ``pip download``.
Stored gzipped (734 KB); the loader reads .pdb and .pdb.gz. Licence in
scenes/data/README.md.
"""

import gzip
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
MEMBER = "MDAnalysisTests/data/adk_oplsaa.pdb"


def pdb_from_sdist(sdist: Path) -> bytes:
    with tarfile.open(sdist) as tar:
        name = next(m for m in tar.getnames() if m.endswith(MEMBER))
        return tar.extractfile(name).read()


def main():
    if len(sys.argv) > 1:
        data = pdb_from_sdist(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as tmp:
            subprocess.run([sys.executable, "-m", "pip", "download", "--no-deps", "--no-binary", ":all:",
                            "MDAnalysisTests==2.11.0", "-d", tmp], check=True)
            data = pdb_from_sdist(next(Path(tmp).glob("*.tar.gz")))
    with gzip.GzipFile(HERE / "adk_oplsaa.pdb.gz", "wb", compresslevel=9, mtime=0) as fh:
        fh.write(data)
    print(f"wrote {HERE / 'adk_oplsaa.pdb.gz'}")


if __name__ == "__main__":
    main()

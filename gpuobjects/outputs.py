"""Writing outputs so that nothing is lost or half-written: every file goes
to a temporary name beside its target and is renamed when complete, and a
command writing a folder of outputs writes them into a temporary folder
first. A failed or interrupted run (SIGINT) leaves no partial file and never
clobbers an existing output."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path


def _user_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask               # mkstemp's 0600 is not what a user expects


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path`` (same suffix); rename on success."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _user_mode())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through :func:`atomic_path`."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_figure(path, fig, dpi: int = 110, **savefig) -> None:
    """A matplotlib figure written to ``path`` as a PNG through :func:`atomic_write`, then closed
    (``savefig``'s other keywords passed on)."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, **savefig)
    plt.close(fig)
    atomic_write(path, buf.getvalue())


@contextlib.contextmanager
def staged_folder(out):
    """Yield a temporary folder beside ``out`` for a command's outputs. On
    success its files move into ``out`` (created if missing), each replacing
    its namesake; on failure or interrupt it is removed and ``out`` is left
    as it was."""
    out = Path(out)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.resolve().parent))
    try:
        yield stage
        out.mkdir(exist_ok=True)
        mode = _user_mode()
        for f in sorted(stage.iterdir()):
            os.chmod(f, mode)
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)

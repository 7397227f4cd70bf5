"""The command line as a user runs it: ``python -m gpuobjects ...`` in a folder."""

from __future__ import annotations

import os
import subprocess
import sys


def run(*args, cwd, env=None, timeout=300):
    """Run ``gpuobjects ARGS`` in ``cwd``; the CompletedProcess (text output)."""
    return subprocess.run([sys.executable, "-m", "gpuobjects", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, **(env or {})})


__all__ = ["run"]

"""Typed, strict reading of one TOML table.

Every getter checks type and finiteness and records the key as used, so that
``finish()`` can reject unknown keys. Errors name the file, the place in the
file and the key.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from pathlib import Path

import numpy as np

from .errors import InputError

_MISSING = object()

_FILES: contextvars.ContextVar = contextvars.ContextVar("gpuobjects_scene_files", default=None)


class SceneFiles:
    """The data files a scene names, while parsing it under :func:`scene_files`:
    ``read`` maps each value as written in the file (``file = "meshes/plane.obj"``)
    to the path read; ``local`` maps such values to a path to read instead."""

    def __init__(self, local=None):
        self.local = dict(local or {})
        self.read: dict[str, Path] = {}


@contextlib.contextmanager
def scene_files(local=None):
    """Within the block, every file a scene being parsed reads is recorded in the
    yielded :class:`SceneFiles`; a value found in ``local`` (value as written ->
    path) is read from there instead of beside the scene file (a sweep's worker
    rebuilds the scene from the bytes it was sent, in its own folder)."""
    files = SceneFiles(local)
    token = _FILES.set(files)
    try:
        yield files
    finally:
        _FILES.reset(token)


MAX_MAGNITUDE = 1e30
"""The largest magnitude a scene number (or a point file's value) may have: GPU data is float32
(up to 3.4e38), and squares and products of coordinates must not overflow it."""


class Fields:
    """Reader over one table of a scene file.

    Parameters
    ----------
    table : dict
        The parsed TOML table.
    file : path-like or None
        File it came from, for messages and for resolving relative paths.
    where : str
        Place inside the file, e.g. ``object[3] (sphere)``.
    """

    def __init__(self, table, *, file=None, where: str):
        if not isinstance(table, dict):
            raise InputError(f"must be a table, got {_kind(table)}", file=file, where=where)
        self.table = table
        self.file = file
        self.where = where
        self._used: set[str] = set()

    # -- errors ---------------------------------------------------------------
    def error(self, key: str | None, message: str) -> InputError:
        return InputError(message, file=self.file, where=self.where, key=key)

    def _get(self, key, default):
        self._used.add(key)
        if key in self.table:
            return self.table[key]
        if default is _MISSING:
            raise self.error(key, "is required but missing")
        return default

    def has(self, key: str) -> bool:
        return key in self.table

    # -- scalars --------------------------------------------------------------
    def number(self, key, default=_MISSING, *, minimum=None, exclusive_minimum=None,
               maximum=None) -> float:
        value = self._get(key, default)
        if value is default and default is not _MISSING:
            return value
        value = self._check_number(key, value)
        if minimum is not None and value < minimum:
            raise self.error(key, f"must be >= {minimum:g}, got {value:g}")
        if exclusive_minimum is not None and value <= exclusive_minimum:
            raise self.error(key, f"must be > {exclusive_minimum:g}, got {value:g}")
        if maximum is not None and value > maximum:
            raise self.error(key, f"must be <= {maximum:g}, got {value:g}")
        return value

    def positive(self, key, default=_MISSING) -> float:
        return self.number(key, default, exclusive_minimum=0.0)

    def integer(self, key, default=_MISSING, *, minimum=None) -> int:
        value = self._get(key, default)
        if value is default and default is not _MISSING:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {_kind(value)}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"must be >= {minimum}, got {value}")
        return value

    def string(self, key, default=_MISSING, *, choices=None) -> str:
        value = self._get(key, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {_kind(value)}")
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return value

    def string_list(self, key, default=_MISSING) -> list[str]:
        value = self._get(key, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.error(key, f"must be a list of strings, got {_kind(value)}")
        return value

    def boolean(self, key, default=_MISSING) -> bool:
        value = self._get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {_kind(value)}")
        return value

    # -- arrays ---------------------------------------------------------------
    def vector(self, key, n: int, default=_MISSING) -> np.ndarray:
        """A list of ``n`` finite numbers, as float64 of shape (n,)."""
        value = self._get(key, default)
        if value is default and default is not _MISSING:
            return None if value is None else np.asarray(value, dtype=np.float64)
        return self._array(key, value, (n,))

    def matrix(self, key, shape, default=_MISSING) -> np.ndarray:
        value = self._get(key, default)
        if value is default and default is not _MISSING:
            return None if value is None else np.asarray(value, dtype=np.float64)
        return self._array(key, value, shape)

    def points(self, key, default=_MISSING) -> np.ndarray:
        """A list of 3-vectors, as float64 of shape (n, 3)."""
        value = self._get(key, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, list) or not value:
            raise self.error(key, f"must be a non-empty list of [x, y, z], got {_kind(value)}")
        return self._array(key, value, (len(value), 3))

    def _array(self, key, value, shape) -> np.ndarray:
        def fail():
            want = " x ".join(str(s) for s in shape)
            return self.error(key, f"must be {_shape_words(shape)} ({want} numbers), got {_describe(value)}")

        def walk(v, dims):
            if not dims:
                return self._check_number(key, v)
            if not isinstance(v, list) or len(v) != dims[0]:
                raise fail()
            return [walk(x, dims[1:]) for x in v]

        return np.asarray(walk(value, list(shape)), dtype=np.float64)

    def _check_number(self, key, value) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {_kind(value)}")
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, f"must be finite, got {value}")
        if abs(value) > MAX_MAGNITUDE:
            raise self.error(key, f"must be within +-{MAX_MAGNITUDE:g}, got {value:g} (the GPU holds "
                             "float32, whose products overflow beyond that)")
        return value

    # -- files ----------------------------------------------------------------
    def path(self, key, default=_MISSING) -> Path | None:
        """A file path relative to the scene file; must exist and be readable."""
        value = self.string(key, default)
        if value is None:
            return None
        files = _FILES.get()
        if files is not None and value in files.local:
            path = Path(files.local[value])
        else:
            base = Path(self.file).parent if self.file else Path.cwd()
            path = (base / value).resolve()
        if not path.is_file():
            raise self.error(key, f"file not found: {path}")
        try:
            with open(path, "rb"):
                pass
        except OSError as exc:
            raise self.error(key, f"cannot read {path}: {exc.strerror}") from None
        if files is not None:
            files.read[value] = path
        return path

    def npy(self, key, must: str) -> tuple[Path, np.ndarray]:
        """``key``'s file (:meth:`path`) read as a NumPy ``.npy`` array, pickles refused:
        (its path, the array as stored). ``must`` says what the file must be, for the error
        when it is not a ``.npy`` ("a cylinder file must be .npy (N, 6) or (N, 7)")."""
        path = self.path(key)
        if path.suffix.lower() != ".npy":
            raise self.error(key, f"{must}, got '{path.suffix}'")
        try:
            return path, np.load(path, allow_pickle=False)
        except Exception as exc:
            raise self.error(key, f"cannot read {path} ({type(exc).__name__}): {exc}") from None

    # -- end ------------------------------------------------------------------
    def finish(self) -> None:
        """Reject keys that no getter asked for."""
        unknown = sorted(set(self.table) - self._used)
        if unknown:
            known = ", ".join(sorted(self._used))
            raise self.error(unknown[0], f"unknown key (known keys here: {known})")


def _kind(value) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _describe(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _shape_words(shape) -> str:
    if len(shape) == 1:
        return f"a list of {shape[0]} numbers"
    return "a list of " + " x ".join(str(s) for s in shape[:-1]) + f" lists of {shape[-1]} numbers"

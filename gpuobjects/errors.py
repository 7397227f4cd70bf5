"""Exceptions that the command line turns into exit statuses.

``InputError`` (exit 2) is bad input: a scene file, a data file, an option.
``GLContextError`` and ``ShaderError`` (exit 1) are failures of the machine
or of the project itself.
"""

from __future__ import annotations


class GpuObjectsError(Exception):
    """Base of every error this package raises on purpose."""

    exit_status = 1


class InputError(GpuObjectsError):
    """Bad input, located as precisely as we can: file, object, key.

    Parameters
    ----------
    message : str
        What is wrong, in words a user can act on.
    file : str or None
        The file the bad value came from.
    where : str or None
        The place inside it, e.g. ``object[2] (sphere)`` or ``camera``.
    key : str or None
        The key inside that place.
    """

    exit_status = 2

    def __init__(self, message: str, *, file=None, where=None, key=None):
        self.message = message
        self.file = None if file is None else str(file)
        self.where = where
        self.key = key
        super().__init__(self._format())

    def _format(self) -> str:
        parts = [p for p in (self.file, self.where) if p]
        if self.key:
            parts.append(f"key '{self.key}'")
        prefix = ": ".join(parts)
        return f"{prefix}: {self.message}" if prefix else self.message

    def located(self, *, file=None, where=None, key=None) -> "InputError":
        """Return a copy with missing location parts filled in."""
        return InputError(
            self.message,
            file=self.file or file,
            where=self.where or where,
            key=self.key or key,
        )


class GLContextError(GpuObjectsError):
    """No OpenGL context could be made (missing drivers, no EGL)."""


class ShaderError(GpuObjectsError):
    """A shader failed to assemble or compile; the message names chunk and line."""

"""A scene as a sweep's workers receive it: the scene file's text and the bytes of
every data file it names (meshes, point files, environment images), never a path.

The machine that submits a sweep reads the scene once through
:func:`gpuobjects.fields.scene_files`, which records each file the parser opens
under the value written in the scene (``file = "meshes/plane.obj"``, absolute or
``../`` paths alike). A worker writes those bytes into a temporary folder of its
own and parses the same text with each value pointed at its copy, so it builds
the very scene the submitter checked, on a machine where none of its paths
exist. The digest names the scene and its data: workers key what they keep by it.
"""

from __future__ import annotations

import hashlib
import re
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError
from ..fields import scene_files
from ..scene import Scene, load_scene, parse_scene


@dataclass(frozen=True)
class SceneBundle:
    source: str                                 # the scene file's path on the submitting machine (for messages)
    text: str                                   # the scene file, as read
    files: tuple[tuple[str, bytes], ...]        # (value as written in the scene, the file's bytes)
    digest: str                                 # sha256 of all of it

    @classmethod
    def of(cls, path, camera=None, time=None) -> tuple["SceneBundle", Scene]:
        """The bundle of the TOML scene file ``path`` and the scene parsed from it (bad input
        raises the parser's :class:`~gpuobjects.errors.InputError`; ``camera`` and ``time``
        as :func:`~gpuobjects.scene.load_scene` takes them, which refuses them for TOML)."""
        from ..usd import is_stage

        path = Path(path)
        if is_stage(path):
            # a stage's layers and assets are found by USD's resolver, not by this parser:
            # what a worker would need of them is not recorded here
            raise InputError("a USD stage is not sent to Dask workers (only TOML scenes and the files they "
                             "name are); run this sweep without --workers / --scheduler", file=path)
        with scene_files() as files:
            scene = load_scene(path, camera=camera, time=time)
        text = path.read_bytes().decode("utf-8")
        data = tuple((value, Path(p).read_bytes()) for value, p in sorted(files.read.items()))
        h = hashlib.sha256(text.encode())
        for value, blob in data:
            h.update(b"\0" + value.encode() + b"\0" + hashlib.sha256(blob).digest())
        return cls(str(path), text, data, h.hexdigest()), scene

    @property
    def size(self) -> int:
        """Bytes sent: the text and every data file."""
        return len(self.text.encode()) + sum(len(blob) for _, blob in self.files)

    def load(self) -> Scene:
        """The scene rebuilt from the bundle alone (in a temporary folder, removed
        once parsed: the parser reads every data file while parsing). Its ``path``
        is the submitter's, so that messages name the file the user gave."""
        with tempfile.TemporaryDirectory(prefix="gpuobjects-scene-") as tmp:
            folder = Path(tmp)
            local = {}
            for i, (value, blob) in enumerate(self.files):
                # the file's own name is kept: loaders go by its suffix (.obj, .npy, .pdb.gz, .exr)
                safe = re.sub(r"[^A-Za-z0-9._-]", "_", Path(value).name) or "data"
                target = folder / f"{i}-{safe}"
                target.write_bytes(blob)
                local[value] = target
            with scene_files(local):
                scene = parse_scene(self.text, folder / Path(self.source).name)
        return replace(scene, path=Path(self.source))


__all__ = ["SceneBundle"]

"""Where the shipped shaders and scenes are, installed or in a checkout."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_REPO = Path(__file__).resolve().parent.parent


def _package_dir(package: str, fallback: str) -> Path:
    try:
        return Path(str(resources.files(package)))
    except ModuleNotFoundError:
        # Running from a source checkout without installing: the fixed layout
        # keeps shaders/ and scenes/ beside gpuobjects/.
        return _REPO / fallback


def shader_dir() -> Path:
    return _package_dir("gpuobjects.shaders", "shaders")


def scene_dir() -> Path:
    return _package_dir("gpuobjects.scenes", "scenes")


def default_scene_path() -> Path:
    return scene_dir() / "mixed_occlusion.toml"

"""Layer 3: golden pictures of the example scenes (stored PNG, small tolerance).

``pytest --regen-golden`` rewrites them; on a failure the rendered picture
and an amplified difference are saved in tests/failures/.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gpuobjects import load_scene
from gpuobjects.images import read_image, write_frame
from gpuobjects.resources import scene_dir

pytestmark = pytest.mark.gl

GOLDEN = Path(__file__).parent / "golden"
FAILURES = Path(__file__).parent / "failures"
SCENES = ["mixed_occlusion", "shadows", "sphere_set", "gallery", "paper_fig5", "csg_classic", "paper_fig6a", "paper_fig6b",
          "stage.usda"]
# 8-bit sRGB codes: llvmpipe and GPUs may round the last bit differently,
# and edge pixels may flip; a broken renderer changes far more than this.
ATOL = 2
MAX_FLIPPED_FRACTION = 0.002


@pytest.mark.parametrize("name", SCENES)
def test_example_scene_matches_golden(name, renderer, request, tmp_path):
    file = name if "." in name else f"{name}.toml"       # a USD stage by its suffix
    name = name.split(".")[0]
    scene = load_scene(scene_dir() / file)
    frame = renderer.render(scene)
    golden = GOLDEN / f"{name}.png"
    if request.config.getoption("--regen-golden"):
        write_frame(golden, frame.color, frame.depth)
        pytest.skip(f"regenerated {golden}")
    assert golden.exists(), f"no golden picture {golden}; run pytest --regen-golden"
    rendered_path = tmp_path / f"{name}.png"
    write_frame(rendered_path, frame.color, frame.depth)
    rendered = np.round(read_image(rendered_path)[0] * 255).astype(int)
    expected = np.round(read_image(golden)[0] * 255).astype(int)
    assert rendered.shape == expected.shape
    diff = np.abs(rendered - expected).max(axis=-1)
    flipped = (diff > ATOL).mean()
    if flipped > MAX_FLIPPED_FRACTION:
        FAILURES.mkdir(exist_ok=True)
        write_frame(FAILURES / f"{name}.png", frame.color, frame.depth)
        amplified = np.repeat(np.minimum(diff * 16, 255)[..., None] / 255.0, 4, axis=-1)
        write_frame(FAILURES / f"{name}.diff.png", amplified, frame.depth)
    assert flipped <= MAX_FLIPPED_FRACTION, (
        f"{flipped:.2%} of pixels differ by more than {ATOL}/255 from {golden}; see {FAILURES}")

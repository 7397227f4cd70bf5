"""Frames bit for bit: every example scene and every catalogue shape renders exactly the
frame recorded in tests/golden/frame_hashes.json (colour, depth, ids, normals), on the GL
renderer the record was made on. A change that adds a feature leaves the frames of scenes
that do not use it alone; one that changes a picture on purpose rewrites the record
(``pytest --regen-golden``) and says why in its commit."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from support.hashes import frame_hashes

pytestmark = pytest.mark.gl

RECORD = Path(__file__).parent / "golden" / "frame_hashes.json"


def test_every_frame_is_the_recorded_one(renderer, request):
    now = frame_hashes(renderer.ctx)
    if request.config.getoption("--regen-golden"):
        RECORD.write_text(json.dumps({"renderer": renderer.gl_renderer, "hashes": now}, indent=1, sort_keys=True)
                          + "\n")
        pytest.skip(f"rewrote {RECORD}")
    record = json.loads(RECORD.read_text())
    if record["renderer"] != renderer.gl_renderer:
        pytest.skip(f"the hashes were recorded on {record['renderer']}; this context is {renderer.gl_renderer} "
                    "(another rasteriser rounds differently)")
    changed = sorted(k for k in record["hashes"] if now.get(k) != record["hashes"][k])
    assert not changed and set(now) == set(record["hashes"]), (
        f"{len(changed)} frames changed: {changed[:8]}; new: {sorted(set(now) - set(record['hashes']))}")

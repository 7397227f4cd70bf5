"""What a linked program's assembled source declares (the storage limits' tests)."""

from __future__ import annotations

import re


def storage_blocks(stage_source: str) -> set[int]:
    """The distinct storage-buffer binding points a stage's assembled source declares."""
    code = re.sub(r"//[^\n]*", "", stage_source)
    return {int(b) for b in re.findall(r"binding\s*=\s*(\d+)\s*\)\s*(?:\w+\s+)*buffer\b", code)}

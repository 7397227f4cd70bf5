"""The cost of each shading feature: scenes/paper_fig5.toml with its
shading features switched on one by one, benchmarked side by side in one run.

    python docs/shading_cost.py         # writes docs/tables/shading_cost.md

Each variant is written to a temporary scene file and timed by
`gpuobjects bench --json` in its own process (512 x 512, median of 20 frames
after 3 warm-up frames), with Mesa's shader cache off so that the time to
the first frame includes compiling every variant.
"""

from __future__ import annotations

import io
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import measured
from gpuobjects.resources import scene_dir

VARIANTS = {
    "Blinn-Phong only, background colour": dict(reflect=False, refract=False, env=False),
    "+ environment background": dict(reflect=False, refract=False, env=True),
    "+ mirror reflection": dict(reflect=True, refract=False, env=True),
    "+ refraction (paper_fig5.toml)": dict(reflect=True, refract=True, env=True),
}


def variant_text(text: str, reflect: bool, refract: bool, env: bool) -> str:
    env_dir = (scene_dir() / "env").as_posix()
    text = text.replace('file = "env/', f'file = "{env_dir}/')
    if not reflect:
        text = re.sub(r"^reflect = .*$", "", text, flags=re.M)
    if not refract:
        text = re.sub(r"^(refract|ior) = .*$", "", text, flags=re.M)
    if not env:
        text = re.sub(r"^file = .*$", "color = [0.55, 0.65, 0.8]", text, flags=re.M)
    return text


def bench(path: Path) -> dict:
    env = {**os.environ, "MESA_SHADER_CACHE_DISABLE": "true"}
    out = subprocess.run([sys.executable, "-m", "gpuobjects", "bench", str(path), "--width", "512", "--height", "512",
                          "--frames", "20", "--warmup", "3", "--json"], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


def main() -> None:
    text = (scene_dir() / "paper_fig5.toml").read_text()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, flags in VARIANTS.items():
            path = Path(tmp) / "variant.toml"
            path.write_text(variant_text(text, **flags))
            rows.append((name, bench(path)))
    base = rows[0][1]["median_ms"]
    out = io.StringIO()
    out.write(" ".join(__doc__.split("\n\n", 2)[2].split()) + "\n\n")
    out.write("| shading | programs | first frame (ms) | frame (ms) | fps | frame time / first row |\n")
    out.write("|---|---|---|---|---|---|\n")
    for name, r in rows:
        out.write(f"| {name} | {r['programs']} | {r['first_frame_ms']:.0f} | {r['median_ms']:.2f} | {r['fps']:.1f} | "
                  f"{r['median_ms'] / base:.2f} |\n")
    measured.write("shading_cost", "The cost of each shading feature", rows[0][1]["renderer"], out.getvalue(),
                   timed=True)


if __name__ == "__main__":
    main()

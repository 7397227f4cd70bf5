"""Write the shipped environment, ``scenes/env/studio.exr``.

The image is generated, not downloaded: :func:`gpuobjects.environment.studio`
samples an analytic studio (graded sky, two soft boxes, a warm horizon and a
checkered floor) at texel centres, stored as half-float EXR (zip).

    python scenes/env/make_studio.py [--width 512] [--height 256]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from gpuobjects.environment import studio
from gpuobjects.images import write_environment


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1024)
    parser.add_argument("--height", type=int, default=512)
    parser.add_argument("-o", "--output", default=str(Path(__file__).with_name("studio.exr")))
    args = parser.parse_args()
    path = write_environment(args.output, studio(args.width, args.height))
    print(f"wrote {path} ({args.width}x{args.height})")


if __name__ == "__main__":
    main()

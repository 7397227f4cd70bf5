"""What the table-writing scripts under docs/ share: each writes its table as
a Markdown file under docs/tables/, headed by the command that produced it,
the date and the GL_RENDERER string, written to a temporary name and renamed
when complete. The files are never edited by hand: rerun the command."""

from __future__ import annotations

import shlex
import sys
from datetime import date
from pathlib import Path

from gpuobjects.outputs import atomic_write

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
TABLES = DOCS / "tables"


def command() -> str:
    """The command line running now, as typed from the repository root."""
    script = Path(sys.argv[0]).resolve()
    try:
        shown = script.relative_to(ROOT).as_posix()
    except ValueError:
        shown = script.name
    return shlex.join(["python", shown, *sys.argv[1:]])


def header(gl_renderer: str) -> str:
    return (f"Written by `{command()}` on {date.today()}; GL_RENDERER: {gl_renderer}. "
            "Not edited by hand: rerun the command to refresh it.")


def write(name: str, title: str, gl_renderer: str, body: str) -> Path:
    """Write ``docs/tables/NAME.md``: a title, the header, then ``body``
    (what the script measured: a short description and the table)."""
    text = f"# {title}\n\n{header(gl_renderer)}\n\n{body.rstrip()}\n"
    TABLES.mkdir(exist_ok=True)
    path = TABLES / f"{name}.md"
    atomic_write(path, text.encode())
    print(text)
    print(f"wrote {path.relative_to(ROOT)}", file=sys.stderr)
    return path

"""What the table-writing scripts under docs/ share: each writes its table as
a Markdown file under docs/tables/, headed by the command that produced it,
the date and the GL_RENDERER string, written to a temporary name and renamed
when complete. The files are never edited by hand: rerun the command."""

from __future__ import annotations

import os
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


STARTED_LOAD = os.getloadavg()[0]
"""The machine's 1-minute load average when the script started (timings: see :func:`load_note`)."""


def header(gl_renderer: str) -> str:
    return (f"Written by `{command()}` on {date.today()}; GL_RENDERER: {gl_renderer}. "
            "Not edited by hand: rerun the command to refresh it.")


def load_note() -> str:
    """For timed tables: how busy the machine was, so a reader can judge the times."""
    return (f"The machine ({os.cpu_count()} cores) had a 1-minute load average of {STARTED_LOAD:.1f} when "
            f"the run started and {os.getloadavg()[0]:.1f} when it ended.")


def write(name: str, title: str, gl_renderer: str, body: str, timed: bool = False) -> Path:
    """Write ``docs/tables/NAME.md``: a title, the header, then ``body``
    (what the script measured: a short description and the table); a
    ``timed`` table also says how busy the machine was."""
    head = header(gl_renderer) + (" " + load_note() if timed else "")
    text = f"# {title}\n\n{head}\n\n{body.rstrip()}\n"
    TABLES.mkdir(exist_ok=True)
    path = TABLES / f"{name}.md"
    atomic_write(path, text.encode())
    print(text)
    print(f"wrote {path.relative_to(ROOT)}", file=sys.stderr)
    return path

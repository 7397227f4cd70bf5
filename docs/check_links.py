"""Check that every relative link and image in README.md and docs/**/*.md
resolves: the file exists, and a `#fragment` names a heading of the page it
points to (GitHub's anchors: lower case, punctuation dropped, spaces to
hyphens). Also that the README stays a front page of at most 250 lines.

    python docs/check_links.py          # exit 1 and one line per broken link

Pages another change is writing may be named in PENDING: links to them are
reported, not failed, while they are missing.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PENDING = {"docs/architecture.md", "docs/adding-a-primitive.md"}
README_MAX_LINES = 250
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^(```|~~~)")


def anchors(path: Path) -> set[str]:
    out, fenced = set(), False
    for line in path.read_text().splitlines():
        if FENCE.match(line):
            fenced = not fenced
        if fenced or not line.startswith("#"):
            continue
        title = line.lstrip("#").strip().lower()
        title = re.sub(r"[^\w\- ]", "", title)
        out.add(title.replace(" ", "-"))
    return out


def links(path: Path):
    fenced = False
    for number, line in enumerate(path.read_text().splitlines(), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        for target in LINK.findall(re.sub(r"`[^`]*`", "", line)):
            yield number, target


def main() -> int:
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    broken, pending = [], []
    for page in pages:
        for number, target in links(page):
            if re.match(r"^[a-z]+:", target):          # http:, https:, mailto:
                continue
            file, _, fragment = target.partition("#")
            dest = (page.parent / file).resolve() if file else page
            where = f"{page.relative_to(ROOT)}:{number}: {target}"
            rel = dest.relative_to(ROOT).as_posix() if dest.is_relative_to(ROOT) else str(dest)
            if not dest.exists():
                (pending if rel in PENDING else broken).append(where)
            elif fragment and dest.suffix == ".md" and fragment not in anchors(dest):
                broken.append(f"{where} (no heading '{fragment}')")
    lines = len((ROOT / "README.md").read_text().splitlines())
    if lines > README_MAX_LINES:
        broken.append(f"README.md: {lines} lines, more than {README_MAX_LINES}")
    for where in pending:
        print(f"pending (written by another change): {where}")
    for where in broken:
        print(f"broken: {where}")
    print(f"{len(pages)} pages checked, {len(broken)} broken, {len(pending)} pending", file=sys.stderr)
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())

"""The teacher's guide's class times in one home: docs/teachers_guide/class_times.csv.

Each row is one part of one page (page, part, minutes as "10" or "10-15"). Every page's "time in class"
table, its total, and the index's "time in class" column (docs/teachers_guide/README.md) are written from
it, so the index cannot disagree with a page again:

    python -m rivernav.guide_times --write    # after editing the CSV: rewrite the tables in the pages
    python -m rivernav.guide_times            # check only (tests/test_guide_times.py runs this)

In a page the table sits between the markers BEGIN and END below; in the index the column is each row's
cell before the answers link.
"""

from __future__ import annotations

import argparse
import csv
import re
from pathlib import Path

from rivernav.errors import RivernavError
from rivernav.resources import kit_root

GUIDE = kit_root() / "docs" / "teachers_guide"
TIMES = "class_times.csv"
BEGIN = "<!-- class-times: generated from class_times.csv by `python -m rivernav.guide_times --write`; edit the CSV -->"
END = "<!-- class-times: end -->"
INDEX = "README.md"
INDEX_COLUMN = -2  # the "time in class" cell: the one before the answers link, in both of the index's tables
_MINUTES = re.compile(r"^(\d+)(?:-(\d+))?$")


def minutes(text: str) -> tuple[int, int]:
    """(low, high) minutes of "10" or "10-15"."""
    match = _MINUTES.match(text.strip())
    if not match:
        raise RivernavError(f"minutes are a whole number or a range such as 10-15, got {text!r} in {TIMES}")
    low = int(match.group(1))
    return low, int(match.group(2) or low)


def load(folder: Path = GUIDE) -> dict[str, list[tuple[str, str]]]:
    """{page: [(part, minutes), ...]} in the CSV's order."""
    pages: dict[str, list[tuple[str, str]]] = {}
    with (folder / TIMES).open(newline="") as fh:
        for row in csv.DictReader(fh):
            minutes(row["minutes"])  # a bad entry fails here, naming itself
            pages.setdefault(row["page"], []).append((row["part"], row["minutes"]))
    return pages


def total(parts: list[tuple[str, str]]) -> str:
    """The page's total: "about N" for one number, "lo-hi" for a range."""
    low = sum(minutes(m)[0] for _, m in parts)
    high = sum(minutes(m)[1] for _, m in parts)
    return f"about {low}" if low == high else f"{low}-{high}"


def table(parts: list[tuple[str, str]]) -> str:
    rows = ["| part | minutes |", "|---|---|", *(f"| {p} | {m} |" for p, m in parts),
            f"| **total** | **{total(parts)}** |"]
    return "\n".join([BEGIN, "", *rows, "", END])  # blank lines: the table is its own Markdown block


def page_text(text: str, parts: list[tuple[str, str]], name: str) -> str:
    """`text` with its generated block replaced by the table of `parts`."""
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    if len(pattern.findall(text)) != 1:
        raise RivernavError(f"{name} needs exactly one class-times block ({BEGIN} ... {END})")
    return pattern.sub(lambda _: table(parts), text)


def index_text(text: str, pages: dict[str, list[tuple[str, str]]]) -> str:
    """The index with each listed page's "time in class" cell set to its total."""
    out = []
    for line in text.splitlines(keepends=True):
        match = re.match(r"^\| `([\w]+)` \|", line)
        if match and match.group(1) in pages:
            cells = line.rstrip("\n").split(" | ")
            cells[INDEX_COLUMN] = f"{total(pages[match.group(1)])} min"
            line = " | ".join(cells) + "\n"
        out.append(line)
    return "".join(out)


def sync(folder: Path = GUIDE, write: bool = False) -> list[str]:
    """The files whose class times differ from the CSV (rewritten when `write`)."""
    pages, stale = load(folder), []
    wanted = {f"{name}.md": (lambda t, p=parts, n=name: page_text(t, p, n)) for name, parts in pages.items()}
    wanted[INDEX] = lambda t: index_text(t, pages)
    for file, render in wanted.items():
        path = folder / file
        if not path.is_file():
            raise RivernavError(f"{TIMES} names a page {file} that is not in {folder}")
        text = path.read_text()
        new = render(text)
        if new != text:
            stale.append(file)
            if write:
                path.write_text(new)
    return stale


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="the teacher's guide's class times, from class_times.csv")
    ap.add_argument("--write", action="store_true", help="rewrite the pages' tables and the index's column")
    args = ap.parse_args(argv)
    stale = sync(write=args.write)
    verb = "rewrote" if args.write else "out of date (run with --write)"
    print(f"{verb}: {', '.join(stale)}" if stale else "every page and the index agree with class_times.csv")
    return 1 if stale and not args.write else 0


if __name__ == "__main__":
    raise SystemExit(main())

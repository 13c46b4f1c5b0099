"""Regenerate the numbers of docs/REPRODUCTION.md and its figures from the committed store.

    python benchmarks/update_reproduction.py   # rewrites the tables block, docs/reproduction/

The block between the markers is exactly what ``tests/test_reproduction.py`` regenerates and
compares, so the document cannot drift from the data.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from robench.report import build_report
from robench.report_render import tables_markdown, write_report_files

ROOT = Path(__file__).resolve().parent.parent
STORE = ROOT / "results" / "reference" / "mini"
DOC = ROOT / "docs" / "REPRODUCTION.md"
BEGIN, END = "<!-- robench-tables:begin -->", "<!-- robench-tables:end -->"


def tables_block() -> str:
    """The tables and statistics of the committed mini store, as embedded in the document."""
    report = build_report(STORE)
    notes = "".join(f"> {n}\n\n" for n in report.notes)
    return notes + tables_markdown(report, with_paper=True, level="###").strip()


def main() -> int:
    text = DOC.read_text()
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.S)
    if not pattern.search(text):
        print(f"{DOC}: markers {BEGIN} … {END} not found", file=sys.stderr)
        return 1
    DOC.write_text(pattern.sub(lambda _: f"{BEGIN}\n{tables_block()}\n{END}", text))
    written = write_report_files(
        build_report(STORE), ROOT / "docs" / "reproduction", with_paper=True
    )
    print(f"updated {DOC} and {len(written)} files in docs/reproduction/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

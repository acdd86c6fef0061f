"""Put the tables of a ``fws bench --json`` document into docs/bench.md.

Run from the repository root after ``make bench``:

    .venv/bin/python benchmarks/bench_docs.py [out/bench.json]

It replaces the block between the ``bench:tables`` markers of docs/bench.md with
:func:`fws_planner.bench.markdown_tables` of the document (every table of the run, the
targets and the ``summary``); the prose around it is written by hand.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fws_planner.bench import markdown_tables, replace_marked_block

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "bench.md"
START, END = "<!-- bench:tables:start -->", "<!-- bench:tables:end -->"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", nargs="?", default=str(ROOT / "out" / "bench.json"))
    args = ap.parse_args(argv)
    doc = json.loads(Path(args.json).read_text())
    if not replace_marked_block(DOC, START, END, markdown_tables(doc)):
        raise SystemExit(f"{DOC}: no {START} / {END} markers")
    print(f"{DOC}: tables of {args.json} written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

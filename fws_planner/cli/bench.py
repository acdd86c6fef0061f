"""``fws bench``: the FW cell tests, a uniform LP grid and OMPL measured side by side.

Prints the tables of :func:`fws_planner.bench.report.format_report` on stdout (progress on
stderr); ``--json FILE`` writes the full tables and the ``summary`` object. The benchmark
library is imported only when the command runs, so that ``fws --help`` stays fast.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fws_planner.cli.output import check_output
from fws_planner.core.files import write_json


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``fws bench`` with the ``fws`` sub-command parsers ``sub``."""
    p = sub.add_parser("bench", help="benchmarks: FW build vs paper test vs LP grid, d* "
                       "throughput, planning vs OMPL, memory")
    p.add_argument("--quick", action="store_true",
                   help="a short run (table1 at depths 6 and 7, the paper test at 7 only, the "
                        "LP grid on a random subset, OMPL limited to 0.3 s); about 2 minutes")
    p.add_argument("--json", type=Path, metavar="FILE",
                   help="write the full tables and the summary as JSON to FILE")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the full (or ``--quick``) benchmark; print the report, write ``--json``."""
    from fws_planner.bench import BenchConfig, format_report, run_benchmarks

    check_output(args.json, "--json")
    cfg = BenchConfig.quick() if args.quick else BenchConfig.full()
    print(f"fws bench: {cfg.name} run (tables {', '.join(cfg.tables)}, depths "
          f"{', '.join(map(str, cfg.depths))})", file=sys.stderr)
    report = run_benchmarks(cfg, progress=True)
    print(format_report(report))
    if args.json:
        write_json(args.json, report.to_dict(), indent=1)
        print(f"wrote {args.json}", file=sys.stderr)
    return 0

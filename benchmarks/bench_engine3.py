"""Depth-8 build time side by side with engine 3 (issue 12: at most 1.5 times engine 3's).

Run: ``.venv/bin/python benchmarks/bench_engine3.py [--rounds N] [--json FILE]``.

Engine 3 is the cell test of commit ``2b5f4d3`` (the last before the tighter test of
engine 4). Its sources are taken from this repository's history (``git archive``) into a
temporary directory; each round then times a depth-8 build of tables 1-3 in a fresh
process for engine 3 and for the working tree in turn (alternating, so a machine that
slows down through the run slows both), CPU time, median of 7 builds after one warm-up,
both in the paper's world (engine 3 had no other; ``ClimberParams.paper_world``).
The ratio is the median over rounds of this tree's time over engine 3's. ``fws bench``
compares against engine 3's times recorded once (:data:`fws_planner.bench.summary.
ENGINE3_BUILD_CPU_DEPTH8`), an estimate on a machine whose speed drifts; this script is
the measurement.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

from fws_planner.bench import machine_info

ROOT = Path(__file__).resolve().parents[1]
ENGINE3 = "2b5f4d3"
TABLES = ("table1", "table2", "table3")

#: One process's timing: argv[1] is the source root to import fws_planner from.
PROBE = r'''
import json, sys, time
sys.path.insert(0, sys.argv[1])
import fws_planner
assert fws_planner.__file__.startswith(sys.argv[1]), fws_planner.__file__
try:
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.params import ClimberParams
    from fws_planner.core.tree import build_force_workspace
except ImportError:  # engine 3's flat layout
    from fws_planner.climber import PlanarClimber
    from fws_planner.params import ClimberParams
    from fws_planner.tree import build_force_workspace
out = {}
for name in sys.argv[2:]:
    params = ClimberParams.from_name(name)
    if hasattr(params, "paper_world"):  # engine 5 on: engine 3's world, the paper's
        params = params.paper_world()
    model = PlanarClimber(params)
    build_force_workspace(model, 8)
    times = []
    for _ in range(7):
        t0 = time.process_time()
        build_force_workspace(model, 8)
        times.append(time.process_time() - t0)
    out[name] = sorted(times)[3]
print(json.dumps(out))
'''


def engine3_sources(into: Path) -> Path:
    """Engine 3's ``fws_planner`` package (and the ``config`` folder its parameter sets
    are read from) from git history, under ``into``."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", ENGINE3, "fws_planner",
                           "config"],
                          capture_output=True, check=True).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    return into


def timed(source: Path) -> dict[str, float]:
    """Median CPU seconds of a depth-8 build per table, in a fresh process."""
    p = subprocess.run([sys.executable, "-c", PROBE, str(source), *TABLES],
                       capture_output=True, text=True, timeout=600)
    if p.returncode:
        raise SystemExit(f"timing {source} failed:\n{p.stderr[-2000:]}")
    return json.loads(p.stdout.splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (default 5)")
    ap.add_argument("--json", type=Path, help="write the measurements here")
    args = ap.parse_args(argv)
    m = machine_info()
    runs: dict[str, list[dict[str, float]]] = {"engine3": [], "head": []}
    with tempfile.TemporaryDirectory() as tmp:
        old = engine3_sources(Path(tmp))
        for k in range(args.rounds):
            runs["engine3"].append(timed(old))
            runs["head"].append(timed(ROOT))
            print(f"round {k + 1}/{args.rounds}: engine 3 {runs['engine3'][-1]}, "
                  f"this tree {runs['head'][-1]}", file=sys.stderr)
    rows = []
    for t in TABLES:
        e3 = statistics.median(r[t] for r in runs["engine3"])
        head = statistics.median(r[t] for r in runs["head"])
        ratios = [h[t] / e[t] for h, e in zip(runs["head"], runs["engine3"])]
        rows.append({"table": t, "engine3_cpu_s": e3, "head_cpu_s": head,
                     "ratio": statistics.median(ratios), "ratio_range": [min(ratios),
                                                                         max(ratios)]})
    print(f"Depth-8 build, CPU s (median of {args.rounds} alternating rounds), "
          f"{m.get('cpu')}, commit {m.get('git')}")
    print("| table | engine 3 | this tree | ratio (median, range over rounds) |")
    print("|---|---|---|---|")
    for r in rows:
        print(f"| {r['table']} | {r['engine3_cpu_s']:.3f} | {r['head_cpu_s']:.3f} | "
              f"{r['ratio']:.2f} ({r['ratio_range'][0]:.2f}-{r['ratio_range'][1]:.2f}) |")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"machine": m, "rows": rows, "runs": runs}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

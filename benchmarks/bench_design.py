"""Benchmark: a 10 x 10 design chart over (a_nd, i_nd), local and on a two-worker LocalCluster.

Run from the repository root:

    .venv/bin/python benchmarks/bench_design.py [--depth 7] [--n 10] [--no-docs]

It times the same sweep (table1 in the paper's world, P = 1, b_nd = 0.5 held, a_nd and
i_nd from 0.3 to 0.75) three ways: the local executor; ``--executor dask`` with its own
LocalCluster (two worker processes, cluster start-up included); and a LocalCluster started
beforehand and reached by its scheduler address (start-up excluded). It checks that the
three give the same points, writes the design charts (docs/figures/design_chart.png for
the feasible fraction, docs/figures/design_chart_reach.png for the vertical reach) and
Figure 9 (docs/figures/fig9_i_nd.png), and replaces the block between the ``bench:design``
markers of docs/design.md with the numbers, the machine and the date.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from fws_planner.bench import machine_info, replace_marked_block
from fws_planner.core.params import ClimberParams
from fws_planner.design.sweep import SweepSpec, parse_vary, run_sweep
from fws_planner.viz import design_figures

#: The repository root (the docs this script updates live there).
ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- bench:design:start -->", "<!-- bench:design:end -->"


def strip(doc: dict) -> list[dict]:
    return [{k: v for k, v in p.items() if k != "seconds"} for p in doc["points"]]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--depth", type=int, default=7)
    ap.add_argument("--n", type=int, default=10, help="values per key (n x n chart)")
    ap.add_argument("--no-docs", action="store_true", help="do not touch docs/")
    args = ap.parse_args(argv)

    from distributed import LocalCluster

    n = args.n
    varies = parse_vary([f"a_nd=0.3:0.75:{n}", f"i_nd=0.3:0.75:{n}"])
    spec = SweepSpec(ClimberParams.from_name("table1").paper_world(), varies, pose=1,
                     depth=args.depth, source="table1")
    tmp = Path(tempfile.mkdtemp(prefix="bench_design_"))
    results = {}
    load0 = os.getloadavg()

    t = time.perf_counter()
    local = run_sweep(spec, tmp / "local.json", executor="local", progress=True)
    results["local"] = time.perf_counter() - t

    t = time.perf_counter()
    own = run_sweep(spec, tmp / "dask_own.json", executor="dask", workers=2, progress=True)
    results["dask_own"] = time.perf_counter() - t

    t = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=40) as cluster:
        results["cluster_start"] = time.perf_counter() - t
        # warm the workers' imports so the timing below is the sweep alone
        from distributed import Client

        with Client(cluster) as c:
            c.run(lambda: __import__("fws_planner.design.sweep"))
        t = time.perf_counter()
        warm = run_sweep(spec, tmp / "dask_warm.json", executor="dask",
                         scheduler=cluster.scheduler_address, progress=True)
        results["dask_warm"] = time.perf_counter() - t
    load1 = os.getloadavg()

    same = strip(local.document) == strip(own.document) == strip(warm.document)
    npts = len(local.document["points"])
    per_worker = sum(p["seconds"] for p in local.document["points"]) / npts
    summary = {
        "date": datetime.date.today().isoformat(),
        "machine": {"nproc": os.cpu_count(), "cpu": machine_info()["cpu"],
                    "python": platform.python_version(),
                    "loadavg_before": [round(x, 2) for x in load0],
                    "loadavg_after": [round(x, 2) for x in load1]},
        "chart": {"keys": ["a_nd", "i_nd"], "n": n, "points": npts, "depth": args.depth,
                  "params": "table1, P = 1, b_nd = 0.5, h = 0, the paper's world"},
        "seconds": {k: round(v, 2) for k, v in results.items()},
        "per_fw": {
            "local": round(results["local"] / npts, 3),
            "dask_own_cluster": round(results["dask_own"] / npts, 3),
            "dask_running_cluster": round(results["dask_warm"] / npts, 3),
            "one_point_in_process": round(per_worker, 3),
            "one_point_on_a_worker": round(
                sum(p["seconds"] for p in warm.document["points"]) / npts, 3),
        },
        "identical_results": same,
    }
    print(json.dumps(summary, indent=1))
    if not same:
        print("ERROR: executors disagree", file=sys.stderr)
        return 1
    if args.no_docs:
        return 0
    figs = ROOT / "docs" / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    design_figures.plot_design_chart(local.document, figs / "design_chart.png",
                                     measure="feasible_fraction")
    design_figures.plot_design_chart(local.document, figs / "design_chart_reach.png",
                                     measure="vertical_reach")
    print(f"chart data: {tmp / 'local.json'}")
    for line in design_figures.demo(figs):
        print(line)
    write_docs(summary)
    return 0


def write_docs(s: dict) -> None:
    path = ROOT / "docs" / "design.md"
    m, pf, sec = s["machine"], s["per_fw"], s["seconds"]
    block = "\n".join([
        f"Measured {s['date']} on {m['nproc']} cores ({m['cpu']}, Python {m['python']}; "
        f"load average {m['loadavg_before'][0]} before, {m['loadavg_after'][0]} after: the "
        f"machine was shared), `benchmarks/bench_design.py`: a {s['chart']['n']} x "
        f"{s['chart']['n']} chart over (a_nd, i_nd) = {s['chart']['points']} FWs of "
        f"{s['chart']['params']}, depth {s['chart']['depth']}, each FW built and measured "
        f"in body space.",
        "",
        "| executor | wall time (s) | time per FW (s) |",
        "|---|---|---|",
        f"| local (one process) | {sec['local']} | {pf['local']} |",
        f"| dask, own LocalCluster of 2 workers (start-up included) | {sec['dask_own']} | "
        f"{pf['dask_own_cluster']} |",
        f"| dask, running 2-worker LocalCluster (`--scheduler`) | {sec['dask_warm']} | "
        f"{pf['dask_running_cluster']} |",
        "",
        f"One point (tree + measures) took {pf['one_point_in_process']} s in process and "
        f"{pf['one_point_on_a_worker']} s on a worker of the running cluster. Starting "
        f"the two-worker LocalCluster took {sec['cluster_start']} s. The three runs gave "
        f"identical points (every field but `seconds`): {s['identical_results']}.",
    ])
    if replace_marked_block(path, START, END, block):
        print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())

"""Planning benchmarks (issues 3, 13): a plan on a cached FW, a 2 m climb cold and warm,
and a 3 m climb through 40 holds cold and warm.

Run: ``.venv/bin/python benchmarks/bench_planning.py [--repeats N] [--json FILE] [--docs]``.

* plan: Table 2, depth 7, the FW and its search graph built beforehand (cached); the
  paper-style A -> B pair and random feasible pairs, both weights; median wall time of
  :func:`fws_planner.planning.planner.plan` (target < 20 ms).
* climb: Table 3, 2 m, depth 7: cold = a fresh :class:`~fws_planner.planning.cache.FwCache` (every
  stance FW built, graphs too; target < 5 s), warm = the same cache again (target < 0.5 s).
* holds: Table 3, 3 m through the 40 holds of ``config/holds_example.yaml`` (each with its
  own coefficient), depth 7: cold = a fresh cache (FWs, stance records and edges all made;
  target < 5 s), warm = the same cache again (target < 1 s); with the stance graph's size
  (stances within reach, those looked at, those refined into components) and the FWs built.
  ``--docs`` writes these numbers into docs/planning.md (gaits section).

Every case runs in the source paper's world (``ClimberParams.paper_world``: no solid walls,
no obstacles), the world these numbers have always measured; ``fws bench``'s world section
measures what solid walls and obstacles change.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
from fws_planner.bench import machine_info
from fws_planner.core.robot import FEASIBLE
from fws_planner.exceptions import PlanningError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.gait import climb_through_holds, plan_climb
from fws_planner.planning.graph import components, search_graph
from fws_planner.planning.holds import load_holds
from fws_planner.planning.planner import plan, resolve_body
from fws_planner.viz.plan_figures import DEMO_A, DEMO_B


def machine() -> dict:
    m = machine_info()
    load = m["loadavg_start"] or (float("nan"),) * 3
    return {**m, "load_average_1min": round(load[0], 2)}


def pairs(fw, n: int, seed: int = 1):
    """The A -> B pair plus n random pairs of feasible cell centres in the main component."""
    comp = components(fw)
    a, b = resolve_body(fw, DEMO_A), resolve_body(fw, DEMO_B)
    main = comp[fw.locate(a)]
    cells = np.nonzero((fw.label == FEASIBLE) & (comp == main))[0]
    rng = np.random.default_rng(seed)
    out = [("A->B", a, b)]
    for k in range(n):
        i, j = rng.choice(cells, 2, replace=False)
        out.append((f"random{k}", fw.centres[i], fw.centres[j]))
    return out


def bench_plan(repeats: int, n_random: int) -> dict:
    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2").paper_world()),
                               depth=7)
    t0 = time.perf_counter()
    search_graph(fw)
    components(fw)
    graph_s = time.perf_counter() - t0
    result = {"fw_build_s": fw.stats.seconds, "graph_build_s": graph_s,
              "feasible_cells": int((fw.label == FEASIBLE).sum()),
              "edges": search_graph(fw).number_of_edges()}
    for weight in ("distance", "margin"):
        times, cpu = [], []
        for _name, a, b in pairs(fw, n_random):
            try:
                plan(fw, a, b, weight=weight)  # warm the per-FW helpers once
            except PlanningError:
                continue
            for _ in range(repeats):
                t, c = time.perf_counter(), time.process_time()
                plan(fw, a, b, weight=weight)
                times.append(time.perf_counter() - t)
                cpu.append(time.process_time() - c)
        ab = plan(fw, *pairs(fw, 0)[0][1:], weight=weight)
        result[weight] = {
            "median_ms": 1e3 * statistics.median(times), "p90_ms":
            1e3 * float(np.percentile(times, 90)), "max_ms": 1e3 * max(times),
            "cpu_median_ms": 1e3 * statistics.median(cpu),
            "plans": len(times), "A_B_length_m": ab.length_body,
            "A_B_min_d_star_over_W": ab.min_d_star / 300.0,
        }
    return result


def bench_climb(repeats: int, climb: float = 2.0) -> dict:
    params = ClimberParams.from_name("table3").paper_world()
    cold, warm, cold_cpu, warm_cpu = [], [], [], []
    gait = None
    for _ in range(repeats):
        cache = FwCache(capacity=32)
        t, c = time.perf_counter(), time.process_time()
        gait = plan_climb(params, climb, depth=7, cache=cache)
        cold.append(time.perf_counter() - t)
        cold_cpu.append(time.process_time() - c)
        for _ in range(2):
            t, c = time.perf_counter(), time.process_time()
            plan_climb(params, climb, depth=7, cache=cache)
            warm.append(time.perf_counter() - t)
            warm_cpu.append(time.process_time() - c)
    return {
        "climb_m": climb, "climbed_m": gait.climbed, "stances": len(gait.stances),
        "fw_builds_cold": gait.stats["fw_builds"], "distinct_fws": gait.stats["distinct_fws"],
        "cold_median_s": statistics.median(cold), "cold_max_s": max(cold),
        "warm_median_s": statistics.median(warm), "warm_max_s": max(warm),
        "cold_cpu_median_s": statistics.median(cold_cpu),
        "warm_cpu_median_s": statistics.median(warm_cpu),
        "build_seconds_cold": cache.stats.build_seconds / max(1, cache.stats.builds)
        * gait.stats["fw_builds"],
    }


HOLDS_FILE = Path(__file__).resolve().parents[1] / "config" / "holds_example.yaml"
DOCS = Path(__file__).resolve().parents[1] / "docs" / "planning.md"
DOCS_MARKS = ("<!-- holds-bench:start -->", "<!-- holds-bench:end -->")


def bench_holds(repeats: int, climb: float = 3.0) -> dict:
    """A climb through the holds of ``config/holds_example.yaml``, cold and warm."""
    params = ClimberParams.from_name("table3").paper_world()
    holds = load_holds(HOLDS_FILE)
    cold, warm, cold_cpu, warm_cpu = [], [], [], []
    gait = None
    for _ in range(repeats):
        cache = FwCache(capacity=128)
        t, c = time.perf_counter(), time.process_time()
        gait = climb_through_holds(params, climb, holds, depth=7, cache=cache)
        cold.append(time.perf_counter() - t)
        cold_cpu.append(time.process_time() - c)
        for _ in range(2):
            t, c = time.perf_counter(), time.process_time()
            again = climb_through_holds(params, climb, holds, depth=7, cache=cache)
            warm.append(time.perf_counter() - t)
            warm_cpu.append(time.process_time() - c)
            assert again.to_dict() == gait.to_dict() and again.stats["fw_builds"] == 0
    sg = gait.stats["stance_graph"]
    return {
        "climb_m": climb, "holds": len(holds), "reached": gait.reached,
        "climbed_m": gait.climbed, "transfers": len(gait.transfers),
        "stances_within_reach": sg["stances"], "stances_looked_at": sg["stances_touched"],
        "stances_refined": sg["stances_refined"], "refined_nodes": sg["refined_nodes"],
        "stance_records": sg["records_computed"], "searches": sg["searches"],
        "fw_builds_cold": gait.stats["fw_builds"], "distinct_fws": gait.stats["distinct_fws"],
        "coefficients_used": sorted({s.mu_left for s in gait.stances}
                                    | {s.mu_right for s in gait.stances}),
        "cold_median_s": statistics.median(cold), "cold_max_s": max(cold),
        "warm_median_s": statistics.median(warm), "warm_max_s": max(warm),
        "cold_cpu_median_s": statistics.median(cold_cpu),
        "warm_cpu_median_s": statistics.median(warm_cpu),
    }


def holds_docs(m: dict, h: dict) -> str:
    """The docs block of the holds benchmark."""
    return (
        f"Measured by `benchmarks/bench_planning.py` ({m['nproc']} x {m['cpu']}, Python "
        f"{m['python']}, {m['date']}, load average {m['load_average_1min']}): a "
        f"{h['climb_m']:g} m climb of Table 3 through the {h['holds']} holds of "
        f"`config/holds_example.yaml`, depth 7, {h['transfers']} transfers on holds of mu "
        f"{', '.join(f'{v:g}' for v in h['coefficients_used'])}:\n\n"
        "| measure | wall (median) | CPU (median) | target |\n|---|---|---|---|\n"
        f"| cold cache ({h['fw_builds_cold']} FWs built) | {h['cold_median_s']:.2f} s (max "
        f"{h['cold_max_s']:.2f}) | {h['cold_cpu_median_s']:.2f} s | < 5 s |\n"
        f"| warm cache | {h['warm_median_s']:.3f} s (max {h['warm_max_s']:.3f}) | "
        f"{h['warm_cpu_median_s']:.3f} s | < 1 s |\n\n"
        f"Stance graph: {h['stances_within_reach']} stances within reach (hold pairs x 2 "
        f"poses), {h['stances_looked_at']} looked at (pointwise records), "
        f"{h['stances_refined']} refined into {h['refined_nodes']} component nodes, in "
        f"{h['searches']} searches.")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20, help="timed plans per pair (default 20)")
    ap.add_argument("--random-pairs", type=int, default=10)
    ap.add_argument("--climb-repeats", type=int, default=3)
    ap.add_argument("--holds-repeats", type=int, default=3)
    ap.add_argument("--json", type=Path, help="also write the numbers as JSON")
    ap.add_argument("--docs", action="store_true",
                    help="write the holds numbers into docs/planning.md")
    args = ap.parse_args(argv)
    m = machine()
    print(f"machine: {m['nproc']} x {m['cpu']}, Python {m['python']}, numpy {m['numpy']}, "
          f"{m['date']}, load average {m['load_average_1min']}")
    p = bench_plan(args.repeats, args.random_pairs)
    c = bench_climb(args.climb_repeats)
    h = bench_holds(args.holds_repeats)
    rows = [
        ("plan, table2 depth 7, cached FW, distance", f"{p['distance']['median_ms']:.1f} ms",
         f"{p['distance']['cpu_median_ms']:.1f} ms", f"p90 {p['distance']['p90_ms']:.1f} ms",
         "< 20 ms"),
        ("plan, table2 depth 7, cached FW, margin", f"{p['margin']['median_ms']:.1f} ms",
         f"{p['margin']['cpu_median_ms']:.1f} ms", f"p90 {p['margin']['p90_ms']:.1f} ms",
         "< 20 ms"),
        ("2 m climb, table3 depth 7, cold cache", f"{c['cold_median_s']:.2f} s",
         f"{c['cold_cpu_median_s']:.2f} s",
         f"max {c['cold_max_s']:.2f} s, {c['fw_builds_cold']} FW builds", "< 5 s"),
        ("2 m climb, table3 depth 7, warm cache", f"{c['warm_median_s']:.3f} s",
         f"{c['warm_cpu_median_s']:.3f} s", f"max {c['warm_max_s']:.3f} s", "< 0.5 s"),
        ("3 m climb, 40 holds, depth 7, cold cache", f"{h['cold_median_s']:.2f} s",
         f"{h['cold_cpu_median_s']:.2f} s",
         f"max {h['cold_max_s']:.2f} s, {h['fw_builds_cold']} FW builds", "< 5 s"),
        ("3 m climb, 40 holds, depth 7, warm cache", f"{h['warm_median_s']:.3f} s",
         f"{h['warm_cpu_median_s']:.3f} s", f"max {h['warm_max_s']:.3f} s", "< 1 s"),
    ]
    w = max(len(r[0]) for r in rows)
    print(f"{'measure'.ljust(w)}  {'wall':>9}  {'cpu':>9}  {'spread':<30} target")
    for r in rows:
        print(f"{r[0].ljust(w)}  {r[1]:>9}  {r[2]:>9}  {r[3]:<30} {r[4]}")
    print("(wall = median wall time; cpu = median CPU time of this process: the two differ "
          "when other processes share the cores)")
    print(f"(FW build {p['fw_build_s'] * 1e3:.0f} ms, search graph {p['graph_build_s'] * 1e3:.0f}"
          f" ms for {p['feasible_cells']} feasible cells / {p['edges']} edges; A->B: distance "
          f"{p['distance']['A_B_length_m']:.2f} m, margin {p['margin']['A_B_length_m']:.2f} m; "
          f"climb: {c['stances']} stances, {c['distinct_fws']} distinct FWs, climbed "
          f"{c['climbed_m']:.2f} m)")
    print(f"(holds: {h['transfers']} transfers, climbed {h['climbed_m']:.2f} m; stance graph "
          f"{h['stances_within_reach']} stances within reach, {h['stances_looked_at']} looked "
          f"at, {h['stances_refined']} refined into {h['refined_nodes']} nodes, "
          f"{h['searches']} searches; {h['fw_builds_cold']} FWs built cold)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"machine": m, "plan": p, "climb": c, "holds": h},
                                        indent=1))
    if args.docs:
        from fws_planner.bench.docs_writer import replace_marked_block

        if not replace_marked_block(DOCS, *DOCS_MARKS, holds_docs(m, h)):
            print(f"no {DOCS_MARKS[0]} block in {DOCS}; not written", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

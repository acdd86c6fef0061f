"""The text report ``fws bench`` prints: one table per benchmark, the targets, the summary."""

from __future__ import annotations

import json
import math

from fws_planner.bench.reference import REFERENCE_FACTOR
from fws_planner.bench.results import BenchReport, find_row, jsonable
from fws_planner.bench.tables import format_table, outcome_counts
from fws_planner.bench.world_tables import world_section


def _build_section(rep: BenchReport) -> list[str]:
    rows = []
    for r in rep.build:
        d = find_row(rep.build, r.table, r.depth, "default")
        ratio = r.seconds / d.seconds if d is not None and d.seconds > 0 else None
        cpu_ratio = r.cpu_seconds / d.cpu_seconds if d is not None and d.cpu_seconds > 0 \
            else None
        rows.append([r.table, r.depth, r.method, r.seconds, r.cpu_seconds, r.repeats, ratio,
                     cpu_ratio, r.d_star_evaluations, r.cells, r.misclassified_area,
                     r.unresolved_area, r.uniform_mixed_area, r.decidable_mixed_area,
                     r.coverage, r.coverage_bound, r.coverage_bound_points,
                     r.false_feasible_cells,
                     r.extrapolated_from, r.label_disagreements])
    return [
        "\n1. FW build: wall time (median of repeats); accuracy against a reference grid "
        f"{REFERENCE_FACTOR}x finer than the finest cells (areas in rad^2 of the "
        f"{(2 * math.pi) ** 2:.1f} rad^2 C-space)",
        format_table(
            ["table", "depth", "method", "wall s", "cpu s", "reps", "x default (wall)",
             "x default (cpu)", "d* evals", "cells", "misclassified", "unresolved",
             "decidable mixed", "decidable (dense)", "coverage", "coverage bound",
             "bound (ref points)",
             "false-feasible cells", "extrapolated from N points", "LP/vec disagree"], rows),
        "   grid_lp: one scipy HiGHS LP per reachable grid point (reach and joint "
        "ranges checked per point first); grid cells are labelled by their centre.\n"
        "   decidable mixed: area of mixed leaves whose reference points all agree; "
        "(dense): whose 17x17 points (faces, corners) all agree: what a sound test could "
        "still decide.\n   coverage: share of the true feasible area in feasible leaves; "
        "bound: what a perfect test would reach on the same leaves (dense check); (ref "
        "points): judged by the reference points only, which also counts leaves with an "
        "infeasible corner between them.",
    ]


def _throughput_section(rep: BenchReport) -> list[str]:
    return [
        "\n2. Per-configuration d* (" + rep.config.throughput_table + ", reachable "
        "configurations)",
        format_table(
            ["route", "configs", "seconds", "configs/s", "x slower than vectorised",
             "max |d* diff| (N)"],
            [[r.route, r.configs, r.seconds, r.configs_per_second, r.slowdown_vs_vectorised,
              r.max_abs_diff] for r in rep.throughput]),
    ]


def _planning_section(rep: BenchReport) -> list[str]:
    pi = rep.plan_info
    return [
        f"\n3. Planning vs OMPL ({pi.get('table')}, FW depth {pi.get('depth')}, "
        f"{pi.get('pair_count')} pairs of which {pi.get('reference_connected_pairs')} "
        f"connected in the reference grid; OMPL RRTConnect, SO2xSO2, motion check every "
        f"{pi.get('motion_resolution_rad', 0):.4f} rad, time limit {pi.get('time_limit')} s; "
        f"paths re-checked every {pi.get('check_step_rad', 0):.4f} rad)",
        f"   FW build {pi.get('fw_build_seconds', 0):.3f} s, search graph "
        f"{pi.get('graph_seconds', 0):.3f} s; endpoints: {pi.get('endpoints')}",
        format_table(
            ["method", "success", "success (connected)", "median s", "median s (solved)",
             "median s cold", "median length (m)", "median min d* (N)",
             "paths w/ d*<=0 samples", "disconnected pairs answered"],
            [[s.method, s.success_rate, s.success_rate_connected, s.median_seconds,
              s.median_seconds_success, s.median_seconds_cold, s.median_length_body,
              s.median_min_d_star, s.paths_with_infeasible_samples,
              outcome_counts(s.disconnected) or "-"] for s in rep.plan_summary]),
        "   per pair (reference-connected, solved): margin cost / the dense grid's least "
        "cost, min d* / the dense grid's maximin",
        format_table(
            ["pair", "fw_margin cost ratio", "fw_bottleneck min d* / maximin",
             "fw_bottleneck min d* (N)", "ompl min d* (N)", "certified (fw)"],
            _pair_quality(rep)),
    ]


def _pair_quality(rep: BenchReport) -> list[list]:
    by = {(r.pair, r.method): r for r in rep.pairs}
    out = []
    for k in sorted({r.pair for r in rep.pairs}):
        m, b, o = by.get((k, "fw_margin")), by.get((k, "fw_bottleneck")), by.get(
            (k, "ompl_rrtconnect"))
        if m is None or not m.reference_connected:
            continue
        ratio = (m.margin_cost / m.reference_margin_cost if m.success and m.margin_cost
                 and m.reference_margin_cost else None)
        wide = (b.min_d_star / b.reference_maximin if b is not None and b.success
                and b.reference_maximin else None)
        cert = all(bool(r.certified) for r in rep.pairs
                   if r.pair == k and r.method.startswith("fw_") and r.success)
        out.append([k, ratio, wide, b.min_d_star if b is not None else None,
                    o.min_d_star if o is not None and o.success else None, cert])
    return out


def _paths_section(rep: BenchReport) -> list[str]:
    if not rep.paths:
        return []
    pi = rep.paths_info or {}
    return [
        f"\n5. Table 2 A {tuple(pi.get('a_body', ()))} -> B {tuple(pi.get('b_body', ()))} "
        f"(the paper: {pi.get('paper', {}).get('distance_length_m')} m shortest, about "
        f"{pi.get('paper', {}).get('margin_length_m')} m margin); dense grid 2^"
        f"{pi.get('reference_level')}: least margin cost {pi.get('reference_margin_cost', 0):.1f}"
        f" m, {pi.get('reference_length_body', 0):.3f} m, min d*/W "
        f"{pi.get('reference_min_d_star_over_w', 0):.3f}; maximin d*/W "
        f"{pi.get('reference_maximin_over_w', 0):.3f}",
        format_table(["depth", "weight", "length (m)", "min d*/W", "margin cost (m)",
                      "x grid optimum", "certified", "plan s (cached)"],
                     [[r.depth, r.weight, r.length_body, r.min_d_star_over_w, r.margin_cost,
                       r.cost_ratio, r.certified, r.seconds] for r in rep.paths]),
    ]


def _brackets_section(rep: BenchReport) -> list[str]:
    if not rep.brackets:
        return []
    return [
        "\n6. Design areas with bounds (body space, elbow down, raster L/150): proven "
        "feasible, unresolved, truth on the same raster",
        format_table(["table", "depth", "feasible cm^2", "unresolved cm^2",
                      "unresolved / feasible", "truth cm^2", "truth in bracket"],
                     [[b.table, b.depth, b.feasible_area * 1e4, b.unresolved_area * 1e4,
                       b.bracket_ratio, b.true_area * 1e4, b.inside] for b in rep.brackets]),
    ]


def _memory_section(rep: BenchReport) -> list[str]:
    if not rep.memory:
        return []
    return [
        "\n4. Memory of an FW with its search graph (fresh subprocess)",
        format_table(
            ["table", "depth", "leaves", "graph nodes", "graph edges", "retained MB",
             "tracemalloc peak MB", "RSS growth MB", "process peak RSS MB"],
            [[r.table, r.depth, r.leaves, r.graph_nodes, r.graph_edges, r.fw_mb, r.peak_mb,
              r.rss_growth_mb, r.peak_rss_mb] for r in rep.memory]),
    ]


def format_report(rep: BenchReport) -> str:
    """The tables ``fws bench`` prints.

    Parameters
    ----------
    rep : BenchReport
        A run.

    Returns
    -------
    str
        A header line, one table per benchmark, the targets and the ``summary`` JSON.
    """
    m = rep.machine
    parts = [f"fws bench ({rep.config.name}): {m['nproc']} cores, {m['cpu']}, {m['date']}, "
             f"python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}; "
             f"run took {rep.seconds:.0f} s"]
    parts += _build_section(rep)
    parts += _throughput_section(rep)
    parts += _planning_section(rep)
    parts += _memory_section(rep)
    parts += _paths_section(rep)
    parts += _brackets_section(rep)
    parts += world_section(rep.world)
    parts.append("\nTargets")
    parts.append(format_table(["target", "wanted", "measured", "met"],
                              [[t.name, t.target, t.measured, t.met] for t in rep.targets]))
    parts.append("\nsummary: " + json.dumps(jsonable(rep.summary)))
    return "\n".join(parts)

"""The text report ``fws bench`` prints: one table per benchmark, the targets, the summary."""

from __future__ import annotations

import json
import math

from fws_planner.bench.reference import REFERENCE_FACTOR
from fws_planner.bench.results import BenchReport, find_row, jsonable
from fws_planner.bench.tables import format_table, outcome_counts


def _build_section(rep: BenchReport) -> list[str]:
    rows = []
    for r in rep.build:
        d = find_row(rep.build, r.table, r.depth, "default")
        ratio = r.seconds / d.seconds if d is not None and d.seconds > 0 else None
        cpu_ratio = r.cpu_seconds / d.cpu_seconds if d is not None and d.cpu_seconds > 0 \
            else None
        rows.append([r.table, r.depth, r.method, r.seconds, r.cpu_seconds, r.repeats, ratio,
                     cpu_ratio, r.d_star_evaluations, r.cells, r.misclassified_area,
                     r.unresolved_area, r.uniform_mixed_area, r.false_feasible_cells,
                     r.extrapolated_from, r.label_disagreements])
    return [
        "\n1. FW build: wall time (median of repeats); accuracy against a reference grid "
        f"{REFERENCE_FACTOR}x finer than the finest cells (areas in rad^2 of the "
        f"{(2 * math.pi) ** 2:.1f} rad^2 C-space)",
        format_table(
            ["table", "depth", "method", "wall s", "cpu s", "reps", "x default (wall)",
             "x default (cpu)", "d* evals", "cells", "misclassified", "unresolved",
             "decidable mixed", "false-feasible cells", "extrapolated from N points",
             "LP/vec disagree"], rows),
        "   grid_lp: one scipy HiGHS LP per reachable grid point (reach and joint "
        "ranges checked per point first); grid cells are labelled by their centre.\n"
        "   decidable mixed: area of mixed leaves whose reference points all agree "
        "(a tighter cell test could have labelled them).",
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
    parts.append("\nTargets")
    parts.append(format_table(["target", "wanted", "measured", "met"],
                              [[t.name, t.target, t.measured, t.met] for t in rep.targets]))
    parts.append("\nsummary: " + json.dumps(jsonable(rep.summary)))
    return "\n".join(parts)

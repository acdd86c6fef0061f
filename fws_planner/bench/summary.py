"""The ``summary`` object of a run and the targets of issues 6 and 12 beside what it
measured."""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from fws_planner.bench.config import BenchConfig
from fws_planner.bench.results import (
    BracketRow,
    BuildRow,
    MemoryRow,
    PairResult,
    PathRow,
    PlanSummary,
    Target,
    find_row,
)
from fws_planner.bench.world_tables import world_summary, world_targets

if TYPE_CHECKING:
    from fws_planner.bench.world import WorldResult

#: Coverage of the true feasible area wanted per depth (issue 12).
COVERAGE_TARGETS = {6: 0.75, 7: 0.90, 8: 0.94}
#: Engine 3 (commit 2b5f4d3, before issue 12) at depth 7: mixed area a sound test could
#: decide (rad^2, dense per-leaf check) per table, and the default build's CPU time at
#: depth 8 (s; benchmarks/bench_engine3.py on the 2-core AMD EPYC, 2026-12-18: medians of
#: 7 rounds alternating with engine 4, which took 0.85-1.05 times as long there). A shared
#: machine's speed drifts by a quarter through a day: the side-by-side script measures,
#: this comparison estimates.
ENGINE3_DECIDABLE_DEPTH7 = {"table1": 1.446, "table2": 1.465, "table3": 1.079}
ENGINE3_BUILD_CPU_DEPTH8 = {"table1": 0.226, "table2": 0.211, "table3": 0.200}


def _build_ratios(cfg: BenchConfig, build: Sequence[BuildRow], depth: int
                  ) -> tuple[dict[str, list[float]], int]:
    """Per table at ``depth``: wall and CPU time of grid_lp and paper over default, and the
    default test's false-feasible cells summed over the tables."""
    ratios: dict[str, list[float]] = {"lp": [], "lp_cpu": [], "paper": [], "paper_cpu": []}
    false_feas = 0
    for t in cfg.tables:
        d = find_row(build, t, depth, "default")
        if d is None:
            continue
        false_feas += d.false_feasible_cells
        for key, method in (("lp", "grid_lp"), ("paper", "paper")):
            r = find_row(build, t, depth, method)
            if r is not None:
                ratios[key].append(r.seconds / d.seconds)
                ratios[key + "_cpu"].append(r.cpu_seconds / d.cpu_seconds)
    return ratios, false_feas


def _min_or_none(xs: Sequence[float]) -> float | None:
    return min(xs) if xs else None


def summarise(cfg: BenchConfig, build: Sequence[BuildRow], plan: Sequence[PlanSummary],
              memory: Sequence[MemoryRow], pairs: Sequence[PairResult] = (),
              paths: Sequence[PathRow] = (),
              brackets: Sequence[BracketRow] = (),
              world: WorldResult | None = None) -> dict[str, Any]:
    """The ``summary`` object at the deepest depth covered (worst case over tables).

    Returns
    -------
    dict
        Speed-ups (wall and CPU time ratios, the smallest over the tables), false-feasible
        cells of the default test, success rates, the largest retained FW size (MB); per
        depth the worst coverage and decidable mixed area; path quality against the dense
        grid; the design brackets; the world benchmark's keys
        (:func:`~fws_planner.bench.world_tables.world_summary`).
    """
    depth = cfg.deepest
    ratios, false_feas = _build_ratios(cfg, build, depth)
    by = {p.method: p for p in plan}
    fw_ok = by.get("fw_distance")
    om = by.get("ompl_rrtconnect")
    mem = [m.fw_mb for m in memory if m.depth == depth]
    return {
        "depth": depth,
        "speedup_vs_grid_lp": _min_or_none(ratios["lp"]),
        "speedup_vs_paper": _min_or_none(ratios["paper"]),
        "false_feasible_default": false_feas,
        "fw_success_rate": fw_ok.success_rate if fw_ok else None,
        "ompl_success_rate": om.success_rate if om else None,
        "fw_mb": max(mem) if mem else None,
        "tables": list(cfg.tables),
        "planning_depth": cfg.planning_depth,
        "speedup_vs_grid_lp_cpu": _min_or_none(ratios["lp_cpu"]),
        "speedup_vs_paper_cpu": _min_or_none(ratios["paper_cpu"]),
        "false_feasible_default_all_depths": sum(
            r.false_feasible_cells for r in build if r.method == "default"),
        **_label_summary(cfg, build),
        **_path_summary(pairs, paths, cfg.planning_depth),
        **_bracket_summary(brackets),
        **world_summary(world),
    }


def _per_depth(cfg: BenchConfig, build: Sequence[BuildRow], key: str, pick) -> dict[int, Any]:
    out = {}
    for d in cfg.depths:
        vals = [getattr(r, key) for r in build if r.method == "default" and r.depth == d
                and getattr(r, key) is not None]
        if vals:
            out[d] = pick(vals)
    return out


def _label_summary(cfg: BenchConfig, build: Sequence[BuildRow]) -> dict[str, Any]:
    """Per depth, the worst over the tables: coverage, its bound, decidable mixed area
    (dense check and reference points), default build time."""
    return {
        "coverage_by_depth": _per_depth(cfg, build, "coverage", min),
        "coverage_bound_by_depth": _per_depth(cfg, build, "coverage_bound", min),
        "coverage_bound_points_by_depth": _per_depth(cfg, build, "coverage_bound_points", min),
        "decidable_mixed_area_by_depth": _per_depth(cfg, build, "decidable_mixed_area", max),
        "uniform_mixed_area_by_depth": _per_depth(cfg, build, "uniform_mixed_area", max),
        "build_seconds_by_depth": _per_depth(cfg, build, "seconds", max),
    }


def _ratios(pairs: Sequence[PairResult], method: str, value: str, ref: str) -> list[float]:
    out = []
    for r in pairs:
        a, b = getattr(r, value), getattr(r, ref)
        if r.method == method and r.success and a is not None and b:
            out.append(a / b)
    return out


def _path_summary(pairs: Sequence[PairResult], paths: Sequence[PathRow],
                  depth: int) -> dict[str, Any]:
    """Path quality: certified FW paths, margin cost against the dense optimum, bottleneck
    against OMPL and the dense maximin, the A -> B cost ratio."""
    fw = [r for r in pairs if r.method.startswith("fw_") and r.success]
    cost = _ratios(pairs, "fw_margin", "margin_cost", "reference_margin_cost")
    widest = _ratios(pairs, "fw_bottleneck", "min_d_star", "reference_maximin")
    by = {(r.pair, r.method): r for r in pairs}
    vs = _versus(by, [k for (k, m), r in by.items() if m == "ompl_rrtconnect" and r.success],
                 "fw_bottleneck", "ompl_rrtconnect")
    ab = [p for p in paths if p.weight == "margin" and p.cost_ratio is not None]
    at = [p for p in ab if p.depth == depth] or ab[-1:]
    return {
        "fw_certified_rate": (sum(bool(r.certified) for r in fw) / len(fw)) if fw else None,
        "margin_cost_ratio_max": max(cost) if cost else None,
        "margin_cost_ratio_median": statistics.median(cost) if cost else None,
        "ab_margin_cost_ratio": at[0].cost_ratio if at else None,
        "bottleneck_vs_ompl": vs,
        "bottleneck_vs_maximin_min": min(widest) if widest else None,
    }


def _bracket_summary(brackets: Sequence[BracketRow]) -> dict[str, Any]:
    by_depth: dict[int, float] = {}
    for b in brackets:
        by_depth[b.depth] = max(by_depth.get(b.depth, 0.0), b.bracket_ratio)
    return {"bracket_ratio_by_depth": by_depth,
            "brackets_hold_truth": all(b.inside for b in brackets) if brackets else None}


def _versus(by: dict[tuple[int, str], PairResult], pairs: Sequence[int], method: str,
            other: str) -> dict[str, int]:
    """How ``method``'s min d* compares with ``other``'s on ``pairs`` (both solved)."""
    from fws_planner.planning.route import BOTTLENECK_SLACK

    out = {"larger": 0, "tied": 0, "within_slack": 0, "smaller": 0}
    for k in pairs:
        a, b = by.get((k, method)), by[(k, other)]
        if a is None or not a.success:
            continue
        tol = 1e-6 * max(1.0, abs(b.min_d_star))
        key = ("larger" if a.min_d_star > b.min_d_star + tol else
               "tied" if a.min_d_star >= b.min_d_star - tol else
               "within_slack" if a.min_d_star >= (1 - BOTTLENECK_SLACK) * b.min_d_star
               else "smaller")
        out[key] += 1
    return out


def targets(cfg: BenchConfig, summary: dict[str, Any], pairs: Sequence[PairResult],
            build: Sequence[BuildRow] = ()) -> list[Target]:
    """The issues' targets beside the values measured (``summary`` of :func:`summarise`)."""
    depth = summary["depth"]
    at = f" (at depth {depth})" if depth != 8 else ""
    out = []
    for key, want in (("speedup_vs_grid_lp", 20), ("speedup_vs_paper", 50)):
        x, c = summary[key], summary[key + "_cpu"]
        text = f"{x:.0f}x wall, {c:.0f}x cpu{at} (worst table)" if x else "n/a"
        out.append(Target(key, f">= {want}x at depth 8", text, None if x is None else x >= want))
    n = summary["false_feasible_default_all_depths"]
    out.append(Target("false_feasible_default", "0 cells", f"{n} cells (all depths)", n == 0))
    by: dict[tuple[int, str], PairResult] = {(r.pair, r.method): r for r in pairs}
    solved = [k for (k, m), r in by.items() if m == "ompl_rrtconnect" and r.success]
    if any(m == "ompl_rrtconnect" for _, m in by):
        fw_too = [k for k in solved if by[(k, "fw_distance")].success]
        out.append(Target("fw_solves_what_ompl_solves", "every pair OMPL solves",
                          f"{len(fw_too)} of {len(solved)}", len(fw_too) == len(solved)))
        out.append(_compare_min_d(by, solved, "ompl_rrtconnect",
                                  "margin_weight_larger_min_d_star_than_ompl"))
    both = [k for (k, m), r in by.items() if m == "fw_distance" and r.success]
    if both:
        out.append(_compare_min_d(by, both, "fw_distance",
                                  "margin_weight_larger_min_d_star_than_distance"))
    mb = summary["fw_mb"]
    out.append(Target("fw_mb", "< 20 MB at depth 8",
                      f"{mb:.2f} MB{at}" if mb is not None else "n/a",
                      None if mb is None else mb < 20))
    return (out + label_targets(summary, build) + quality_targets(summary)
            + world_targets(summary))


def label_targets(summary: dict[str, Any], build: Sequence[BuildRow]) -> list[Target]:
    """Issue 12, item 1: coverage per depth, decidable mixed area at depth 7 against engine
    3's, the depth-8 build time against engine 3's (recorded on this machine)."""
    out = []
    for d, want in COVERAGE_TARGETS.items():
        cov = summary["coverage_by_depth"].get(d)
        if cov is not None:
            bound = summary["coverage_bound_by_depth"].get(d)
            loose = summary.get("coverage_bound_points_by_depth", {}).get(d)
            loose_text = "" if loose is None else \
                f"; judged by reference points only: {loose:.3f}"
            out.append(Target(f"coverage_depth_{d}", f">= {want:.2f} (worst table)",
                              f"{cov:.3f} (a perfect test on these leaves: {bound:.3f}"
                              f"{loose_text})", cov >= want))
    rows = {r.table: r for r in build if r.method == "default" and r.depth == 7}
    known = [t for t in rows if t in ENGINE3_DECIDABLE_DEPTH7]
    if known:
        text = ", ".join(f"{t} {rows[t].decidable_mixed_area:.3f}" for t in known)
        out.append(Target("decidable_mixed_depth_7", "<= 1/4 of engine 3's (rad^2, dense)",
                          f"{text} (engine 3: " + ", ".join(
                              f"{ENGINE3_DECIDABLE_DEPTH7[t]:.3f}" for t in known) + ")",
                          all(rows[t].decidable_mixed_area <= ENGINE3_DECIDABLE_DEPTH7[t] / 4
                              for t in known)))
    rows8 = {r.table: r for r in build if r.method == "default" and r.depth == 8}
    known = [t for t in rows8 if t in ENGINE3_BUILD_CPU_DEPTH8]
    if known:
        worst = max(rows8[t].cpu_seconds / ENGINE3_BUILD_CPU_DEPTH8[t] for t in known)
        out.append(Target("build_time_depth_8", "<= 1.5x engine 3's (cpu, recorded)",
                          f"{worst:.2f}x (worst table, against times recorded once: an "
                          "estimate; benchmarks/bench_engine3.py measures side by side)",
                          worst <= 1.5))
    return out


def quality_targets(summary: dict[str, Any]) -> list[Target]:
    """Issue 12, items 3-6: certified paths, the margin cost against the dense optimum, the
    bottleneck against OMPL and the dense maximin, the design brackets at depth 8."""
    out = []
    rate = summary.get("fw_certified_rate")
    if rate is not None:
        out.append(Target("fw_paths_certified", "every FW path", f"{rate:.3f} of the paths",
                          rate == 1.0))
    worst, ab = summary.get("margin_cost_ratio_max"), summary.get("ab_margin_cost_ratio")
    if worst is not None or ab is not None:
        text = (f"A -> B {ab:.3f}, " if ab is not None else "") + (
            f"random pairs worst {worst:.3f}" if worst is not None else "")
        out.append(Target("margin_cost_vs_grid_optimum", "<= 1.10x", text,
                          all(x <= 1.10 for x in (worst, ab) if x is not None)))
    vs = summary.get("bottleneck_vs_ompl")
    if vs and sum(vs.values()):
        below = vs["smaller"] + vs.get("within_slack", 0)
        out.append(Target("bottleneck_min_d_star_vs_ompl", ">= OMPL's on every pair both solve",
                          f"larger {vs['larger']}, tied {vs['tied']}, smaller {below} (of which "
                          f"{vs.get('within_slack', 0)} within the weight's own 1 % slack)",
                          below == 0))
    wm = summary.get("bottleneck_vs_maximin_min")
    if wm is not None:
        out.append(Target("bottleneck_vs_grid_maximin", ">= 0.97x", f"{wm:.3f}x (worst pair)",
                          wm >= 0.97))
    br = summary.get("bracket_ratio_by_depth", {}).get(8)
    if br is not None:
        out.append(Target("design_bracket_depth_8", "<= 0.12 of the feasible area",
                          f"{br:.3f} (worst table; truth inside every bracket: "
                          f"{summary.get('brackets_hold_truth')})", br <= 0.12))
    return out


def _compare_min_d(by: dict[tuple[int, str], PairResult], pairs: Sequence[int], other: str,
                   name: str) -> Target:
    """Margin-weight path against ``other`` on ``pairs``: larger, tied, smaller minimum d*.

    A tie is expected where the start or goal itself has the smallest d* of the path."""
    larger = tied = smaller = 0
    for k in pairs:
        a, b = by[(k, "fw_margin")], by[(k, other)]
        if not a.success:
            smaller += 1
            continue
        tol = 1e-6 * max(1.0, abs(b.min_d_star))
        if a.min_d_star > b.min_d_star + tol:
            larger += 1
        elif a.min_d_star >= b.min_d_star - tol:
            tied += 1
        else:
            smaller += 1
    return Target(name, f"margin weight: min d* >= {other}'s, larger where not "
                  "endpoint-limited",
                  f"larger {larger}, tied {tied}, smaller {smaller} of {len(pairs)}",
                  smaller == 0 and larger > 0 if pairs else None)

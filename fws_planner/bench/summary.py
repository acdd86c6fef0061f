"""The ``summary`` object of a run and the targets of issue 6 beside what it measured."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from fws_planner.bench.config import BenchConfig
from fws_planner.bench.results import (
    BuildRow,
    MemoryRow,
    PairResult,
    PlanSummary,
    Target,
    find_row,
)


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
              memory: Sequence[MemoryRow]) -> dict[str, Any]:
    """The ``summary`` object at the deepest depth covered (worst case over tables).

    Returns
    -------
    dict
        Speed-ups (wall and CPU time ratios, the smallest over the tables), false-feasible
        cells of the default test, success rates, the largest retained FW size (MB).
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
    }


def targets(cfg: BenchConfig, summary: dict[str, Any], pairs: Sequence[PairResult]
            ) -> list[Target]:
    """The issue's targets beside the values measured (``summary`` of :func:`summarise`)."""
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

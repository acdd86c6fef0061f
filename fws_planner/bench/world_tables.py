"""The world benchmark (:mod:`fws_planner.bench.world`) in the report: its ``summary`` keys,
its targets (issue 18), its text section and its markdown tables.

Examples
--------
>>> world_summary(None)
{}
>>> world_targets({})
[]
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from fws_planner.bench.results import Target
from fws_planner.bench.tables import format_table, markdown_table
from fws_planner.bench.world import WorldResult

#: Issue 18: the worst coverage of the six (table, pose) FWs with solid walls, and the
#: largest build-time ratio with walls and obstacles against the paper's world.
WORLD_COVERAGE_TARGET = 0.90
WORLD_COST_TARGET = 1.3


def _key(r: Any) -> str:
    return f"{r.table}/pose{r.pose}"


def world_summary(world: WorldResult | None) -> dict[str, Any]:
    """The world benchmark's ``summary`` keys (empty without one).

    Returns
    -------
    dict
        ``world_depth``; ``world_coverage_min`` and ``world_coverage_bound_min`` (the worst
        of the solid-wall FWs), ``world_coverage`` per table/pose, the same with the
        example obstacles (``world_obstacles_coverage_min``); ``world_wrong_labels`` (leaves
        labelled against a reference point, both ways, every FW); ``world_cost_ratio`` (the
        largest ratio of median CPU times with walls and obstacles over the paper's world)
        and ``world_cost_ratio_solid_max`` (walls only); ``solid_removed_share`` per
        table/pose; ``ab_solid_refused`` (no A -> B path with solid walls).
    """
    if world is None:
        return {}
    solid = [r for r in world.coverage if r.world == "solid"]
    obst = [r for r in world.coverage if r.world != "solid"]
    cov = [r.coverage for r in solid if r.coverage is not None]
    bound = [r.coverage_bound for r in solid if r.coverage_bound is not None]
    ocov = [r.coverage for r in obst if r.coverage is not None]
    cost = [c.ratio_median for c in world.cost if c.world != "solid"]
    cost_solid = [c.ratio_median for c in world.cost if c.world == "solid"]
    ab = [p for p in world.paths if p.world == "solid"]
    return {
        "world_depth": world.depth,
        "world_coverage_min": min(cov) if cov else None,
        "world_coverage_bound_min": min(bound) if bound else None,
        "world_coverage": {_key(r): r.coverage for r in solid},
        "world_obstacles_coverage_min": min(ocov) if ocov else None,
        "world_wrong_labels": sum(r.false_feasible_cells + r.false_infeasible_cells
                                  for r in world.coverage),
        "world_cost_ratio": max(cost) if cost else None,
        "world_cost_ratio_solid_max": max(cost_solid) if cost_solid else None,
        "solid_removed_share": {_key(r): r.removed_share for r in world.removed
                                if r.world == "solid"},
        "ab_solid_refused": all(p.outcome != "path" for p in ab) if ab else None,
    }


def world_targets(summary: dict[str, Any]) -> list[Target]:
    """Issue 18's targets beside the values measured (none without a world benchmark); at
    a depth other than 8 (``--quick``) ``met`` is None for the coverage and the cost."""
    if "world_depth" not in summary:
        return []
    d = summary["world_depth"]
    # the targets are at depth 8; at another depth the rows say what was measured
    at8 = (lambda ok: ok) if d == 8 else (lambda ok: None)
    out = []
    cov = summary.get("world_coverage_min")
    if cov is not None:
        bound = summary.get("world_coverage_bound_min")
        obst = summary.get("world_obstacles_coverage_min")
        extra = "" if obst is None else f"; table2 with the example obstacles: {obst:.3f}"
        per = {k: v for k, v in summary.get("world_coverage", {}).items() if v is not None}
        worst = min(per, key=per.get) if per else "-"
        out.append(Target(f"world_coverage_depth_{d}",
                          f">= {WORLD_COVERAGE_TARGET:.2f} at depth 8 with solid walls (worst "
                          "table/pose)",
                          f"{cov:.3f}, {worst} (a perfect test on these leaves: {bound:.3f}"
                          f"{extra})",
                          at8(cov >= WORLD_COVERAGE_TARGET)))
    n = summary.get("world_wrong_labels")
    out.append(Target("world_wrong_labels", "0 leaves (either way, every world FW)",
                      f"{n} leaves", n == 0))
    ratio = summary.get("world_cost_ratio")
    if ratio is not None:
        solid = summary.get("world_cost_ratio_solid_max")
        out.append(Target("world_cost_ratio", f"<= {WORLD_COST_TARGET}x the paper world's "
                          "build (table2, walls + 2 obstacles, depth 8)",
                          f"{ratio:.2f}x (median CPU time; walls only, worst table: "
                          f"{solid:.2f}x; depth {d})", at8(ratio <= WORLD_COST_TARGET)))
    return out


# --------------------------------------------------------------------------- tables
def _coverage_rows(rows: Sequence[dict[str, Any]]) -> list[list[Any]]:
    return [[r["table"], r["pose"], r["world"], r["leaves"], r["mixed_leaves"],
             r["true_area"], r["coverage"], r["coverage_bound"],
             f"{r['false_feasible_cells']} / {r['false_infeasible_cells']}",
             r["unresolved_area"], r["decidable_mixed_area"], r["missed_wall"],
             r["missed_obstacle"], r["missed_force_only"]] for r in rows]


_COVERAGE_HEAD = ["table", "pose", "world", "leaves", "mixed", "true feasible rad^2",
                  "coverage", "bound", "wrong leaves (feas / infeas)", "unresolved rad^2",
                  "decidable mixed rad^2", "missed: wall", "missed: obstacle",
                  "missed: force only"]
_REMOVED_HEAD = ["table", "pose", "world", "paper feasible rad^2", "world feasible rad^2",
                 "removed", "left wall", "right wall", "obstacles"]
_COST_HEAD = ["table", "pose", "world", "rounds", "paper cpu s (min / median)",
              "world cpu s (min / median)", "x paper (median)", "x paper (min)",
              "leaves paper / world"]
_PATH_HEAD = ["world", "pose", "weight", "outcome", "body travel m", "min d*/W",
              "certified", "at A", "at B"]


def _removed_rows(rows: Sequence[dict[str, Any]]) -> list[list[Any]]:
    return [[r["table"], r["pose"], r["world"], r["paper_area"], r["world_area"],
             r["removed_share"], r["left_wall_share"], r["right_wall_share"],
             r["obstacle_share"]] for r in rows]


def _cost_rows(rows: Sequence[dict[str, Any]]) -> list[list[Any]]:
    return [[r["table"], r["pose"], r["world"], r["rounds"],
             f"{r['paper_cpu_min']:.3f} / {r['paper_cpu_median']:.3f}",
             f"{r['world_cpu_min']:.3f} / {r['world_cpu_median']:.3f}", r["ratio_median"],
             r["ratio_min"], f"{r['paper_leaves']} / {r['world_leaves']}"] for r in rows]


def _path_rows(rows: Sequence[dict[str, Any]]) -> list[list[Any]]:
    return [[r["world"], r["pose"], r["weight"],
             r["outcome"] if r["outcome"] == "path" else f"{r['outcome']}: {r['message']}",
             r["length_body"], r["min_d_star_over_w"], r["certified"], r["a_limit"],
             r["b_limit"]] for r in rows]


def world_markdown(doc: dict[str, Any]) -> list[str]:
    """Markdown tables of the ``world`` object of a ``--json`` document: coverage,
    removed shares, build cost, A -> B (none without it)."""
    if not doc:
        return []
    return [markdown_table(_COVERAGE_HEAD, _coverage_rows(doc["coverage"])),
            markdown_table(_REMOVED_HEAD, _removed_rows(doc["removed"])),
            markdown_table(_COST_HEAD, _cost_rows(doc["cost"])),
            markdown_table(_PATH_HEAD, _path_rows(doc["paths"]))]


def world_section(world: WorldResult | None) -> list[str]:
    """The text section of ``fws bench`` (none without a world benchmark)."""
    if world is None:
        return []
    doc = world.to_dict()
    return [
        f"\n7. The robot in its world (issue 18), depth {world.depth}: coverage with solid "
        "walls (and Table 2 with the example obstacles) against a dense reference "
        f"({doc['reference_per_axis']} points per axis; statics from the paper-world "
        "model, geometry from the joints' x and shapely)",
        format_table(_COVERAGE_HEAD, _coverage_rows(doc["coverage"])),
        "   missed: shares of the true feasible area in mixed leaves whose dense check meets "
        "a wall / an obstacle / only force limits.",
        "\n   The paper's feasible configurations (statics only) a world removes",
        format_table(_REMOVED_HEAD, _removed_rows(doc["removed"])),
        f"\n   Build cost against the paper's world (process CPU time, {world.cost[0].rounds}"
        " alternating rounds)" if world.cost else "",
        format_table(_COST_HEAD, _cost_rows(doc["cost"])),
        "\n   Table 2 A -> B in both worlds (limb 1 elbow down)",
        format_table(_PATH_HEAD, _path_rows(doc["paths"])),
    ]

"""Benchmark 3, planning: the FW planner (distance, margin and bottleneck weights, cached FW
and from a cold start) against OMPL's RRTConnect on random start/goal pairs, some of them
with no feasible connection in the reference grid; every returned path is re-checked by
:func:`fws_planner.bench.pathcheck.measure_path` and measured under the margin weight
against the dense grid's optimum and maximin (:mod:`fws_planner.bench.optimum`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from fws_planner.bench.config import BenchConfig, model_of
from fws_planner.bench.ompl_baseline import ompl_available, ompl_rrtconnect
from fws_planner.bench.optimum import References, margin_cost
from fws_planner.bench.pathcheck import measure_path
from fws_planner.bench.reference import (
    Reference,
    grid_keys,
    reference_components,
    reference_grid,
)
from fws_planner.bench.results import PairResult, PlanSummary
from fws_planner.bench.timing import median_or_none
from fws_planner.core import margin
from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import PlanningError

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber

#: The FW planner's weights, in the order they run.
FW_WEIGHTS = ("distance", "margin", "bottleneck")
#: Returned paths are re-checked this many times per finest cell side.
CHECKS_PER_SIDE = 8


@dataclass(frozen=True)
class Pair:
    """A start/goal pair (rad); ``kind`` is ``random`` or ``different_components``."""

    start: np.ndarray
    goal: np.ndarray
    reference_connected: bool
    kind: str


def choose_pairs(model: PlanarClimber, ref: Reference, count: int, disconnected: int,
                 rng: np.random.Generator) -> list[Pair]:
    """Random start/goal pairs among feasible configurations.

    Endpoints are uniform in C-space among the feasible configurations (reachable, inside
    the joint ranges, d* > 0), whether or not they lie in a feasible leaf of the FW (the
    planner attaches a start in a mixed leaf to a nearby feasible one). A sample whose
    reference grid cell is infeasible (it lies within a reference cell of an obstacle
    boundary) is skipped, so every endpoint has a reference component.

    Parameters
    ----------
    model : PlanarClimber
        The model.
    ref : Reference
        Reference grid whose components (:func:`reference_components`) decide
        connectedness.
    count : int
        Pairs wanted.
    disconnected : int
        Pairs drawn from different reference components (no feasible connection); the
        rest uniformly at random (they may happen to be disconnected too:
        ``reference_connected`` says).
    rng : numpy.random.Generator
        Every random choice.

    Returns
    -------
    list of Pair
        In random order; empty if fewer than two endpoints were found.
    """
    comp_grid = reference_components(model, ref)
    cand = model.lower + rng.random((200_000, model.dim)) * (model.upper - model.lower)
    cand = cand[margin.feasible(model, cand)]
    comp = comp_grid[grid_keys(model, cand, ref.per_axis)]
    keep = comp >= 0  # a sample whose reference cell is infeasible: skip it
    cand, comp = cand[keep], comp[keep]
    if cand.shape[0] < 2:
        return []
    pairs: list[Pair] = []
    labels = np.unique(comp)
    n_disc = min(disconnected, count) if labels.size > 1 else 0
    for _ in range(n_disc):
        ca, cb = rng.choice(labels, size=2, replace=False)
        ia = rng.choice(np.nonzero(comp == ca)[0])
        ib = rng.choice(np.nonzero(comp == cb)[0])
        pairs.append(Pair(cand[ia], cand[ib], False, "different_components"))
    while len(pairs) < count:
        ia, ib = rng.choice(cand.shape[0], size=2, replace=False)
        pairs.append(Pair(cand[ia], cand[ib], bool(comp[ia] == comp[ib]), "random"))
    order = rng.permutation(len(pairs))
    return [pairs[i] for i in order]


def bench_planning(cfg: BenchConfig, progress: Callable[[str], None] | None = None,
                   refs: References | None = None
                   ) -> tuple[list[PairResult], list[PlanSummary], dict[str, Any]]:
    """FW planner (distance, margin, bottleneck) against OMPL RRTConnect on ``cfg.pairs``
    pairs.

    Parameters
    ----------
    cfg : BenchConfig
        Table, depth, pairs, OMPL time limit, seed.
    progress : callable, optional
        Called with a short text before each pair.
    refs : References, optional
        The dense grids of the path-quality references (built if not given).

    Returns
    -------
    tuple
        (one :class:`PairResult` per pair and method, one :class:`PlanSummary` per
        method, the ``planning`` header of the JSON document).
    """
    from fws_planner.planning import graph

    depth = cfg.planning_depth
    model = model_of(cfg.plan_table)
    rng = np.random.default_rng(cfg.seed + 2)
    t0 = time.perf_counter()
    fw = build_force_workspace(model, depth=depth)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    graph.search_graph(fw)
    t_graph = time.perf_counter() - t0
    pairs = choose_pairs(model, reference_grid(model, depth), cfg.pairs,
                         cfg.disconnected_pairs, rng)
    side = float(np.min((model.upper - model.lower) / (1 << depth)))
    info = {
        "table": cfg.plan_table, "depth": depth, "pair_count": len(pairs),
        "reference_connected_pairs": int(sum(p.reference_connected for p in pairs)),
        "fw_build_seconds": t_build, "graph_seconds": t_graph,
        "motion_resolution_rad": side, "check_step_rad": side / CHECKS_PER_SIDE,
        "time_limit": cfg.time_limit, "ompl": ompl_available(),
        "endpoints": "uniform random configurations with d* > 0 (in any leaf)",
        "endpoints_in_feasible_leaves": int(sum(
            int(fw.label_at(p.start[None])[0] == FEASIBLE)
            + int(fw.label_at(p.goal[None])[0] == FEASIBLE) for p in pairs)),
    }
    for pr in pairs[:1]:  # warm-up: per-FW structures the planner builds on first use
        for weight in FW_WEIGHTS:
            _plan_or_refusal(fw, pr, weight)
    info["pair_list"] = [
        {"start": p.start.tolist(), "goal": p.goal.tolist(), "kind": p.kind,
         "reference_connected": p.reference_connected} for p in pairs]
    refs = refs if refs is not None else References.build(model, cfg)
    info["reference_levels"] = {"margin_optimum": cfg.optimum_level,
                                "maximin": cfg.maximin_level}
    results: list[PairResult] = []
    for k, pr in enumerate(pairs):
        if progress:
            progress(f"planning pair {k + 1}/{len(pairs)}")
        rows = _pair_results(k, pr, fw, cfg, side, info["ompl"])
        results.extend(refs.annotate(pr, rows) if pr.reference_connected else rows)
    methods = [f"fw_{w}" for w in FW_WEIGHTS] + (["ompl_rrtconnect"] if info["ompl"] else [])
    summaries = [plan_summary(m, [r for r in results if r.method == m]) for m in methods]
    return results, summaries, info


def _plan_or_refusal(fw, pr: Pair, weight: str):
    """``planner.plan`` of the pair: (path, "path"), or (None, the refusal reason)."""
    from fws_planner.planning import planner

    try:
        return planner.plan(fw, pr.start, pr.goal, weight=weight), "path"
    except PlanningError as exc:
        return None, exc.reason


def _pair_results(k: int, pr: Pair, fw, cfg: BenchConfig, side: float,
                  with_ompl: bool) -> list[PairResult]:
    """Every method on pair ``k``: FW distance, FW margin, then OMPL (if available)."""
    model = fw.model
    end_d = float(np.min(margin.evaluate(model, np.stack([pr.start, pr.goal])).d_star))

    step = side / CHECKS_PER_SIDE

    def row(method: str, outcome: str, sec: float, qs: np.ndarray | None,
            cold: float | None = None, claimed: float | None = None,
            certified: bool | None = None) -> PairResult:
        chk = measure_path(model, qs, step) if qs is not None else None
        cost = margin_cost(model, qs, step) if qs is not None else None
        return PairResult(
            k, method, pr.reference_connected, qs is not None, outcome, sec, cold,
            chk.length_body if chk else None, chk.min_d_star if chk else None,
            chk.infeasible_samples if chk else None, claimed,
            0 if qs is None else int(qs.shape[0]), end_d, cost, certified)

    rows = []
    for weight in FW_WEIGHTS:
        t0 = time.perf_counter()
        path, outcome = _plan_or_refusal(fw, pr, weight)
        sec = time.perf_counter() - t0
        cold = _cold_plan_seconds(model, fw.depth, pr, weight) if weight == "distance" else None
        rows.append(row(f"fw_{weight}", outcome, sec, None if path is None else path.qs, cold,
                        None if path is None else float(path.min_d_star),
                        None if path is None else bool(path.certified)))
    if with_ompl:
        ok, status, sec, qs = ompl_rrtconnect(model, pr.start, pr.goal, side, cfg.time_limit,
                                              cfg.seed)
        rows.append(row("ompl_rrtconnect", "path" if ok else status, sec, qs if ok else None))
    return rows


def _cold_plan_seconds(model, depth: int, pr: Pair, weight: str) -> float:
    """FW build + search graph + one query (s), from nothing cached (a fresh FW object)."""
    from fws_planner.planning import graph

    fresh = replace(model)  # a new, equal model: nothing keyed on the old FW applies
    t0 = time.perf_counter()
    fw = build_force_workspace(fresh, depth=depth)
    graph.search_graph(fw)
    _plan_or_refusal(fw, pr, weight)
    return time.perf_counter() - t0


def plan_summary(method: str, rows: list[PairResult]) -> PlanSummary:
    """The :class:`PlanSummary` of one method's rows."""
    conn = [r for r in rows if r.reference_connected]
    ok = [r for r in rows if r.success]
    disc: dict[str, int] = {}
    for r in rows:
        if not r.reference_connected:
            disc[r.outcome] = disc.get(r.outcome, 0) + 1
    return PlanSummary(
        method=method, pairs=len(rows), connected_pairs=len(conn),
        success_rate=len(ok) / len(rows) if rows else None,
        success_rate_connected=(sum(r.success for r in conn) / len(conn)) if conn else None,
        median_seconds=median_or_none([r.seconds for r in rows]),
        median_seconds_success=median_or_none([r.seconds for r in ok]),
        median_seconds_cold=median_or_none([r.seconds_cold for r in rows]),
        median_length_body=median_or_none([r.length_body for r in ok]),
        median_min_d_star=median_or_none([r.min_d_star for r in ok]),
        paths_with_infeasible_samples=sum(1 for r in ok if r.infeasible_samples),
        disconnected=disc,
    )

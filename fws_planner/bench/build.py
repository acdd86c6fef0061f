"""Benchmark 1, the FW build: the default (interval) cell test and the source paper's test
(centre LP + local optimisation) against a uniform grid at the finest resolution of the
same depth (2^depth points per axis, the centres of the finest cells) whose d* comes from
one scipy HiGHS LP per point or from the vectorised closed form. Accuracy is measured
against the reference grid of :mod:`fws_planner.bench.reference`.

Examples
--------
>>> from fws_planner.bench.config import BenchConfig
>>> cfg = BenchConfig(tables=("table1",), depths=(3,), paper_depths=(), repeats=1,
...                   lp_max_points=10)
>>> rows = bench_build("table1", 3, cfg)
>>> [r.method for r in rows]
['default', 'grid_lp', 'grid_vectorised']
>>> rows[0].false_feasible_cells, rows[1].extrapolated_from, rows[1].label_disagreements
(0, 10, 0)
"""

from __future__ import annotations

import numpy as np

from fws_planner.bench.config import BenchConfig, model_of
from fws_planner.bench.reference import (
    Reference,
    grid_accuracy,
    grid_points,
    reference_grid,
    tree_accuracy,
)
from fws_planner.bench.results import BuildRow
from fws_planner.bench.timing import timed
from fws_planner.core import margin
from fws_planner.core.tree import build_force_workspace


def bench_build(table: str, depth: int, cfg: BenchConfig, ref: Reference | None = None,
                rng: np.random.Generator | None = None) -> list[BuildRow]:
    """Default test, paper test, per-point LP grid and vectorised grid at one depth.

    Parameters
    ----------
    table : str
        Parameter set.
    depth : int
        Tree depth; the grids have 2^depth points per axis.
    cfg : BenchConfig
        Repeats, the depths where the paper test runs, the LP grid's subset size.
    ref : Reference, optional
        Reference grid of ``depth`` (built if not given).
    rng : numpy.random.Generator, optional
        Draws the LP grid's subset (default: seeded by ``cfg.seed + depth``).

    Returns
    -------
    list of BuildRow
        ``default``, ``paper`` (where it runs), ``grid_lp``, ``grid_vectorised``.
    """
    model = model_of(table)
    ref = ref if ref is not None else reference_grid(model, depth)
    rng = rng if rng is not None else np.random.default_rng(cfg.seed + depth)
    tests = ["default"] + (["paper"] if cfg.runs_paper(depth) else [])
    rows = [_tree_row(model, table, depth, test, cfg, ref) for test in tests]
    return rows + _grid_rows(model, table, depth, cfg, ref, rng)


def _tree_row(model, table: str, depth: int, test: str, cfg: BenchConfig,
              ref: Reference) -> BuildRow:
    """The FW built by cell test ``test``, timed, and its labels against the reference."""
    reps = cfg.repeats if test == "default" else cfg.slow_repeats
    tm, fw = timed(lambda: build_force_workspace(model, depth=depth, test=test), reps)
    acc = tree_accuracy(fw, ref)
    return BuildRow(table, depth, test, tm.seconds, tm.cpu_seconds, reps,
                    fw.stats.d_star_evaluations, fw.n_leaves, acc.misclassified_area,
                    acc.unresolved_area, acc.false_feasible_cells, acc.uniform_mixed_area,
                    coverage=acc.coverage, coverage_bound=acc.coverage_bound,
                    decidable_mixed_area=acc.decidable_mixed_area,
                    coverage_bound_points=acc.coverage_bound_points)


def _lp_labels(model, points: np.ndarray) -> tuple[np.ndarray, int]:
    """Per point: reach and joint ranges, then (where reachable) one HiGHS LP on
    ``model.lp_rows``; returns the labels and the number of LPs solved."""
    labels = np.empty(points.shape[0], dtype=bool)
    solved = 0
    for k, q in enumerate(points):
        ok = bool(model.reach(q) > 0) and bool(model.joint_ok(q))
        if ok:
            g, r = model.lp_rows(q)
            ok = margin.d_star_highs(g, r) > 0
            solved += 1
        labels[k] = ok
    return labels, solved


def _grid_rows(model, table: str, depth: int, cfg: BenchConfig, ref: Reference,
               rng: np.random.Generator) -> list[BuildRow]:
    """The per-point LP grid (on a random subset if ``cfg.lp_max_points`` is smaller than
    the grid, time scaled linearly) and the vectorised grid, with their accuracy."""
    per_axis = 1 << depth
    grid = grid_points(model, per_axis)
    t_vec, vec_feas = timed(lambda: margin.feasible(model, grid_points(model, per_axis)),
                            cfg.repeats)
    acc = grid_accuracy(model, per_axis, vec_feas, ref)

    n_all = grid.shape[0]
    if cfg.lp_max_points is not None and cfg.lp_max_points < n_all:
        subset = np.sort(rng.choice(n_all, size=cfg.lp_max_points, replace=False))
    else:
        subset = np.arange(n_all)
    t_lp, (lp_labels, solved) = timed(lambda: _lp_labels(model, grid[subset]),
                                      cfg.slow_repeats)
    scale = n_all / subset.size
    extrapolated = subset.size if subset.size < n_all else None
    disagree = int((lp_labels != vec_feas[subset]).sum())
    return [
        BuildRow(table, depth, "grid_lp", t_lp.seconds * scale, t_lp.cpu_seconds * scale,
                 cfg.slow_repeats, round(solved * scale), n_all, acc.misclassified_area,
                 acc.unresolved_area, acc.false_feasible_cells, None, extrapolated, disagree),
        BuildRow(table, depth, "grid_vectorised", t_vec.seconds, t_vec.cpu_seconds,
                 cfg.repeats, n_all, n_all, acc.misclassified_area, acc.unresolved_area,
                 acc.false_feasible_cells),
    ]

"""Benchmark 6, design areas with bounds: the body-space measures of ``fws sweep`` at each
table and depth, with the bracket ``feasible_area_bounds`` = [feasible_area, feasible_area
+ the unresolved area inside the lens] and the truth on the same raster (the raster cells
whose centre is feasible pointwise), which must lie inside it.

Examples
--------
>>> from fws_planner.bench.config import BenchConfig
>>> row = bench_brackets(BenchConfig.tiny())[0]
>>> row.inside, row.feasible_area <= row.true_area <= row.feasible_area + row.unresolved_area
(True, True)
"""

from __future__ import annotations

from fws_planner.bench.config import BenchConfig, model_of
from fws_planner.bench.results import BracketRow
from fws_planner.core.bodyspace import body_map
from fws_planner.core.tree import build_force_workspace
from fws_planner.design.measures import default_resolution, measure, true_feasible_area


def bench_brackets(cfg: BenchConfig) -> list[BracketRow]:
    """Bracket of the feasible body-space area (elbow down) per table and depth of ``cfg``.

    Returns
    -------
    list of BracketRow
        One row per (table, depth).
    """
    rows = []
    for table in cfg.tables:
        model = model_of(table)
        res = default_resolution(model.params)
        for depth in cfg.depths:
            fw = build_force_workspace(model, depth=depth)
            bm = body_map(fw, resolution=res)
            m = measure(fw, resolution=res, bm=bm)
            true_area = true_feasible_area(model, bm)
            lo, hi = m.feasible_area_bounds
            tol = 1e-12
            rows.append(BracketRow(table, depth, lo, hi - lo,
                                   (hi - lo) / lo if lo else float("inf"), true_area,
                                   lo - tol <= true_area <= hi + tol))
    return rows

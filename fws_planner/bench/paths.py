"""Benchmark 5, the paper's pair: Table 2 from A (0.62, 0.60) to B (0.75, -0.10), left
elbow down, planned with every weight at every depth of the run, measured densely and
against the dense grid's optimum (:mod:`fws_planner.bench.optimum`), beside the paper's
0.73 m (shortest path) and about 1.9 m (margin path).

Examples
--------
>>> A_BODY, B_BODY, PAPER["margin_length_m"]
((0.62, 0.6), (0.75, -0.1), 1.9)
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from fws_planner.bench.config import BenchConfig, model_of
from fws_planner.bench.optimum import DenseGrid, margin_cost
from fws_planner.bench.pathcheck import measure_path
from fws_planner.bench.results import PathRow
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import PlanningError

#: The paper's A and B (body positions, m) and its path lengths (m).
A_BODY = (0.62, 0.60)
B_BODY = (0.75, -0.10)
PAPER = {"distance_length_m": 0.73, "margin_length_m": 1.9}
#: Dense checks of a path: 8 per finest cell side of depth 8 (rad).
CHECK_STEP = 2 * np.pi / 256 / 8


def bench_paths(cfg: BenchConfig, dense: DenseGrid | None = None
                ) -> tuple[list[PathRow], dict[str, Any]]:
    """Every weight from A to B on the Table 2 FW at each depth of ``cfg``.

    Parameters
    ----------
    cfg : BenchConfig
        Depths and the reference grid's level.
    dense : DenseGrid, optional
        The Table 2 dense grid (built at ``cfg.optimum_level`` if not given).

    Returns
    -------
    tuple
        (one :class:`PathRow` per depth and weight, the ``paths`` header: the reference
        optimum and maximin, the paper's numbers).
    """
    from fws_planner.planning import planner

    model = model_of("table2")
    dense = dense if dense is not None else DenseGrid(model, cfg.optimum_level)
    a = model.ik_body(np.array(A_BODY), "down")
    b = model.ik_body(np.array(B_BODY), "down")
    opt = dense.margin_optimum(a, b)
    W = model.params.W
    rows, refused = [], []
    for depth in cfg.depths:
        fw = build_force_workspace(model, depth=depth)
        for weight in planner.WEIGHTS:
            try:
                planner.plan(fw, a, b, weight=weight)  # warm: per-FW structures
            except PlanningError as exc:
                refused.append({"depth": depth, "weight": weight, "reason": exc.reason})
                continue
            t0 = time.perf_counter()
            p = planner.plan(fw, a, b, weight=weight)
            sec = time.perf_counter() - t0
            chk = measure_path(model, p.qs, CHECK_STEP)
            cost = margin_cost(model, p.qs, CHECK_STEP)
            rows.append(PathRow(depth, weight, chk.length_body, chk.min_d_star / W, cost,
                                cost / opt.value if weight == "margin" and opt else None,
                                bool(p.fully_certified), sec))
    info = {
        "table": "table2", "a_body": list(A_BODY), "b_body": list(B_BODY), "paper": PAPER,
        "reference_level": cfg.optimum_level,
        "reference_margin_cost": opt.value if opt else None,
        "reference_length_body": opt.length_body if opt else None,
        "reference_min_d_star_over_w": opt.min_d_star / W if opt else None,
        "reference_maximin_over_w": dense.maximin(a, b) / W,
        "refused": refused,
    }
    return rows, info

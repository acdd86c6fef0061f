"""Benchmark 2, per-configuration d*: configurations per second of the vectorised closed
form against one closed-form call, one clarabel LP and one HiGHS LP per configuration.

Examples
--------
>>> from fws_planner.bench.config import BenchConfig
>>> rows = bench_throughput(BenchConfig.tiny())
>>> len(rows), rows[0].slowdown_vs_vectorised, all(r.configs_per_second > 0 for r in rows)
(6, 1.0, True)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.bench.config import BenchConfig, model_of
from fws_planner.bench.results import ThroughputRow
from fws_planner.bench.timing import timed
from fws_planner.core import margin

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber


def reachable_samples(model: PlanarClimber, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` uniformly random configurations (rad) inside the kinematic workspace,
    (count, n)."""
    out: list[np.ndarray] = []
    have = 0
    while have < count:
        q = model.lower + rng.random((max(2 * count, 1024), model.dim)) * (
            model.upper - model.lower)
        q = q[model.reach(q) > 0]
        out.append(q)
        have += q.shape[0]
    return np.concatenate(out)[:count]


def bench_throughput(cfg: BenchConfig) -> list[ThroughputRow]:
    """Configurations per second of the d* routes (reachable configurations of
    ``cfg.throughput_table``).

    The vectorised route evaluates ``cfg.vector_configs`` configurations in one call
    (median of ``cfg.repeats``); the one-by-one routes evaluate the first
    ``cfg.lp_configs`` of them, the LP routes timed end to end (rows from ``lp_rows`` +
    solve) and solve-only.

    Returns
    -------
    list of ThroughputRow
        The vectorised route first, then the one-by-one routes.
    """
    model = model_of(cfg.throughput_table)
    rng = np.random.default_rng(cfg.seed + 1)
    q_vec = reachable_samples(model, cfg.vector_configs, rng)
    t_vec, res = timed(lambda: margin.evaluate(model, q_vec), cfg.repeats)
    rate_vec = q_vec.shape[0] / t_vec.seconds
    q_lp = q_vec[:cfg.lp_configs]
    d_ref = res.d_star[:cfg.lp_configs]
    rows = [ThroughputRow("vectorised closed form (margin.evaluate, one call)",
                          q_vec.shape[0], t_vec.seconds, rate_vec, 1.0, 0.0)]

    def one_by_one(name: str, fn: Callable[[int], float]) -> None:
        t0 = time.perf_counter()
        d = np.array([fn(i) for i in range(q_lp.shape[0])])
        sec = time.perf_counter() - t0
        both = np.isfinite(d) & np.isfinite(d_ref)
        diff = float(np.max(np.abs(d[both] - d_ref[both]))) if both.any() else None
        rate = q_lp.shape[0] / sec
        rows.append(ThroughputRow(name, q_lp.shape[0], sec, rate, rate_vec / rate, diff))

    one_by_one("closed form, one call per config",
               lambda i: float(margin.evaluate(model, q_lp[i][None, :]).d_star[0]))
    one_by_one("clarabel LP per config (lp_rows + solve)",
               lambda i: margin.d_star_clarabel(*model.lp_rows(q_lp[i])))
    one_by_one("HiGHS LP per config (lp_rows + solve)",
               lambda i: margin.d_star_highs(*model.lp_rows(q_lp[i])))
    lp_rows = [model.lp_rows(q) for q in q_lp]
    one_by_one("clarabel LP per config (solve only)",
               lambda i: margin.d_star_clarabel(*lp_rows[i]))
    one_by_one("HiGHS LP per config (solve only)", lambda i: margin.d_star_highs(*lp_rows[i]))
    return rows

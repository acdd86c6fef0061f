"""Benchmarks side by side: the FW cell tests, a uniform grid of LPs, and OMPL, in one run.

Every benchmark is a function that returns frozen result rows (dataclasses with SI units);
:func:`run_benchmarks` runs them all on the same inputs in one process and returns a
:class:`BenchReport`, whose :meth:`~BenchReport.to_dict` is the ``fws bench --json``
document and whose :func:`format_report` is the table printed on stdout.

1. :func:`bench_build` - the FW of a parameter set at one depth, built by the default
   (interval) cell test and by the source paper's test (centre LP + local optimisation),
   against a uniform grid at the finest resolution of the same depth (2^depth points per
   axis, the centres of the finest cells) whose d* comes from one scipy HiGHS LP per point
   or from the vectorised closed form. Accuracy is measured against a reference grid
   ``REFERENCE_FACTOR`` times finer than the finest cells (reference label =
   :func:`fws_planner.core.margin.feasible`): the area whose label disagrees with the reference
   (mixed cells counted apart as unresolved area) and the number of cells labelled
   feasible that contain an infeasible reference point.
2. :func:`bench_throughput` - configurations per second of the vectorised d* against one
   clarabel LP and one HiGHS LP per configuration.
3. :func:`bench_planning` - the FW planner (distance and margin weights, cached FW and
   from a cold start) against OMPL's RRTConnect on random start/goal pairs, some of them
   with no feasible connection; every returned path is re-checked by dense sampling.
4. :func:`bench_memory` - the size of an FW with its search graph, measured in a fresh
   subprocess (tracemalloc: retained and peak; RSS growth).

Wall times are medians of repeats; on a shared machine the ratios measured in one run are
what holds, not the absolute seconds.

Example
-------
>>> cfg = BenchConfig(tables=("table1",), depths=(3,), paper_depths=(), repeats=1,
...                   lp_max_points=10)
>>> rows = bench_build("table1", 3, cfg)
>>> [r.method for r in rows]
['default', 'grid_lp', 'grid_vectorised']
>>> rows[0].false_feasible_cells, rows[1].extrapolated_from, rows[1].label_disagreements
(0, 10, 0)
"""

from __future__ import annotations

import datetime
import gc
import itertools
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from fws_planner.core import margin
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED
from fws_planner.core.tree import build_force_workspace, wrap_into

#: The reference grid has this many points per finest cell and axis.
REFERENCE_FACTOR = 4
#: Reference points evaluated per numpy call (bounds the memory of the closed form).
CHUNK = 1 << 17


# --------------------------------------------------------------------------- configuration
@dataclass(frozen=True)
class BenchConfig:
    """What one benchmark run covers.

    Attributes
    ----------
    tables: parameter sets of the build benchmark.
    depths: tree depths of the build benchmark.
    paper_depths: depths at which the (slow) paper test also runs; None = all ``depths``.
    repeats: repeats of the fast timings (default build, vectorised grid); median taken.
    slow_repeats: repeats of the slow timings (paper test, per-point LP grid).
    lp_max_points: per-point LP grid: at most this many grid points are solved (a random
        subset, time extrapolated linearly to the whole grid); None = every point.
    throughput_table: parameter set of the per-configuration d* benchmark.
    vector_configs: configurations per call of the vectorised route.
    lp_configs: configurations solved one by one by each LP route.
    plan_table: parameter set of the planning benchmark.
    plan_depth: FW depth of the planning benchmark; None = the deepest of ``depths``.
    pairs: start/goal pairs.
    disconnected_pairs: how many of them are drawn from different connected components
        of the reference grid (so that no feasible connection exists).
    time_limit: OMPL time limit per query (s).
    seed: seed of every random choice (numpy and OMPL).
    memory: run the memory benchmark (one subprocess per parameter set).
    """

    tables: tuple[str, ...] = ("table1", "table2", "table3")
    depths: tuple[int, ...] = (6, 7, 8)
    paper_depths: tuple[int, ...] | None = None
    repeats: int = 5
    slow_repeats: int = 1
    lp_max_points: int | None = None
    throughput_table: str = "table2"
    vector_configs: int = 100_000
    lp_configs: int = 300
    plan_table: str = "table2"
    plan_depth: int | None = None
    pairs: int = 20
    disconnected_pairs: int = 5
    time_limit: float = 1.0
    seed: int = 20240607
    memory: bool = True
    name: str = "full"

    @classmethod
    def full(cls) -> BenchConfig:
        """The full run: three tables, depths 6-8, every grid point solved by an LP."""
        return cls()

    @classmethod
    def quick(cls) -> BenchConfig:
        """``fws bench --quick``: table1 at depths 6 and 7, the paper test at 7 only, the
        LP grid on a random subset (extrapolated), OMPL limited to 0.3 s a query."""
        return cls(tables=("table1",), depths=(6, 7), paper_depths=(7,), repeats=3,
                   lp_max_points=1500, lp_configs=200, time_limit=0.3, name="quick")

    @classmethod
    def tiny(cls) -> BenchConfig:
        """Smallest case (tests, doctests): seconds, not minutes."""
        return cls(tables=("table1",), depths=(3,), repeats=1, lp_max_points=40,
                   vector_configs=2000, lp_configs=5, plan_depth=5, pairs=2,
                   disconnected_pairs=1, time_limit=0.05, memory=False, name="tiny")

    @property
    def deepest(self) -> int:
        return max(self.depths)

    @property
    def planning_depth(self) -> int:
        return self.plan_depth if self.plan_depth is not None else self.deepest

    def runs_paper(self, depth: int) -> bool:
        return self.paper_depths is None or depth in self.paper_depths


# --------------------------------------------------------------------------- result rows
@dataclass(frozen=True)
class BuildRow:
    """One method at one (table, depth) of the build benchmark.

    Attributes
    ----------
    table, depth: parameter set and tree depth (finest cells of side 2 pi / 2^depth rad).
    method: ``default``, ``paper``, ``grid_lp`` or ``grid_vectorised``.
    seconds: wall time (s), median of ``repeats`` (for an extrapolated LP grid: the time of
        the subset scaled to the whole grid).
    cpu_seconds: process CPU time (s), same treatment.
    repeats: timed repeats.
    d_star_evaluations: configurations or boxes whose d* was evaluated (LP grid: LPs
        solved, i.e. reachable points; for an extrapolated grid, scaled to the whole grid).
    cells: leaves (tree) or grid cells.
    misclassified_area: C-space area (rad^2) of reference points labelled the wrong way
        (feasible for infeasible or the reverse); mixed leaves excluded.
    unresolved_area: area (rad^2) of reference points in mixed leaves.
    false_feasible_cells: cells labelled feasible containing an infeasible reference point.
    uniform_mixed_area: area (rad^2) of mixed leaves whose reference points all carry one
        label: unresolved area a tighter cell test could have decided (tree methods only).
    extrapolated_from: grid points actually solved when the time was extrapolated, else None.
    label_disagreements: LP grid only: solved points whose label differs from the
        vectorised grid's.
    """

    table: str
    depth: int
    method: str
    seconds: float
    cpu_seconds: float
    repeats: int
    d_star_evaluations: int
    cells: int
    misclassified_area: float
    unresolved_area: float
    false_feasible_cells: int
    uniform_mixed_area: float | None = None
    extrapolated_from: int | None = None
    label_disagreements: int | None = None


@dataclass(frozen=True)
class ThroughputRow:
    """Per-configuration d*: one route.

    Attributes
    ----------
    route: name of the route.
    configs: configurations evaluated.
    seconds: wall time (s) (median of repeats for the vectorised route).
    configs_per_second: configs / seconds.
    slowdown_vs_vectorised: configs_per_second of the vectorised route / this route's.
    max_abs_diff: largest |d* - vectorised d*| (N) over the configurations (finite ones).
    """

    route: str
    configs: int
    seconds: float
    configs_per_second: float
    slowdown_vs_vectorised: float
    max_abs_diff: float | None


@dataclass(frozen=True)
class PairResult:
    """One method on one start/goal pair of the planning benchmark.

    Attributes
    ----------
    pair: index of the pair.
    method: ``fw_distance``, ``fw_margin`` or ``ompl_rrtconnect``.
    reference_connected: start and goal in one connected component of the feasible
        reference grid (4x finer than the FW's finest cells, wrapping at +-pi).
    success: a path was returned.
    outcome: ``path``, or the refusal reason (FW), or OMPL's status (e.g. ``Timeout``).
    seconds: time to the answer (s); FW: with the FW and its search graph cached.
    seconds_cold: FW only: FW build + search graph + query (s).
    length_body: body travel along the path (m), from dense sampling of its segments.
    min_d_star: minimum d* along the path (N), from dense sampling (NaN counts as out of
        reach: -inf).
    infeasible_samples: dense samples with d* <= 0 or out of reach (should be 0).
    claimed_min_d_star: the planner's own claim (FW only).
    waypoints: number of waypoints returned.
    endpoint_d_star: min(d*(start), d*(goal)) (N): no path can have a larger minimum.
    """

    pair: int
    method: str
    reference_connected: bool
    success: bool
    outcome: str
    seconds: float
    seconds_cold: float | None
    length_body: float | None
    min_d_star: float | None
    infeasible_samples: int | None
    claimed_min_d_star: float | None
    waypoints: int
    endpoint_d_star: float


@dataclass(frozen=True)
class PlanSummary:
    """Per method over all pairs of the planning benchmark.

    Attributes
    ----------
    method: as in :class:`PairResult`.
    pairs: pairs tried; connected_pairs: those connected in the reference grid.
    success_rate: paths returned / pairs.
    success_rate_connected: paths returned / connected pairs.
    median_seconds: median time to the answer over all pairs (s).
    median_seconds_success: median over the pairs it solved (s).
    median_seconds_cold: FW only, median cold time (s).
    median_length_body: median body travel over solved pairs (m).
    median_min_d_star: median of the densely checked minimum d* over solved pairs (N).
    paths_with_infeasible_samples: solved pairs whose path has a dense sample with d* <= 0.
    disconnected: how the method answered the pairs with no feasible connection
        (outcome -> count).
    """

    method: str
    pairs: int
    connected_pairs: int
    success_rate: float | None
    success_rate_connected: float | None
    median_seconds: float | None
    median_seconds_success: float | None
    median_seconds_cold: float | None
    median_length_body: float | None
    median_min_d_star: float | None
    paths_with_infeasible_samples: int
    disconnected: dict[str, int]


@dataclass(frozen=True)
class MemoryRow:
    """Size of one FW with its search graph (measured in a fresh subprocess).

    Attributes
    ----------
    table, depth: parameter set and depth.
    leaves, graph_nodes, graph_edges: sizes.
    fw_mb: memory retained by the FW and its search graph after the build (tracemalloc,
        MB = 2^20 bytes), i.e. what a cache holding them costs.
    peak_mb: tracemalloc peak during FW build + graph build (MB).
    rss_growth_mb: resident set size growth over the build (MB; allocator granularity).
    peak_rss_mb: the subprocess's peak resident size, interpreter and imports included (MB).
    """

    table: str
    depth: int
    leaves: int
    graph_nodes: int
    graph_edges: int
    fw_mb: float
    peak_mb: float
    rss_growth_mb: float
    peak_rss_mb: float


@dataclass(frozen=True)
class Target:
    """A target of issue 6 beside what this run measured."""

    name: str
    target: str
    measured: str
    met: bool | None


@dataclass(frozen=True)
class BenchReport:
    """Everything one run measured."""

    config: BenchConfig
    machine: dict[str, Any]
    build: tuple[BuildRow, ...]
    throughput: tuple[ThroughputRow, ...]
    pairs: tuple[PairResult, ...]
    plan_summary: tuple[PlanSummary, ...]
    plan_info: dict[str, Any]
    memory: tuple[MemoryRow, ...]
    targets: tuple[Target, ...]
    summary: dict[str, Any]
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` document: full tables plus ``summary``."""
        return _jsonable({
            "config": asdict(self.config),
            "machine": self.machine,
            "build": [asdict(r) for r in self.build],
            "throughput": [asdict(r) for r in self.throughput],
            "planning": {
                **self.plan_info,
                "summary": [asdict(r) for r in self.plan_summary],
                "pairs": [asdict(r) for r in self.pairs],
            },
            "memory": [asdict(r) for r in self.memory],
            "targets": [asdict(t) for t in self.targets],
            "summary": self.summary,
            "seconds": self.seconds,
        })


def _jsonable(x: Any) -> Any:
    """Plain JSON types; non-finite floats become None."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    return x


# --------------------------------------------------------------------------- helpers
def model_of(table: str, pose: int = 1) -> PlanarClimber:
    """The climber of a named parameter set."""
    return PlanarClimber(ClimberParams.from_name(table), pose=pose)


@dataclass(frozen=True)
class Timing:
    """Median wall time and median process CPU time (s) of some repeats."""

    seconds: float
    cpu_seconds: float


def _timed(fn: Callable[[], Any], repeats: int) -> tuple[Timing, Any]:
    """Medians of ``repeats`` calls (wall and CPU time), and the last call's value. CPU time
    is far less sensitive than wall time to other processes sharing the cores."""
    wall, cpu, out = [], [], None
    for _ in range(max(1, repeats)):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return Timing(statistics.median(wall), statistics.median(cpu)), out


def grid_points(model, per_axis: int) -> np.ndarray:
    """Centres of a uniform grid of ``per_axis`` cells per axis, (per_axis^n, n), row-major
    (the index of a point is its integer coordinates read as digits in base per_axis)."""
    axes = [model.lower[j] + (np.arange(per_axis) + 0.5) * (model.upper[j] - model.lower[j])
            / per_axis for j in range(model.dim)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack(mesh, axis=-1).reshape(-1, model.dim)


def _grid_keys(model, q: np.ndarray, per_axis: int) -> np.ndarray:
    """Row-major index of the grid cell containing each q."""
    idx = np.floor((q - model.lower) / (model.upper - model.lower) * per_axis).astype(np.int64)
    idx = np.clip(idx, 0, per_axis - 1)
    key = np.zeros(q.shape[0], dtype=np.int64)
    for j in range(q.shape[1]):
        key = key * per_axis + idx[:, j]
    return key


def feasible_chunked(model, q: np.ndarray) -> np.ndarray:
    """:func:`margin.feasible` in chunks of :data:`CHUNK` points (bounded memory)."""
    out = np.empty(q.shape[0], dtype=bool)
    for s in range(0, q.shape[0], CHUNK):
        out[s:s + CHUNK] = margin.feasible(model, q[s:s + CHUNK])
    return out


@dataclass(frozen=True)
class Reference:
    """Dense reference labels: points (M, n), feasible (M,), area per point (rad^n)."""

    per_axis: int
    points: np.ndarray
    feasible: np.ndarray
    point_area: float


def reference_grid(model, depth: int, factor: int = REFERENCE_FACTOR) -> Reference:
    """Reference grid ``factor`` times finer than the finest cells of ``depth``."""
    per_axis = factor * (1 << depth)
    pts = grid_points(model, per_axis)
    area = float(np.prod(model.upper - model.lower)) / pts.shape[0]
    return Reference(per_axis, pts, feasible_chunked(model, pts), area)


@dataclass(frozen=True)
class Accuracy:
    misclassified_area: float
    unresolved_area: float
    false_feasible_cells: int
    uniform_mixed_area: float


def _accuracy(cell_of_point: np.ndarray, label_of_cell: np.ndarray, ref: Reference) -> Accuracy:
    lab = label_of_cell[cell_of_point]
    wrong = ((lab == FEASIBLE) & ~ref.feasible) | ((lab == INFEASIBLE) & ref.feasible)
    false_feas = np.unique(cell_of_point[(lab == FEASIBLE) & ~ref.feasible]).size
    mixed = lab == MIXED
    n_cells = label_of_cell.shape[0]
    n_feas = np.bincount(cell_of_point[mixed], weights=ref.feasible[mixed], minlength=n_cells)
    n_all = np.bincount(cell_of_point[mixed], minlength=n_cells)
    uniform = (n_all > 0) & ((n_feas == 0) | (n_feas == n_all))
    return Accuracy(float(wrong.sum()) * ref.point_area,
                    float(mixed.sum()) * ref.point_area, int(false_feas),
                    float(n_all[uniform].sum()) * ref.point_area)


def tree_accuracy(fw, ref: Reference) -> Accuracy:
    """Accuracy of a tree's labels against the reference (see :class:`BuildRow`)."""
    leaf = np.concatenate([fw.locate(ref.points[s:s + CHUNK])
                           for s in range(0, ref.points.shape[0], CHUNK)])
    return _accuracy(leaf, fw.label, ref)


def grid_accuracy(model, per_axis: int, feasible: np.ndarray, ref: Reference) -> Accuracy:
    """Accuracy of grid labels (each grid cell labelled by its centre point)."""
    labels = np.where(feasible, FEASIBLE, INFEASIBLE).astype(np.int8)
    return _accuracy(_grid_keys(model, ref.points, per_axis), labels, ref)


# --------------------------------------------------------------------------- 1. FW build
def bench_build(table: str, depth: int, cfg: BenchConfig, ref: Reference | None = None,
                rng: np.random.Generator | None = None) -> list[BuildRow]:
    """Default test, paper test, per-point LP grid and vectorised grid at one depth."""
    model = model_of(table)
    ref = ref if ref is not None else reference_grid(model, depth)
    rng = rng if rng is not None else np.random.default_rng(cfg.seed + depth)
    rows: list[BuildRow] = []

    for test in ("default", "paper"):
        if test == "paper" and not cfg.runs_paper(depth):
            continue
        reps = cfg.repeats if test == "default" else cfg.slow_repeats
        tm, fw = _timed(lambda t=test: build_force_workspace(model, depth=depth, test=t), reps)
        acc = tree_accuracy(fw, ref)
        rows.append(BuildRow(table, depth, test, tm.seconds, tm.cpu_seconds, reps,
                             fw.stats.d_star_evaluations, fw.n_leaves, acc.misclassified_area,
                             acc.unresolved_area, acc.false_feasible_cells,
                             acc.uniform_mixed_area))

    per_axis = 1 << depth
    grid = grid_points(model, per_axis)
    t_vec, vec_feas = _timed(lambda: margin.feasible(model, grid_points(model, per_axis)),
                               cfg.repeats)
    acc = grid_accuracy(model, per_axis, vec_feas, ref)

    n_all = grid.shape[0]
    if cfg.lp_max_points is not None and cfg.lp_max_points < n_all:
        subset = np.sort(rng.choice(n_all, size=cfg.lp_max_points, replace=False))
    else:
        subset = np.arange(n_all)

    def lp_grid() -> tuple[np.ndarray, int]:
        labels = np.empty(subset.size, dtype=bool)
        solved = 0
        for k, i in enumerate(subset):
            q = grid[i]
            ok = bool(model.reach(q) > 0) and bool(model.joint_ok(q))
            if ok:
                g, r = model.lp_rows(q)
                ok = margin.d_star_highs(g, r) > 0
                solved += 1
            labels[k] = ok
        return labels, solved

    t_lp, (lp_labels, solved) = _timed(lp_grid, cfg.slow_repeats)
    scale = n_all / subset.size
    extrapolated = subset.size if subset.size < n_all else None
    disagree = int((lp_labels != vec_feas[subset]).sum())
    rows.append(BuildRow(table, depth, "grid_lp", t_lp.seconds * scale,
                         t_lp.cpu_seconds * scale, cfg.slow_repeats, round(solved * scale),
                         n_all, acc.misclassified_area, acc.unresolved_area,
                         acc.false_feasible_cells, None, extrapolated, disagree))
    rows.append(BuildRow(table, depth, "grid_vectorised", t_vec.seconds, t_vec.cpu_seconds,
                         cfg.repeats, n_all, n_all, acc.misclassified_area,
                         acc.unresolved_area, acc.false_feasible_cells))
    return rows


# --------------------------------------------------------------------------- 2. throughput
def reachable_samples(model, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` uniformly random configurations inside the kinematic workspace."""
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
    ``cfg.throughput_table``); LP routes timed end to end (rows from ``lp_rows`` + solve)
    and solve-only."""
    model = model_of(cfg.throughput_table)
    rng = np.random.default_rng(cfg.seed + 1)
    q_vec = reachable_samples(model, cfg.vector_configs, rng)
    t_vec, res = _timed(lambda: margin.evaluate(model, q_vec), cfg.repeats)
    sec_vec = t_vec.seconds
    rate_vec = q_vec.shape[0] / sec_vec
    q_lp = q_vec[:cfg.lp_configs]
    d_ref = res.d_star[:cfg.lp_configs]
    rows = [ThroughputRow("vectorised closed form (margin.evaluate, one call)",
                          q_vec.shape[0], sec_vec, rate_vec, 1.0, 0.0)]

    def one_by_one(name: str, fn: Callable[[np.ndarray], float]) -> None:
        t0 = time.perf_counter()
        d = np.array([fn(q) for q in q_lp])
        sec = time.perf_counter() - t0
        both = np.isfinite(d) & np.isfinite(d_ref)
        diff = float(np.max(np.abs(d[both] - d_ref[both]))) if both.any() else None
        rate = q_lp.shape[0] / sec
        rows.append(ThroughputRow(name, q_lp.shape[0], sec, rate, rate_vec / rate, diff))

    one_by_one("closed form, one call per config",
               lambda q: float(margin.evaluate(model, q[None, :]).d_star[0]))
    one_by_one("clarabel LP per config (lp_rows + solve)",
               lambda q: margin.d_star_clarabel(*model.lp_rows(q)))
    one_by_one("HiGHS LP per config (lp_rows + solve)",
               lambda q: margin.d_star_highs(*model.lp_rows(q)))
    lp_rows = [model.lp_rows(q) for q in q_lp]
    it = iter(lp_rows)
    one_by_one("clarabel LP per config (solve only)", lambda q: margin.d_star_clarabel(*next(it)))
    it2 = iter(lp_rows)
    one_by_one("HiGHS LP per config (solve only)", lambda q: margin.d_star_highs(*next(it2)))
    return rows


# --------------------------------------------------------------------------- 3. planning
def periodic_components(mask: np.ndarray, periodic: Sequence[bool]) -> np.ndarray:
    """Connected-component labels (4-connectivity, -1 outside ``mask``) of a boolean grid
    whose periodic axes wrap around.

    >>> m = np.array([[1, 0, 1], [0, 0, 0], [1, 0, 1]], dtype=bool)
    >>> int(periodic_components(m, (True, True)).max()) + 1
    1
    >>> int(periodic_components(m, (False, False)).max()) + 1
    4
    """
    import scipy.ndimage
    import scipy.sparse
    import scipy.sparse.csgraph

    lab, k = scipy.ndimage.label(mask)
    a_list, b_list = [], []
    for ax, per in enumerate(periodic):
        if not per:
            continue
        first = np.take(lab, 0, axis=ax)
        last = np.take(lab, -1, axis=ax)
        both = (first > 0) & (last > 0)
        a_list.append(first[both])
        b_list.append(last[both])
    a = np.concatenate(a_list) if a_list else np.zeros(0, dtype=np.int64)
    b = np.concatenate(b_list) if b_list else np.zeros(0, dtype=np.int64)
    adj = scipy.sparse.coo_matrix((np.ones(a.size), (a, b)), shape=(k + 1, k + 1))
    _n, comp = scipy.sparse.csgraph.connected_components(adj, directed=False)
    _, comp = np.unique(comp[1:], return_inverse=True)
    out = np.full(lab.shape, -1, dtype=np.int64)
    out[lab > 0] = comp[lab[lab > 0] - 1]
    return out


def wrap_delta(model, dq: np.ndarray) -> np.ndarray:
    """Shortest representative of a joint-space difference (periodic axes wrap)."""
    dq = np.array(dq, dtype=float, copy=True)
    span = model.upper - model.lower
    for j, per in enumerate(model.periodic):
        if per:
            dq[..., j] = np.mod(dq[..., j] + 0.5 * span[j], span[j]) - 0.5 * span[j]
    return dq


def densify(model, waypoints: np.ndarray, step: float) -> np.ndarray:
    """Points along the straight joint-space segments between waypoints (shortest way round
    on periodic axes), at most ``step`` (rad) apart on every axis."""
    waypoints = np.asarray(waypoints, dtype=float).reshape(-1, model.dim)
    out = [waypoints[:1]]
    for a, b in itertools.pairwise(waypoints):
        d = wrap_delta(model, b - a)
        k = max(1, math.ceil(float(np.max(np.abs(d))) / step))
        t = (np.arange(1, k + 1) / k)[:, None]
        out.append(a + t * d)
    return wrap_into(model, np.concatenate(out))


@dataclass(frozen=True)
class PathCheck:
    length_body: float
    min_d_star: float
    infeasible_samples: int


def check_path(model, waypoints: np.ndarray, step: float) -> PathCheck:
    """Body travel (m), minimum d* (N) and infeasible samples along a path, by dense
    sampling at ``step`` (rad); out-of-reach samples count as d* = -inf."""
    pts = densify(model, waypoints, step)
    body = model.body_position(pts)
    length = float(np.linalg.norm(np.diff(body, axis=0), axis=-1).sum())
    d = margin.evaluate(model, pts).d_star
    d = np.where(np.isnan(d) | ~model.joint_ok(pts), -np.inf, d)
    return PathCheck(length, float(np.min(d)), int(np.sum(~(d > 0))))


@dataclass(frozen=True)
class Pair:
    start: np.ndarray
    goal: np.ndarray
    reference_connected: bool
    kind: str


def choose_pairs(fw, ref: Reference, count: int, disconnected: int,
                 rng: np.random.Generator) -> list[Pair]:
    """Random start/goal pairs among feasible configurations (reachable, inside the joint
    ranges, d* > 0), uniform in C-space, whether or not they lie in a feasible leaf of ``fw``
    (the planner attaches a start in a mixed leaf to a nearby feasible one). A sample whose
    reference grid cell is infeasible (it lies within a reference cell of an obstacle
    boundary) is skipped, so every endpoint has a reference component. ``disconnected``
    pairs are drawn from different connected components of the reference grid (no feasible
    connection); the rest uniformly at random (they may happen to be disconnected too:
    ``reference_connected`` says)."""
    model = fw.model
    comp_grid = periodic_components(
        ref.feasible.reshape((ref.per_axis,) * model.dim), model.periodic).reshape(-1)
    cand = model.lower + rng.random((200_000, model.dim)) * (model.upper - model.lower)
    cand = cand[margin.feasible(model, cand)]
    comp = comp_grid[_grid_keys(model, cand, ref.per_axis)]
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


_OMPL_SEEDED = False


def ompl_available() -> bool:
    try:
        import importlib

        importlib.import_module("ompl.base")
        importlib.import_module("ompl.geometric")
    except ImportError:
        return False
    return True


def ompl_rrtconnect(model, start: np.ndarray, goal: np.ndarray, resolution: float,
                    time_limit: float, seed: int) -> tuple[bool, str, float, np.ndarray]:
    """One OMPL RRTConnect query in SO2 x SO2 (one SO2 per periodic axis).

    Validity: :func:`margin.feasible` (reach, joint ranges, d* > 0) at the state; motion
    checking: OMPL's discrete motion validator at ``resolution`` (rad, the FW's finest cell
    side). Returns (exact solution found, status, seconds of solve, waypoints (k, n))."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    global _OMPL_SEEDED
    if not _OMPL_SEEDED:
        ou.setLogLevel(ou.LOG_ERROR)
        ou.RNG.setSeed(int(seed))
        _OMPL_SEEDED = True
    if not all(model.periodic):
        raise NotImplementedError("this benchmark's OMPL space assumes periodic axes")
    space = ob.CompoundStateSpace()
    for _ in range(model.dim):
        space.addSubspace(ob.SO2StateSpace(), 1.0)
    # compound distance = sum of the SO2 distances, so this fraction of the extent is a
    # motion step of at most `resolution` on each axis
    space.setLongestValidSegmentFraction(resolution / space.getMaximumExtent())
    ss = og.SimpleSetup(space)
    lower = model.lower

    def valid(state) -> bool:
        q = np.array([state[j].value for j in range(model.dim)])
        q = lower + np.mod(q - lower, 2 * np.pi)
        return bool(margin.feasible(model, q))

    ss.setStateValidityChecker(valid)
    s = space.allocState()
    g = space.allocState()
    for j in range(model.dim):
        s[j].value = float(start[j])
        g[j].value = float(goal[j])
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    t0 = time.perf_counter()
    status = ss.solve(float(time_limit))
    sec = time.perf_counter() - t0
    kind = status.getStatus()
    exact = kind == ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION
    path = np.zeros((0, model.dim))
    if exact:
        states = ss.getSolutionPath().getStates()
        path = np.array([[st[j].value for j in range(model.dim)] for st in states])
    return bool(exact), status.asString(), sec, path


def bench_planning(cfg: BenchConfig, progress: Callable[[str], None] | None = None
                   ) -> tuple[list[PairResult], list[PlanSummary], dict[str, Any]]:
    """FW planner (distance, margin) against OMPL RRTConnect on ``cfg.pairs`` pairs."""
    from fws_planner.exceptions import PlanningError
    from fws_planner.planning import graph, planner

    depth = cfg.planning_depth
    model = model_of(cfg.plan_table)
    rng = np.random.default_rng(cfg.seed + 2)
    t0 = time.perf_counter()
    fw = build_force_workspace(model, depth=depth)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    graph.search_graph(fw)
    t_graph = time.perf_counter() - t0
    ref = reference_grid(model, depth)
    pairs = choose_pairs(fw, ref, cfg.pairs, cfg.disconnected_pairs, rng)
    side = float(np.min((model.upper - model.lower) / (1 << depth)))
    step = side / 8.0
    info = {
        "table": cfg.plan_table, "depth": depth, "pair_count": len(pairs),
        "reference_connected_pairs": int(sum(p.reference_connected for p in pairs)),
        "fw_build_seconds": t_build, "graph_seconds": t_graph,
        "motion_resolution_rad": side, "check_step_rad": step, "time_limit": cfg.time_limit,
        "ompl": ompl_available(),
        "endpoints": "uniform random configurations with d* > 0 (in any leaf)",
        "endpoints_in_feasible_leaves": int(sum(
            int(fw.label_at(p.start[None])[0] == FEASIBLE)
            + int(fw.label_at(p.goal[None])[0] == FEASIBLE) for p in pairs)),
    }
    results: list[PairResult] = []
    for pr in pairs[:1]:  # warm-up: per-FW structures the planner builds on first use
        for weight in ("distance", "margin"):
            try:
                planner.plan(fw, pr.start, pr.goal, weight=weight)
            except PlanningError:
                pass
    info["pair_list"] = [
        {"start": p.start.tolist(), "goal": p.goal.tolist(), "kind": p.kind,
         "reference_connected": p.reference_connected} for p in pairs]
    for k, pr in enumerate(pairs):
        if progress:
            progress(f"planning pair {k + 1}/{len(pairs)}")
        end_d = float(np.min(margin.evaluate(model, np.stack([pr.start, pr.goal])).d_star))

        def record(method: str, ok: bool, outcome: str, sec: float, qs: np.ndarray | None,
                   cold: float | None = None, claimed: float | None = None,
                   k: int = k, pr: Pair = pr, end_d: float = end_d) -> None:
            chk = check_path(model, qs, step) if ok else None
            results.append(PairResult(
                k, method, pr.reference_connected, ok, outcome, sec, cold,
                chk.length_body if chk else None, chk.min_d_star if chk else None,
                chk.infeasible_samples if chk else None, claimed,
                0 if qs is None else int(qs.shape[0]), end_d))

        for weight in ("distance", "margin"):
            t0 = time.perf_counter()
            try:
                path = planner.plan(fw, pr.start, pr.goal, weight=weight)
            except PlanningError as exc:
                path, outcome = None, exc.reason
            sec = time.perf_counter() - t0
            cold = _cold_plan_seconds(model, depth, pr, weight) if weight == "distance" else None
            if path is not None:
                record(f"fw_{weight}", True, "path", sec,
                       np.array([w.q for w in path.waypoints]), cold, float(path.min_d_star))
            else:
                record(f"fw_{weight}", False, outcome, sec, None, cold)
        if info["ompl"]:
            ok, status, sec, qs = ompl_rrtconnect(model, pr.start, pr.goal, side,
                                                  cfg.time_limit, cfg.seed)
            record("ompl_rrtconnect", ok, "path" if ok else status, sec, qs if ok else None)
    methods = ["fw_distance", "fw_margin"] + (["ompl_rrtconnect"] if info["ompl"] else [])
    summaries = [_plan_summary(m, [r for r in results if r.method == m]) for m in methods]
    return results, summaries, info


def _cold_plan_seconds(model, depth: int, pr: Pair, weight: str) -> float:
    """FW build + search graph + one query, from nothing cached (a fresh FW object)."""
    from fws_planner.exceptions import PlanningError
    from fws_planner.planning import graph, planner

    fresh = replace(model)  # a new, equal model: nothing keyed on the old FW applies
    t0 = time.perf_counter()
    fw = build_force_workspace(fresh, depth=depth)
    graph.search_graph(fw)
    try:
        planner.plan(fw, pr.start, pr.goal, weight=weight)
    except PlanningError:
        pass
    return time.perf_counter() - t0


def _median(xs: Sequence[float]) -> float | None:
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def _plan_summary(method: str, rows: list[PairResult]) -> PlanSummary:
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
        median_seconds=_median([r.seconds for r in rows]),
        median_seconds_success=_median([r.seconds for r in ok]),
        median_seconds_cold=_median([r.seconds_cold for r in rows]),
        median_length_body=_median([r.length_body for r in ok]),
        median_min_d_star=_median([r.min_d_star for r in ok]),
        paths_with_infeasible_samples=sum(1 for r in ok if r.infeasible_samples),
        disconnected=disc,
    )


# --------------------------------------------------------------------------- 4. memory
def memory_probe(table: str, depth: int) -> dict[str, Any]:
    """Run in a fresh interpreter (see :func:`bench_memory`): build the FW of ``table`` at
    ``depth`` and its search graph under tracemalloc; sizes in MB."""
    import resource
    import tracemalloc

    import psutil

    from fws_planner.planning import graph

    model = model_of(table)
    graph.search_graph(build_force_workspace(model, depth=2))  # warm lazy imports
    gc.collect()
    proc = psutil.Process()
    rss0 = proc.memory_info().rss
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    fw = build_force_workspace(model, depth=depth)
    g = graph.search_graph(fw)
    fw.locate(fw.centres[:1])  # the point locator, built on first use, is part of it
    gc.collect()
    cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss1 = proc.memory_info().rss
    mb = float(1 << 20)
    maxrss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"table": table, "depth": depth, "leaves": fw.n_leaves,
            "graph_nodes": g.number_of_nodes(), "graph_edges": g.number_of_edges(),
            "fw_mb": (cur - base) / mb, "peak_mb": (peak - base) / mb,
            "rss_growth_mb": (rss1 - rss0) / mb, "peak_rss_mb": maxrss_kb * 1024 / mb}


def bench_memory(table: str, depth: int, timeout: float = 300.0) -> MemoryRow:
    """:func:`memory_probe` in a fresh subprocess (nothing else allocated around it)."""
    code = ("import json, sys; from fws_planner.bench.suite import memory_probe; "
            "print(json.dumps(memory_probe(sys.argv[1], int(sys.argv[2]))))")
    out = subprocess.run([sys.executable, "-c", code, table, str(depth)], capture_output=True,
                         text=True, timeout=timeout, check=True)
    return MemoryRow(**json.loads(out.stdout.strip().splitlines()[-1]))


# --------------------------------------------------------------------------- the run
def machine_info() -> dict[str, Any]:
    """nproc, CPU model, load, versions and the date (UTC)."""
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        nproc = len(os.sched_getaffinity(0))
    except AttributeError:
        nproc = os.cpu_count()
    import scipy

    try:
        here = os.path.dirname(os.path.abspath(__file__))
        commit = subprocess.run(["git", "-C", here, "describe", "--always", "--dirty"],
                                capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return {
        "nproc": nproc, "cpu": cpu, "python": platform.python_version(), "git": commit or None,
        "numpy": np.__version__, "scipy": scipy.__version__,
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "loadavg_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
    }


def _row(rows: Sequence[BuildRow], table: str, depth: int, method: str) -> BuildRow | None:
    for r in rows:
        if (r.table, r.depth, r.method) == (table, depth, method):
            return r
    return None


def summarise(cfg: BenchConfig, build: Sequence[BuildRow], plan: Sequence[PlanSummary],
              memory: Sequence[MemoryRow]) -> dict[str, Any]:
    """The ``summary`` object at the deepest depth covered (worst case over tables)."""
    depth = cfg.deepest
    vs_lp, vs_paper, false_feas, cpu_lp, cpu_paper = [], [], 0, [], []
    for t in cfg.tables:
        d = _row(build, t, depth, "default")
        lp = _row(build, t, depth, "grid_lp")
        pa = _row(build, t, depth, "paper")
        if d is None:
            continue
        false_feas += d.false_feasible_cells
        if lp is not None:
            vs_lp.append(lp.seconds / d.seconds)
            cpu_lp.append(lp.cpu_seconds / d.cpu_seconds)
        if pa is not None:
            vs_paper.append(pa.seconds / d.seconds)
            cpu_paper.append(pa.cpu_seconds / d.cpu_seconds)
    by = {p.method: p for p in plan}
    fw_ok = by.get("fw_distance")
    om = by.get("ompl_rrtconnect")
    mem = [m.fw_mb for m in memory if m.depth == depth]
    return {
        "depth": depth,
        "speedup_vs_grid_lp": min(vs_lp) if vs_lp else None,
        "speedup_vs_paper": min(vs_paper) if vs_paper else None,
        "false_feasible_default": false_feas,
        "fw_success_rate": fw_ok.success_rate if fw_ok else None,
        "ompl_success_rate": om.success_rate if om else None,
        "fw_mb": max(mem) if mem else None,
        "tables": list(cfg.tables),
        "planning_depth": cfg.planning_depth,
        "speedup_vs_grid_lp_cpu": min(cpu_lp) if cpu_lp else None,
        "speedup_vs_paper_cpu": min(cpu_paper) if cpu_paper else None,
        "false_feasible_default_all_depths": sum(
            r.false_feasible_cells for r in build if r.method == "default"),
    }


def targets(cfg: BenchConfig, summary: dict[str, Any], pairs: Sequence[PairResult]
            ) -> list[Target]:
    """The issue's targets beside the measured values."""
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


def run_benchmarks(cfg: BenchConfig, progress: bool = False) -> BenchReport:
    """Run every benchmark of ``cfg`` in this process (memory: in subprocesses)."""
    t_start = time.perf_counter()
    machine = machine_info()
    steps = len(cfg.tables) * len(cfg.depths) + 2
    mem_tables = tuple(dict.fromkeys(cfg.tables + (cfg.plan_table,)))
    steps += len(mem_tables) if cfg.memory else 0
    bar = _bar(steps, progress)

    def note(text: str) -> None:
        if bar is not None:
            bar.set_description(text)

    build: list[BuildRow] = []
    for t in cfg.tables:
        for d in cfg.depths:
            note(f"build {t} depth {d}")
            build.extend(bench_build(t, d, cfg))
            _tick(bar)
    note("per-configuration d*")
    throughput = bench_throughput(cfg)
    _tick(bar)
    note("planning")
    pairs, plan_summary, plan_info = bench_planning(cfg, progress=note)
    _tick(bar)
    memory: list[MemoryRow] = []
    if cfg.memory:
        for t in mem_tables:
            note(f"memory {t} depth {cfg.deepest}")
            memory.append(bench_memory(t, cfg.deepest))
            _tick(bar)
    if bar is not None:
        bar.close()
    summary = summarise(cfg, build, plan_summary, memory)
    machine["loadavg_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    return BenchReport(cfg, machine, tuple(build), tuple(throughput), tuple(pairs),
                       tuple(plan_summary), plan_info, tuple(memory),
                       tuple(targets(cfg, summary, pairs)), summary,
                       time.perf_counter() - t_start)


def _bar(total: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, file=sys.stderr, unit="step", leave=False)


def _tick(bar) -> None:
    if bar is not None:
        bar.update(1)


# --------------------------------------------------------------------------- formatting
def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Fixed-width text table; numbers right-aligned.

    >>> print(format_table(["a", "bb"], [[1, "x"], [22.5, "yy"]]))
       a  bb
    ----  --
       1  x
    22.5  yy
    """
    cells = [[_fmt(v) for v in r] for r in rows]
    width = [max([len(h)] + [len(r[i]) for r in cells]) for i, h in enumerate(headers)]
    num = [all(_is_num(r[i]) for r in rows) and rows for i in range(len(headers))]

    def line(vals: Sequence[str]) -> str:
        return "  ".join(v.rjust(w) if n else v.ljust(w)
                         for v, w, n in zip(vals, width, num)).rstrip()

    out = [line(list(headers)), line(["-" * w for w in width])]
    out.extend(line(r) for r in cells)
    return "\n".join(out)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if not math.isfinite(v):
            return str(v)
        if v == 0:
            return "0"
        if abs(v) >= 1000:
            return f"{v:,.0f}"
        if abs(v) >= 10:
            return f"{v:.1f}"
        if abs(v) >= 0.01:
            return f"{v:.3f}"
        return f"{v:.2e}"
    return str(v)


def _si(x: float | None, unit: str) -> str:
    return "-" if x is None else f"{_fmt(x)} {unit}"


def format_report(rep: BenchReport) -> str:
    """The tables ``fws bench`` prints."""
    m = rep.machine
    cfg = rep.config
    parts = [f"fws bench ({cfg.name}): {m['nproc']} cores, {m['cpu']}, {m['date']}, "
             f"python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}; "
             f"run took {rep.seconds:.0f} s"]
    parts.append(
        "\n1. FW build: wall time (median of repeats); accuracy against a reference grid "
        f"{REFERENCE_FACTOR}x finer than the finest cells (areas in rad^2 of the "
        f"{(2 * math.pi) ** 2:.1f} rad^2 C-space)")
    rows = []
    for r in rep.build:
        d = _row(rep.build, r.table, r.depth, "default")
        ratio = r.seconds / d.seconds if d is not None and d.seconds > 0 else None
        cpu_ratio = r.cpu_seconds / d.cpu_seconds if d is not None and d.cpu_seconds > 0 \
            else None
        rows.append([r.table, r.depth, r.method, r.seconds, r.cpu_seconds, r.repeats, ratio,
                     cpu_ratio, r.d_star_evaluations, r.cells, r.misclassified_area,
                     r.unresolved_area, r.uniform_mixed_area, r.false_feasible_cells,
                     r.extrapolated_from, r.label_disagreements])
    parts.append(format_table(
        ["table", "depth", "method", "wall s", "cpu s", "reps", "x default (wall)",
         "x default (cpu)", "d* evals", "cells", "misclassified", "unresolved",
         "decidable mixed", "false-feasible cells", "extrapolated from N points",
         "LP/vec disagree"], rows))
    parts.append("   grid_lp: one scipy HiGHS LP per reachable grid point (reach and joint "
                 "ranges checked per point first); grid cells are labelled by their centre.\n"
                 "   decidable mixed: area of mixed leaves whose reference points all agree "
                 "(a tighter cell test could have labelled them).")
    parts.append("\n2. Per-configuration d* (" + cfg.throughput_table + ", reachable "
                 "configurations)")
    parts.append(format_table(
        ["route", "configs", "seconds", "configs/s", "x slower than vectorised",
         "max |d* diff| (N)"],
        [[r.route, r.configs, r.seconds, r.configs_per_second, r.slowdown_vs_vectorised,
          r.max_abs_diff] for r in rep.throughput]))
    pi = rep.plan_info
    parts.append(
        f"\n3. Planning vs OMPL ({pi.get('table')}, FW depth {pi.get('depth')}, "
        f"{pi.get('pair_count')} pairs of which {pi.get('reference_connected_pairs')} connected "
        f"in the reference grid; OMPL RRTConnect, SO2xSO2, motion check every "
        f"{pi.get('motion_resolution_rad', 0):.4f} rad, time limit {pi.get('time_limit')} s; "
        f"paths re-checked every {pi.get('check_step_rad', 0):.4f} rad)")
    parts.append(f"   FW build {pi.get('fw_build_seconds', 0):.3f} s, search graph "
                 f"{pi.get('graph_seconds', 0):.3f} s; endpoints: {pi.get('endpoints')}")
    parts.append(format_table(
        ["method", "success", "success (connected)", "median s", "median s (solved)",
         "median s cold", "median length (m)", "median min d* (N)", "paths w/ d*<=0 samples",
         "disconnected pairs answered"],
        [[s.method, s.success_rate, s.success_rate_connected, s.median_seconds,
          s.median_seconds_success, s.median_seconds_cold, s.median_length_body,
          s.median_min_d_star, s.paths_with_infeasible_samples,
          ", ".join(f"{k}: {v}" for k, v in sorted(s.disconnected.items())) or "-"]
         for s in rep.plan_summary]))
    if rep.memory:
        parts.append("\n4. Memory of an FW with its search graph (fresh subprocess)")
        parts.append(format_table(
            ["table", "depth", "leaves", "graph nodes", "graph edges", "retained MB",
             "tracemalloc peak MB", "RSS growth MB", "process peak RSS MB"],
            [[r.table, r.depth, r.leaves, r.graph_nodes, r.graph_edges, r.fw_mb, r.peak_mb,
              r.rss_growth_mb, r.peak_rss_mb] for r in rep.memory]))
    parts.append("\nTargets")
    parts.append(format_table(["target", "wanted", "measured", "met"],
                              [[t.name, t.target, t.measured, t.met] for t in rep.targets]))
    parts.append("\nsummary: " + json.dumps(_jsonable(rep.summary)))
    return "\n".join(parts)


def replace_marked_block(path, start: str, end: str, text: str) -> bool:
    r"""Put ``text`` between the ``start`` and ``end`` marker lines of the file ``path``
    (how the benchmark scripts keep measured numbers in the docs current). Returns False,
    writing nothing, when the file or a marker is missing.

    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "doc.md"
    >>> _ = f.write_text("a\n<!-- s -->\nold\n<!-- e -->\nb\n")
    >>> replace_marked_block(f, "<!-- s -->", "<!-- e -->", "new"), f.read_text()
    (True, 'a\n<!-- s -->\nnew\n<!-- e -->\nb\n')
    """
    path = Path(path)
    if not path.is_file():
        return False
    doc = path.read_text()
    if start not in doc or end not in doc:
        return False
    head, rest = doc.split(start, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{start}\n{text}\n{end}{tail}")
    return True


def markdown_tables(doc: dict[str, Any]) -> str:
    """Markdown tables of a ``fws bench --json`` document (for the README).

    >>> print(markdown_tables({"machine": {"nproc": 2, "cpu": "x", "date": "d"}, "build": [],
    ...                        "summary": {"depth": 8}}).splitlines()[0])
    Measured on 2 cores (x), d.
    """
    m = doc.get("machine", {})
    out = [f"Measured on {m.get('nproc')} cores ({m.get('cpu')}), {m.get('date')}"
           + (f", commit {m['git']}" if m.get("git") else "") + "."]

    def md(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
        out.append("")
        out.append("| " + " | ".join(headers) + " |")
        out.append("|" + "|".join("---" for _ in headers) + "|")
        out.extend("| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows)

    build = doc.get("build", [])
    if build:
        base = {(r["table"], r["depth"]): r for r in build if r["method"] == "default"}
        md(["table", "depth", "method", "wall s", "cpu s", "x default (wall / cpu)",
            "d* evals", "misclassified rad^2", "unresolved rad^2", "false-feasible cells",
            "note"],
           [[r["table"], r["depth"], r["method"], r["seconds"], r["cpu_seconds"],
             _ratio_text(r, base.get((r["table"], r["depth"]))), r["d_star_evaluations"],
             r["misclassified_area"], r["unresolved_area"], r["false_feasible_cells"],
             (f"extrapolated from {r['extrapolated_from']} points"
              if r.get("extrapolated_from") else "")] for r in build])
    if doc.get("throughput"):
        md(["route", "configs/s", "x slower than vectorised", "max abs d* diff (N)"],
           [[r["route"], r["configs_per_second"], r["slowdown_vs_vectorised"],
             r["max_abs_diff"]] for r in doc["throughput"]])
    plan = doc.get("planning", {})
    if plan.get("summary"):
        md(["method", "success", "success (connected pairs)", "median s (cached)",
            "median s cold", "median body length m", "median min d* N",
            "disconnected pairs answered"],
           [[r["method"], r["success_rate"], r["success_rate_connected"],
             r["median_seconds"], r["median_seconds_cold"], r["median_length_body"],
             r["median_min_d_star"],
             ", ".join(f"{k}: {v}" for k, v in sorted(r["disconnected"].items()))]
            for r in plan["summary"]])
    if doc.get("memory"):
        md(["table", "depth", "leaves", "graph nodes / edges", "retained MB",
            "tracemalloc peak MB", "RSS growth MB"],
           [[r["table"], r["depth"], r["leaves"], f"{r['graph_nodes']} / {r['graph_edges']}",
             r["fw_mb"], r["peak_mb"], r["rss_growth_mb"]] for r in doc["memory"]])
    if doc.get("targets"):
        md(["target", "wanted", "measured", "met"],
           [[t["name"], t["target"], t["measured"], t["met"]] for t in doc["targets"]])
    out.append("")
    out.append("`summary`: `" + json.dumps(doc.get("summary", {})) + "`")
    return "\n".join(out)


def _ratio_text(r: dict[str, Any], base: dict[str, Any] | None) -> str:
    if base is None or r["method"] == "default":
        return "1"
    return (f"{_fmt(r['seconds'] / base['seconds'])} / "
            f"{_fmt(r['cpu_seconds'] / base['cpu_seconds'])}")


__all__ = [
    "BenchConfig",
    "BenchReport",
    "BuildRow",
    "MemoryRow",
    "PairResult",
    "PlanSummary",
    "ThroughputRow",
    "bench_build",
    "bench_memory",
    "bench_planning",
    "bench_throughput",
    "format_report",
    "markdown_tables",
    "run_benchmarks",
]

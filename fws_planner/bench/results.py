"""Result rows of the benchmarks (frozen dataclasses, SI units) and the whole report.

:meth:`BenchReport.to_dict` is the ``fws bench --json`` document; :func:`jsonable` turns
numpy scalars into plain JSON types and non-finite floats into None.

Examples
--------
>>> jsonable({"a": np.float64(1.5), "b": (np.int64(2), float("nan")), "c": np.bool_(True)})
{'a': 1.5, 'b': [2, None], 'c': True}
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fws_planner.bench.config import BenchConfig

if TYPE_CHECKING:
    from fws_planner.bench.world import WorldResult


@dataclass(frozen=True)
class BuildRow:
    """One method at one (table, depth) of the build benchmark.

    Attributes
    ----------
    table, depth : str, int
        Parameter set and tree depth (finest cells of side 2 pi / 2^depth rad).
    method : str
        ``default``, ``paper``, ``grid_lp`` or ``grid_vectorised``.
    seconds : float
        Wall time (s), median of ``repeats`` (for an extrapolated LP grid: the time of the
        subset scaled to the whole grid).
    cpu_seconds : float
        Process CPU time (s), same treatment.
    repeats : int
        Timed repeats.
    d_star_evaluations : int
        Configurations or boxes whose d* was evaluated (LP grid: LPs solved, i.e.
        reachable points; for an extrapolated grid, scaled to the whole grid).
    cells : int
        Leaves (tree) or grid cells.
    misclassified_area : float
        C-space area (rad^2) of reference points labelled the wrong way (feasible for
        infeasible or the reverse); mixed leaves excluded.
    unresolved_area : float
        Area (rad^2) of reference points in mixed leaves.
    false_feasible_cells : int
        Cells labelled feasible containing an infeasible reference point.
    uniform_mixed_area : float or None
        Area (rad^2) of mixed leaves whose reference points all carry one label:
        unresolved area a tighter cell test could have decided (tree methods only).
    extrapolated_from : int or None
        Grid points actually solved when the time was extrapolated, else None.
    label_disagreements : int or None
        LP grid only: solved points whose label differs from the vectorised grid's.
    coverage : float or None
        Tree methods: share of the true feasible area (feasible reference points) that
        lies in leaves labelled feasible.
    coverage_bound : float or None
        Tree methods: the coverage a perfect cell test would reach on the same leaves.
    decidable_mixed_area : float or None
        Tree methods: area (rad^2) of mixed leaves that one label fits at every point of
        a dense per-leaf check (17 x 17, faces and corners included).
    coverage_bound_points : float or None
        Tree methods: the bound with mixed leaves judged by their reference points only
        (looser: it counts leaves with an infeasible corner between those points).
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
    coverage: float | None = None
    coverage_bound: float | None = None
    decidable_mixed_area: float | None = None
    coverage_bound_points: float | None = None


@dataclass(frozen=True)
class ThroughputRow:
    """Per-configuration d*: one route.

    Attributes
    ----------
    route : str
        Name of the route.
    configs : int
        Configurations evaluated.
    seconds : float
        Wall time (s) (median of repeats for the vectorised route).
    configs_per_second : float
        configs / seconds (1/s).
    slowdown_vs_vectorised : float
        configs_per_second of the vectorised route / this route's.
    max_abs_diff : float or None
        Largest |d* - vectorised d*| (N) over the configurations (finite ones).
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
    pair : int
        Index of the pair.
    method : str
        ``fw_distance``, ``fw_margin`` or ``ompl_rrtconnect``.
    reference_connected : bool
        Start and goal in one connected component of the feasible reference grid (4x
        finer than the FW's finest cells, wrapping at +-pi).
    success : bool
        A path was returned.
    outcome : str
        ``path``, or the refusal reason (FW), or OMPL's status (e.g. ``Timeout``).
    seconds : float
        Time to the answer (s); FW: with the FW and its search graph cached.
    seconds_cold : float or None
        FW only: FW build + search graph + query (s).
    length_body : float or None
        Body travel along the path (m), from dense sampling of its segments.
    min_d_star : float or None
        Minimum d* along the path (N), from dense sampling
        (:func:`fws_planner.planning.verify.verify_path`; out of reach counts as -inf).
    infeasible_samples : int or None
        Dense samples with d* <= 0 or out of reach (should be 0).
    claimed_min_d_star : float or None
        The planner's own claim (N; FW only).
    waypoints : int
        Number of waypoints returned.
    endpoint_d_star : float
        min(d*(start), d*(goal)) (N): no path can have a larger minimum.
    margin_cost : float or None
        The path's cost under the margin weight (alpha = 5), measured densely along it
        (:func:`fws_planner.planning.objective.path_cost`; m).
    certified : bool or None
        FW only: every segment certified by the feasible cells (attach segments of an
        endpoint in a mixed leaf: densely sampled).
    reference_margin_cost : float or None
        The least margin cost of the pair on the dense grid of
        :mod:`fws_planner.bench.optimum` (m), measured the same way; None if not
        connected there.
    reference_maximin : float or None
        The largest smallest d* (N) of a path of the pair on that grid.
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
    margin_cost: float | None = None
    certified: bool | None = None
    reference_margin_cost: float | None = None
    reference_maximin: float | None = None


@dataclass(frozen=True)
class PathRow:
    """One weight on the Table 2 pair A -> B at one depth.

    Attributes
    ----------
    depth : int
        FW depth.
    weight : str
        ``distance``, ``margin`` or ``bottleneck``.
    length_body : float
        Body travel (m).
    min_d_star_over_w : float
        Smallest d*/W along the path, densely checked (-).
    margin_cost : float
        Cost under the margin weight, densely measured (m).
    cost_ratio : float or None
        ``margin_cost`` / the dense grid's least margin cost (margin weight only).
    certified : bool
        Every segment certified by the feasible cells.
    seconds : float
        Planning time with the FW cached (s).
    """

    depth: int
    weight: str
    length_body: float
    min_d_star_over_w: float
    margin_cost: float
    cost_ratio: float | None
    certified: bool
    seconds: float


@dataclass(frozen=True)
class BracketRow:
    """A design measure with its bracket: one FW in body space.

    Attributes
    ----------
    table, depth : str, int
        Parameter set and depth.
    feasible_area : float
        Proven feasible area (m^2) of the body-space raster (``fws sweep``'s).
    unresolved_area : float
        Area (m^2) of the raster cells inside the lens that lie in mixed leaves: the truth
        lies in [feasible_area, feasible_area + unresolved_area].
    bracket_ratio : float
        unresolved_area / feasible_area (-).
    true_area : float
        Area (m^2) of the raster cells whose centre is feasible pointwise (the dense
        truth on the same raster).
    inside : bool
        ``true_area`` lies in the bracket.
    """

    table: str
    depth: int
    feasible_area: float
    unresolved_area: float
    bracket_ratio: float
    true_area: float
    inside: bool


@dataclass(frozen=True)
class PlanSummary:
    """Per method over all pairs of the planning benchmark.

    Attributes
    ----------
    method : str
        As in :class:`PairResult`.
    pairs, connected_pairs : int
        Pairs tried; those connected in the reference grid.
    success_rate : float or None
        Paths returned / pairs.
    success_rate_connected : float or None
        Paths returned / connected pairs.
    median_seconds : float or None
        Median time to the answer over all pairs (s).
    median_seconds_success : float or None
        Median over the pairs it solved (s).
    median_seconds_cold : float or None
        FW only, median cold time (s).
    median_length_body : float or None
        Median body travel over solved pairs (m).
    median_min_d_star : float or None
        Median of the densely checked minimum d* over solved pairs (N).
    paths_with_infeasible_samples : int
        Solved pairs whose path has a dense sample with d* <= 0.
    disconnected : dict of str to int
        How the method answered the pairs with no feasible connection (outcome -> count).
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
    table, depth : str, int
        Parameter set and depth.
    leaves, graph_nodes, graph_edges : int
        Sizes.
    fw_mb : float
        Memory retained by the FW and its search graph after the build (tracemalloc,
        MB = 2^20 bytes), i.e. what a cache holding them costs.
    peak_mb : float
        Tracemalloc peak during FW build + graph build (MB).
    rss_growth_mb : float
        Resident set size growth over the build (MB; allocator granularity).
    peak_rss_mb : float
        The subprocess's peak resident size, interpreter and imports included (MB).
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
    """A target (issues 6 and 12) beside what this run measured.

    Attributes
    ----------
    name : str
        Key of the target (a ``summary`` key where there is one).
    target : str
        What is wanted, as text.
    measured : str
        What this run measured, as text.
    met : bool or None
        Whether the target is met; None where the run did not measure it.
    """

    name: str
    target: str
    measured: str
    met: bool | None


@dataclass(frozen=True)
class BenchReport:
    """Everything one run measured (see :func:`fws_planner.bench.run.run_benchmarks`)."""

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
    paths: tuple[PathRow, ...] = ()
    paths_info: dict[str, Any] | None = None
    brackets: tuple[BracketRow, ...] = ()
    world: WorldResult | None = None

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` document: full tables plus ``summary``."""
        return jsonable({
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
            "paths": {**(self.paths_info or {}), "rows": [asdict(r) for r in self.paths]},
            "brackets": [asdict(r) for r in self.brackets],
            "world": self.world.to_dict() if self.world is not None else None,
            "targets": [asdict(t) for t in self.targets],
            "summary": self.summary,
            "seconds": self.seconds,
        })


def jsonable(x: Any) -> Any:
    """``x`` with plain JSON types only; non-finite floats become None.

    Parameters
    ----------
    x : object
        Nested dicts, lists and tuples of numbers, numpy scalars, strings, None.

    Returns
    -------
    object
        The same structure, tuples as lists, keys as strings.
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    return x


def find_row(rows: Sequence[BuildRow], table: str, depth: int, method: str) -> BuildRow | None:
    """The build row of ``method`` at (``table``, ``depth``), or None."""
    for r in rows:
        if (r.table, r.depth, r.method) == (table, depth, method):
            return r
    return None

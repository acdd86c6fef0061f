"""Benchmark 7, the robot in its world (issue 18): solid walls and obstacles.

Every other benchmark runs in the source paper's world (no walls, no obstacles:
:func:`~fws_planner.bench.config.model_of`). This one measures what the world changes:

1. **Coverage with geometry** (:func:`world_coverage`): the FW of each table and pose with
   solid walls (and Table 2 with the example obstacles too), against a dense reference 4x
   finer than its finest cells whose truth is :class:`WorldTruth`: statics from the
   paper-world model (reach, joint ranges, d* > 0) and geometry by a route independent of
   the cell test (the joints' x against the walls; shapely's distances between the links
   and the polygons). Coverage and the perfect-test bound as in
   :func:`~fws_planner.bench.reference.tree_accuracy`, the wrong labels both ways, and
   where the feasible area the labels miss lies (mixed leaves along a wall, along an
   obstacle, or at a force limit only).
2. **What the walls remove** (:func:`world_coverage` too, from the same reference): the
   share of the paper's feasible configurations that solid walls (and obstacles) forbid.
3. **The geometry's cost** (:func:`world_cost`): the FW build with solid walls (and with
   the example obstacles) against the same robot's build in the paper's world, side by
   side in one process, alternating, process CPU time.
4. **The paper's A -> B in both worlds** (:func:`world_paths`).

Examples
--------
>>> from fws_planner.bench.config import model_of
>>> truth = WorldTruth(model_of("table2", world="solid"))
>>> q = truth.model.ik_body(np.array([[0.62, 0.60], [0.75, -0.10]]), "down")
>>> [int(c) for c in truth.codes(q)]          # A clear; B: the right knee in the wall
[0, 4]
"""

from __future__ import annotations

import gc
import statistics
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from fws_planner.bench.config import BenchConfig, example_obstacles, model_of
from fws_planner.bench.pathcheck import measure_path
from fws_planner.bench.paths import A_BODY, B_BODY, CHECK_STEP
from fws_planner.bench.reference import (
    CHUNK,
    REFERENCE_FACTOR,
    Reference,
    dense_reduce,
    reference_grid,
    tree_accuracy,
)
from fws_planner.core import margin
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.robot import FEASIBLE, MIXED
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import PlanningError

#: What a configuration violates (bit flags; 0 = feasible): the statics (reach, joint
#: ranges, d*), the left wall, the right wall, an obstacle, the other limb.
FORCE, WALL_LEFT, WALL_RIGHT, OBSTACLE, LIMBS = 1, 2, 4, 8, 16
WALLS = WALL_LEFT | WALL_RIGHT
GEOMETRY = WALLS | OBSTACLE | LIMBS
#: Limb 2 poses measured.
POSES = (1, 2)
#: Configurations per shapely call (bounds the memory of the link geometries).
SHAPELY_CHUNK = 1 << 15
#: Links of different limbs that ``limbs_share_plane`` keeps apart (C_L J1, J1 X2, X2 J3,
#: J3 C_R).
_LIMB_PAIRS = ((0, 2), (0, 3), (1, 3))


class WorldTruth:
    """The truth of a robot in its world, by routes independent of the cell test.

    Statics (reach, joint ranges, d* > 0) by :func:`margin.feasible` of the same robot in
    the paper's world (no geometry); walls from the joints' x (J1, X2, J3 in
    [link_radius, L - link_radius]); obstacles (and, with ``limbs_share_plane``, the other
    limb) by shapely's distances between the links and the polygons, vectorised.

    Parameters
    ----------
    model : PlanarClimber
        The robot in its world (stance frame).
    """

    def __init__(self, model: PlanarClimber) -> None:
        import shapely

        self.model = model
        self.paper = PlanarClimber(model.params.paper_world(), pose=model.pose)
        self._polys = [shapely.Polygon(ob.points) for ob in model.params.obstacles]

    def statics(self, q: np.ndarray) -> np.ndarray:
        """Reachable, in the joint ranges and d* > 0 at q (..., 2) (rad), no geometry."""
        q = np.asarray(q, dtype=float)
        out = np.empty(q.shape[:-1], dtype=bool)
        flat, qf = out.reshape(-1), q.reshape(-1, q.shape[-1])
        for s in range(0, qf.shape[0], CHUNK):
            flat[s:s + CHUNK] = margin.feasible(self.paper, qf[s:s + CHUNK])
        return out

    def geometry(self, q: np.ndarray) -> np.ndarray:
        """Geometric flags (WALL_LEFT, WALL_RIGHT, OBSTACLE, LIMBS) at reachable q (M, 2)
        (rad): (M,) ints, 0 where the chain is clear."""
        import shapely

        p = self.model.params
        r = p.link_radius
        out = np.zeros(q.shape[0], dtype=np.int64)
        for s in range(0, q.shape[0], SHAPELY_CHUNK):
            J1, X2, J3 = (np.stack(v, axis=-1) for v in self.model.points(q[s:s + SHAPELY_CHUNK]))
            n = J1.shape[0]
            flags = np.zeros(n, dtype=np.int64)
            x = np.stack([J1[:, 0], X2[:, 0], J3[:, 0]], axis=-1)
            if p.solid_walls:
                flags |= np.where((x < r).any(axis=-1), WALL_LEFT, 0)
                flags |= np.where((x > p.L - r).any(axis=-1), WALL_RIGHT, 0)
            if self._polys or p.limbs_share_plane:
                chain = np.stack([np.zeros((n, 2)), J1, X2, J3, np.tile([p.L, p.h], (n, 1))], 1)
                links = [shapely.linestrings(chain[:, k:k + 2]) for k in range(4)]
                for poly in self._polys:
                    hit = np.zeros(n, dtype=bool)
                    for line in links:
                        hit |= ~(shapely.distance(line, poly) > r)
                    flags |= np.where(hit, OBSTACLE, 0)
                if p.limbs_share_plane:
                    touch = np.zeros(n, dtype=bool)
                    for i, j in _LIMB_PAIRS:
                        touch |= ~(shapely.distance(links[i], links[j]) > 2 * r)
                    flags |= np.where(touch, LIMBS, 0)
            out[s:s + SHAPELY_CHUNK] = flags
        return out

    def codes(self, q: np.ndarray, statics: np.ndarray | None = None) -> np.ndarray:
        """What each configuration q (..., 2) (rad) violates: FORCE where the statics fail
        (``statics``, if known), else its geometric flags; 0 where feasible."""
        q = np.asarray(q, dtype=float)
        ok = self.statics(q) if statics is None else statics
        out = np.where(ok, 0, FORCE).astype(np.int64)
        idx = np.nonzero(ok.reshape(-1))[0]
        flat = out.reshape(-1)
        flat[idx] = self.geometry(q.reshape(-1, q.shape[-1])[idx])
        return out

    def limit_text(self, q: np.ndarray) -> str:
        """What the independent route finds at one configuration q (2,) (rad): ``clear``,
        ``statics``, or the wall a joint is in and how deep (m), or the obstacles hit."""
        q = np.asarray(q, dtype=float).reshape(1, -1)
        if not bool(self.statics(q)[0]):
            return "statics"
        code = int(self.geometry(q)[0])
        if code == 0:
            return "clear"
        p = self.model.params
        out = []
        names = ("J1", "X2", "J3")
        xs = [float(v[0][0]) for v in self.model.points(q)]
        for flag, side, depth in ((WALL_LEFT, "wall_left", [p.link_radius - x for x in xs]),
                                  (WALL_RIGHT, "wall_right",
                                   [x - (p.L - p.link_radius) for x in xs])):
            if code & flag:
                k = int(np.argmax(depth))
                out.append(f"{side} ({names[k]} {depth[k]:.3f} m into it)")
        if code & OBSTACLE:
            out.append("obstacle")
        if code & LIMBS:
            out.append("limb_contact")
        return ", ".join(out)


# --------------------------------------------------------------------------- rows
@dataclass(frozen=True)
class WorldCoverageRow:
    """One FW in its world against the dense truth of :class:`WorldTruth`.

    Attributes
    ----------
    table, pose, world : str, int, str
        Parameter set, limb 2 pose, ``solid`` or ``solid+obstacles``.
    depth : int
        FW depth.
    leaves, mixed_leaves : int
        Leaves, of which mixed.
    true_area : float
        Area (rad^2) of the feasible reference points (statics and geometry).
    coverage : float or None
        Feasible reference points in feasible leaves / feasible reference points.
    coverage_bound : float or None
        What a perfect test would reach on the same leaves (mixed leaves feasible at every
        point of the dense 17 x 17 check by the same truth counted as feasible).
    false_feasible_cells, false_infeasible_cells : int
        Leaves labelled feasible with an infeasible reference point; labelled infeasible
        with a feasible one (both must be 0).
    unresolved_area, decidable_mixed_area : float
        Area (rad^2) of the reference points in mixed leaves; of the mixed leaves one
        label fits at every point of the dense check.
    missed_wall, missed_obstacle, missed_force_only : float
        Shares of the true feasible area in mixed leaves where the dense check meets a wall;
        an obstacle; only force limits (statics). Walls and obstacles can overlap.
    """

    table: str
    pose: int
    world: str
    depth: int
    leaves: int
    mixed_leaves: int
    true_area: float
    coverage: float | None
    coverage_bound: float | None
    false_feasible_cells: int
    false_infeasible_cells: int
    unresolved_area: float
    decidable_mixed_area: float
    missed_wall: float
    missed_obstacle: float
    missed_force_only: float


@dataclass(frozen=True)
class RemovedRow:
    """The paper's feasible configurations that a world forbids (dense reference).

    Attributes
    ----------
    table, pose, world : str, int, str
        Parameter set, limb 2 pose, ``solid`` or ``solid+obstacles``.
    paper_area, world_area : float
        Feasible area (rad^2) in the paper's world (statics only) and in this world.
    removed_share : float
        1 - world_area / paper_area.
    left_wall_share, right_wall_share, obstacle_share : float
        Shares of the paper's feasible area with a joint in the left wall, in the right
        wall, a link touching an obstacle (they can overlap).
    """

    table: str
    pose: int
    world: str
    paper_area: float
    world_area: float
    removed_share: float
    left_wall_share: float
    right_wall_share: float
    obstacle_share: float


@dataclass(frozen=True)
class WorldCostRow:
    """FW build time in a world against the same robot's in the paper's world.

    Attributes
    ----------
    table, pose, world : str, int, str
        Parameter set, limb 2 pose, ``solid`` or ``solid+obstacles``.
    depth, rounds : int
        FW depth; alternating rounds (one build of each world per round).
    paper_cpu_min, paper_cpu_median, world_cpu_min, world_cpu_median : float
        Process CPU time (s) of one build over the rounds.
    ratio_median : float
        world_cpu_median / paper_cpu_median (the headline ratio).
    ratio_min : float
        world_cpu_min / paper_cpu_min.
    paper_leaves, world_leaves : int
        Leaves of the two FWs.
    """

    table: str
    pose: int
    world: str
    depth: int
    rounds: int
    paper_cpu_min: float
    paper_cpu_median: float
    world_cpu_min: float
    world_cpu_median: float
    ratio_median: float
    ratio_min: float
    paper_leaves: int
    world_leaves: int


@dataclass(frozen=True)
class WorldPathRow:
    """Table 2's A -> B with one weight in one world and pose.

    Attributes
    ----------
    world, pose, weight, depth : str, int, str, int
        ``paper`` or ``solid``; limb 2 pose; ``distance`` or ``margin``; FW depth.
    outcome : str
        ``path``, or the planner's refusal reason.
    message : str
        The refusal's message (empty for a path).
    length_body, min_d_star_over_w : float or None
        Body travel (m) and smallest d*/W, densely re-checked (paths only).
    certified : bool or None
        Every segment certified by the feasible cells (paths only).
    a_limit, b_limit : str
        What the independent route finds at A and at B (``clear``, ``statics``, the wall
        a joint is in and how deep).
    """

    world: str
    pose: int
    weight: str
    depth: int
    outcome: str
    message: str
    length_body: float | None
    min_d_star_over_w: float | None
    certified: bool | None
    a_limit: str
    b_limit: str


@dataclass(frozen=True)
class WorldResult:
    """Everything the world benchmark measured (see the module docstring)."""

    depth: int
    coverage: tuple[WorldCoverageRow, ...]
    removed: tuple[RemovedRow, ...]
    cost: tuple[WorldCostRow, ...]
    paths: tuple[WorldPathRow, ...]
    info: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The ``world`` object of the ``--json`` document."""
        return {"depth": self.depth, **self.info,
                "coverage": [asdict(r) for r in self.coverage],
                "removed": [asdict(r) for r in self.removed],
                "cost": [asdict(r) for r in self.cost],
                "paths": [asdict(r) for r in self.paths]}


# --------------------------------------------------------------------------- benchmarks
def world_cases(cfg: BenchConfig) -> list[tuple[str, int, str]]:
    """(table, pose, world) of the coverage benchmark: every table of ``cfg`` and pose with
    solid walls, and Table 2 (both poses) with the example obstacles too."""
    cases = [(t, pose, "solid") for t in cfg.tables for pose in POSES]
    return cases + [("table2", pose, "solid+obstacles") for pose in POSES]


def _world_model(table: str, pose: int, world: str) -> PlanarClimber:
    obstacles = example_obstacles() if world == "solid+obstacles" else ()
    return model_of(table, pose, "solid", obstacles)


def world_coverage(table: str, pose: int, world: str, depth: int
                   ) -> tuple[WorldCoverageRow, RemovedRow]:
    """Coverage, wrong labels and the missed area of one FW in its world, and what the
    world removes from the paper's feasible area, against one dense reference.

    Parameters
    ----------
    table, pose, world :
        As in :class:`WorldCoverageRow`.
    depth : int
        FW depth (the reference has 4 x 2^depth points per axis).

    Returns
    -------
    tuple
        (:class:`WorldCoverageRow`, :class:`RemovedRow`).
    """
    truth = WorldTruth(_world_model(table, pose, world))
    paper_ref = reference_grid(truth.paper, depth)
    codes = truth.codes(paper_ref.points, paper_ref.feasible)
    ref = Reference(paper_ref.per_axis, paper_ref.points, codes == 0, paper_ref.point_area)
    fw = build_force_workspace(truth.model, depth=depth)
    mixed = np.nonzero(fw.label == MIXED)[0]
    all_f, all_i, seen = dense_reduce(fw, mixed, truth.codes)
    acc = tree_accuracy(fw, ref, dense=(all_f, all_i))
    leaf = np.concatenate([fw.locate(ref.points[s:s + CHUNK])
                           for s in range(0, ref.points.shape[0], CHUNK)])
    seen_of = np.zeros(fw.n_leaves, dtype=np.int64)
    seen_of[mixed] = seen
    lost = ref.feasible & (fw.label[leaf] != FEASIBLE)
    flags = seen_of[leaf[lost]]
    total = int(ref.feasible.sum())

    def share(mask: np.ndarray) -> float:
        return float(mask.sum()) / total if total else 0.0

    row = WorldCoverageRow(
        table, pose, world, depth, fw.n_leaves, int(mixed.size), total * ref.point_area,
        acc.coverage, acc.coverage_bound, acc.false_feasible_cells,
        acc.false_infeasible_cells, acc.unresolved_area, float(acc.decidable_mixed_area or 0),
        share((flags & WALLS) != 0), share((flags & OBSTACLE) != 0),
        share((flags & GEOMETRY) == 0))
    paper = int(paper_ref.feasible.sum())
    on_paper = codes[paper_ref.feasible]

    def removed(flag: int) -> float:
        return float(((on_paper & flag) != 0).sum()) / paper if paper else 0.0

    gone = RemovedRow(table, pose, world, paper * ref.point_area, total * ref.point_area,
                      1.0 - total / paper if paper else 0.0, removed(WALL_LEFT),
                      removed(WALL_RIGHT), removed(OBSTACLE))
    return row, gone


def _cpu_build(model: PlanarClimber, depth: int) -> tuple[float, int]:
    gc.collect()
    t0 = time.process_time()
    fw = build_force_workspace(model, depth=depth)
    return time.process_time() - t0, fw.n_leaves


def world_cost(cfg: BenchConfig) -> list[WorldCostRow]:
    """Build time with solid walls (every table, pose 1) and with the example obstacles
    (Table 2, both poses) against the paper's world, alternating within each round.

    Each round builds, per (table, pose), the paper-world FW and every world's FW once,
    in an order reversed every other round (so a machine slowing down slows all alike),
    after one warm-up build of each.

    Returns
    -------
    list of WorldCostRow
        One row per (table, pose, world).
    """
    depth = cfg.world_fw_depth
    groups: dict[tuple[str, int], list[str]] = {(t, 1): ["solid"] for t in cfg.tables}
    for pose in POSES:
        groups.setdefault(("table2", pose), []).append("solid+obstacles")
    models = {(t, pose, w): (model_of(t, pose) if w == "paper" else _world_model(t, pose, w))
              for (t, pose), worlds in groups.items() for w in ["paper", *worlds]}
    times: dict[tuple[str, int, str], list[float]] = {k: [] for k in models}
    leaves: dict[tuple[str, int, str], int] = {}
    for k, m in models.items():
        leaves[k] = _cpu_build(m, depth)[1]  # warm-up
    for r in range(cfg.world_rounds):
        for (t, pose), worlds in groups.items():
            order = ["paper", *worlds]
            for w in order if r % 2 == 0 else order[::-1]:
                times[(t, pose, w)].append(_cpu_build(models[(t, pose, w)], depth)[0])
    rows = []
    for (t, pose), worlds in groups.items():
        base = times[(t, pose, "paper")]
        for w in worlds:
            own = times[(t, pose, w)]
            rows.append(WorldCostRow(
                t, pose, w, depth, cfg.world_rounds, min(base), statistics.median(base),
                min(own), statistics.median(own),
                statistics.median(own) / statistics.median(base), min(own) / min(base),
                leaves[(t, pose, "paper")], leaves[(t, pose, w)]))
    return rows


def world_paths(depth: int) -> list[WorldPathRow]:
    """Table 2's A -> B (limb 1 elbow down) with the distance and margin weights, in the
    paper's world and with solid walls, both limb 2 poses, on the FW of ``depth``.

    Returns
    -------
    list of WorldPathRow
        A path (measured densely) or the planner's refusal, with what the independent
        route finds at A and B.
    """
    from fws_planner.planning import planner

    rows = []
    for world in ("paper", "solid"):
        for pose in POSES:
            model = model_of("table2", pose, world)
            truth = WorldTruth(model)
            a = model.ik_body(np.array(A_BODY), "down")
            b = model.ik_body(np.array(B_BODY), "down")
            limits = (truth.limit_text(a), truth.limit_text(b))
            fw = build_force_workspace(model, depth=depth)
            for weight in ("distance", "margin"):
                try:
                    p = planner.plan(fw, a, b, weight=weight)
                except PlanningError as exc:
                    rows.append(WorldPathRow(world, pose, weight, depth, exc.reason, str(exc),
                                             None, None, None, *limits))
                    continue
                chk = measure_path(model, p.qs, CHECK_STEP)
                rows.append(WorldPathRow(world, pose, weight, depth, "path", "",
                                         chk.length_body, chk.min_d_star / model.params.W,
                                         bool(p.fully_certified), *limits))
    return rows


def bench_world(cfg: BenchConfig, progress=None) -> WorldResult:
    """The world benchmark of ``cfg`` at :attr:`BenchConfig.world_fw_depth`.

    Parameters
    ----------
    cfg : BenchConfig
        Tables, depth and rounds.
    progress : callable, optional
        Called with a short text before each part.

    Returns
    -------
    WorldResult
        Coverage and removed rows per (table, pose, world), cost rows, A -> B rows.
    """
    depth = cfg.world_fw_depth
    say = progress or (lambda text: None)
    cov, gone = [], []
    for table, pose, world in world_cases(cfg):
        say(f"world: {table} pose {pose} {world}")
        row, rem = world_coverage(table, pose, world, depth)
        cov.append(row)
        gone.append(rem)
    say("world: build cost")
    cost = world_cost(cfg)
    say("world: A -> B")
    paths = world_paths(depth)
    info = {"obstacles_file": "config/obstacles_example.yaml",
            "obstacles": [o.name for o in example_obstacles()],
            "reference_per_axis": REFERENCE_FACTOR << depth, "cost_clock": "process CPU time",
            "cost_headline": "ratio of medians"}
    return WorldResult(depth, tuple(cov), tuple(gone), tuple(cost), tuple(paths), info)

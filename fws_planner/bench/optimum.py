"""The benchmark's ground truth for path quality: optima on a fine uniform grid of d*.

:class:`DenseGrid` evaluates d* by the vectorised closed form at every point of a uniform
grid over the whole C-space (``2^level`` points per axis; a point counts when it is
reachable, inside the joint ranges and has d* > 0), joins each point to its 8 king and 8
knight neighbours that are feasible too (both end points; the segment itself is not
checked, this is the truth the planner is measured against, not a planner), and answers

* :meth:`DenseGrid.margin_optimum` - the least margin cost between two configurations:
  Dijkstra under the planner's own weight ||x1 - x2|| ((W/d1 + W/d2)/2)^alpha, the start
  and goal joined to every feasible grid point within :data:`JOIN_RADIUS` steps by a
  straight segment whose cost is measured densely (near an endpoint of small d* that first
  stretch dominates the cost of the whole path);
* :meth:`DenseGrid.maximin` - the largest bottleneck (smallest d* along the path) between
  two configurations: the threshold at which they stop being connected, by a binary
  search over the sorted d* with connected components (the obviously correct route; the
  planner uses a maximum spanning tree);

the maximin's start or goal joined to its nearest feasible grid point. A path's margin cost is
measured the same way for every planner, densely along its polyline
(:func:`fws_planner.planning.objective.path_cost`).

Examples
--------
>>> from fws_planner.bench.config import model_of
>>> g = DenseGrid(model_of("table2"), level=6)
>>> bool(g.feasible.any()), g.points.shape
(True, (4096, 2))
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from fws_planner.bench.reference import CHUNK, grid_points
from fws_planner.bench.results import PairResult
from fws_planner.core import margin
from fws_planner.core.angles import nearest_image
from fws_planner.planning.objective import Objective, path_cost, segment_costs
from fws_planner.planning.refine import unwrap

if TYPE_CHECKING:
    import scipy.sparse

    from fws_planner.bench.config import BenchConfig
    from fws_planner.core.climber import PlanarClimber

#: Points per axis of the benchmark's dense grid: 2^OPTIMUM_LEVEL.
OPTIMUM_LEVEL = 10
#: The margin optimum leaves its start (reaches its goal) through any feasible grid point
#: this many steps away on every axis.
JOIN_RADIUS = 8
_MOVES = ((1, 0), (0, 1), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1))


@dataclass(frozen=True)
class GridPath:
    """An optimum on the dense grid.

    Attributes
    ----------
    qs : numpy.ndarray
        (k, n) the path (rad, unwrapped): start, grid points, goal.
    value : float
        Margin optimum: its cost measured densely along ``qs`` (m). Maximin: the
        bottleneck (N), endpoints included.
    length_body : float
        Body travel along ``qs`` (m).
    min_d_star : float
        Smallest d* (N) at the path's vertices.
    """

    qs: np.ndarray
    value: float
    length_body: float
    min_d_star: float


class DenseGrid:
    """d* on a uniform 2-D grid over the C-space, with its 16-neighbour graph."""

    def __init__(self, model: PlanarClimber, level: int = OPTIMUM_LEVEL) -> None:
        if model.dim != 2:
            raise NotImplementedError("the dense reference grid is two-dimensional")
        self.model = model
        self.n = 1 << level
        self.points = grid_points(model, self.n)
        d = np.empty(self.points.shape[0])
        ok = np.empty(self.points.shape[0], dtype=bool)
        for s in range(0, d.size, CHUNK):
            q = self.points[s:s + CHUNK]
            d[s:s + CHUNK] = margin.evaluate(model, q).d_star
            ok[s:s + CHUNK] = margin.feasible(model, q)
        self.feasible = ok
        self.d_star = np.where(ok, d, -np.inf)
        self.body = np.asarray(model.body_position(self.points), dtype=float)
        self._edges: tuple[np.ndarray, np.ndarray] | None = None
        self._margin: dict[float, scipy.sparse.csr_matrix] = {}

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) of every edge between feasible neighbours (wrapping periodic axes)."""
        if self._edges is None:
            idx = np.arange(self.points.shape[0]).reshape(self.n, self.n)
            us, vs = [], []
            for o in _MOVES:
                nb = idx
                for ax, step in enumerate(o):
                    nb = np.roll(nb, -step, axis=ax)
                    if not self.model.periodic[ax]:
                        raise NotImplementedError("the dense reference grid wraps every axis")
                nb = nb.reshape(-1)
                both = self.feasible & self.feasible[nb]
                us.append(np.nonzero(both)[0])
                vs.append(nb[both])
            self._edges = (np.concatenate(us), np.concatenate(vs))
        return self._edges

    def _matrix(self, alpha: float) -> scipy.sparse.csr_matrix:
        if alpha not in self._margin:
            import scipy.sparse

            u, v = self.edges()
            dn = self.d_star / float(self.model.force_scale)
            w = np.linalg.norm(self.body[u] - self.body[v], axis=-1)
            w = np.maximum(w * (0.5 * (1 / dn[u] + 1 / dn[v])) ** alpha, 1e-15)
            size = self.points.shape[0]
            self._margin[alpha] = scipy.sparse.csr_matrix(
                (np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))),
                shape=(size, size))
        return self._margin[alpha]

    def nearest(self, q: np.ndarray) -> int:
        """The feasible grid point nearest q (rad), -1 if none within two grid steps."""
        h = (self.model.upper - self.model.lower) / self.n
        base = np.floor((np.asarray(q) - self.model.lower) / h).astype(np.int64)
        best, best_d = -1, np.inf
        for di in range(-2, 3):
            for dj in range(-2, 3):
                i, j = (base[0] + di) % self.n, (base[1] + dj) % self.n
                k = int(i * self.n + j)
                if self.feasible[k]:
                    dist = float(np.linalg.norm(nearest_image(self.model, self.points[k], q)
                                                - q))
                    if dist < best_d:
                        best, best_d = k, dist
        return best

    def _path(self, pred: np.ndarray, s: int, t: int, start: np.ndarray,
              goal: np.ndarray) -> np.ndarray:
        out = [t]
        while out[-1] != s:
            out.append(int(pred[out[-1]]))
        return unwrap(self.model, np.vstack([start, self.points[out[::-1]], goal]))

    def _result(self, qs: np.ndarray, value: float) -> GridPath:
        body = np.asarray(self.model.body_position(qs), dtype=float)
        length = float(np.linalg.norm(np.diff(body, axis=0), axis=-1).sum())
        return GridPath(qs, value, length, float(np.min(margin.evaluate(self.model,
                                                                        qs).d_star)))

    def around(self, q: np.ndarray, radius: int) -> tuple[np.ndarray, np.ndarray]:
        """Feasible grid points within ``radius`` steps of q's grid cell on every axis, and
        their images (rad) nearest q."""
        h = (self.model.upper - self.model.lower) / self.n
        base = np.floor((np.asarray(q) - self.model.lower) / h).astype(np.int64)
        r = np.arange(-radius, radius + 1)
        i = (base[0] + r[:, None]) % self.n
        j = (base[1] + r[None, :]) % self.n
        k = (i * self.n + j).reshape(-1)
        k = k[self.feasible[k]]
        return k, nearest_image(self.model, self.points[k], q)

    def margin_optimum(self, start: np.ndarray, goal: np.ndarray, alpha: float = 5.0,
                       step: float = 0.003, radius: int = JOIN_RADIUS) -> GridPath | None:
        """The least-cost grid path under the margin weight, leaving the start and reaching
        the goal through any feasible grid point within ``radius`` steps (that segment's
        cost measured densely); the path's cost measured densely along its polyline
        (samples ``step`` rad apart). None if not connected."""
        from fws_planner.planning.finegrid import cheapest_route

        obj = Objective("margin", alpha, step=step)
        ends = []
        for q, out in ((start, True), (goal, False)):
            k, img = self.around(q, radius)
            qq = np.repeat(np.asarray(q, dtype=float)[None], k.size, 0)
            cost = segment_costs(self.model, *((qq, img) if out else (img, qq)), obj)[0]
            keep = np.isfinite(cost)
            ends.append((k[keep], cost[keep]))
        (ks, cs), (kt, ct) = ends
        if ks.size == 0 or kt.size == 0:
            return None
        found = cheapest_route(self._matrix(alpha), ks, cs, kt, ct)
        if found is None:
            return None
        nodes = found[0]
        qs = unwrap(self.model, np.vstack([start, self.points[nodes], goal]))
        return self._result(qs, path_cost(self.model, qs, "margin", alpha, step))

    def maximin(self, start: np.ndarray, goal: np.ndarray) -> float:
        """The largest bottleneck d* (N) of a grid path from start to goal (the endpoints'
        own d* included), by binary search over thresholds; -inf if not connected."""
        import scipy.sparse
        from scipy.sparse.csgraph import connected_components

        s, t = self.nearest(start), self.nearest(goal)
        if s < 0 or t < 0:
            return -np.inf
        u, v = self.edges()
        size = self.points.shape[0]
        cap = np.minimum(self.d_star[u], self.d_star[v])
        levels = np.unique(cap)

        def joined(k: int) -> bool:
            keep = cap >= levels[k]
            adj = scipy.sparse.coo_matrix((np.ones(int(keep.sum()), np.int8),
                                           (u[keep], v[keep])), shape=(size, size))
            lab = connected_components(adj, directed=False)[1]
            return bool(lab[s] == lab[t])

        if s == t:
            best = float(self.d_star[s])
        elif not joined(0):
            return -np.inf
        else:
            lo, hi = 0, levels.size - 1  # joined(lo) holds; find the largest such
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if joined(mid):
                    lo = mid
                else:
                    hi = mid - 1
            best = float(levels[lo])
        ends = margin.evaluate(self.model, np.stack([start, goal])).d_star
        return float(min(best, ends.min()))


def margin_cost(model: PlanarClimber, qs: np.ndarray, step: float, alpha: float = 5.0
                ) -> float:
    """A path's cost (m) under the margin weight, densely measured: the waypoints joined
    the short way round periodic axes, samples at most ``step`` rad apart."""
    return path_cost(model, unwrap(model, np.asarray(qs, dtype=float)), "margin", alpha, step)


@dataclass(frozen=True)
class References:
    """The dense grids a run measures paths against (one per level; shared if equal).

    Attributes
    ----------
    optimum : DenseGrid
        For the margin optimum (``cfg.optimum_level``).
    maximin : DenseGrid
        For the maximin (``cfg.maximin_level``).
    """

    optimum: DenseGrid
    maximin: DenseGrid

    @classmethod
    def build(cls, model: PlanarClimber, cfg: BenchConfig) -> References:
        """Both grids of ``cfg`` for ``model``."""
        opt = DenseGrid(model, cfg.optimum_level)
        same = cfg.maximin_level == cfg.optimum_level
        return cls(opt, opt if same else DenseGrid(model, cfg.maximin_level))

    def annotate(self, pair: Any, rows: list[PairResult]) -> list[PairResult]:
        """``rows`` of one pair with its reference margin cost and maximin filled in."""
        opt = self.optimum.margin_optimum(pair.start, pair.goal)
        best = self.maximin.maximin(pair.start, pair.goal)
        return [replace(r, reference_margin_cost=None if opt is None else opt.value,
                        reference_maximin=best if np.isfinite(best) else None)
                for r in rows]

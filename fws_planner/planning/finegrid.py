"""A fine uniform grid of d* inside the feasible leaves: where the margin and bottleneck
weights are optimised.

The cell graph weighs an edge by d* at two cell centres, which for a large cell says
little about the margin along the way. :class:`FineGrid` instead takes the points of a
uniform grid of :data:`GRID_LEVEL` levels (``2^GRID_LEVEL`` points per axis, or one per
finest cell when the FW is deeper) that lie in feasible leaves, with d* evaluated there
by the vectorised closed form, and joins neighbouring points (the 8 king and 8 knight
moves in 2-D, the 3^n - 1 king moves otherwise) whose straight segment is certified
(:func:`~fws_planner.planning.certify.certify`): every edge of the grid is a feasible
motion. Edge weights are those of the cell graph taken between grid points:

* ``distance``: ||x_u - x_v|| (body travel, m);
* ``margin``: ||x_u - x_v|| ((W/d_u + W/d_v) / 2)^alpha, the trapezoid rule of
  the integral of (W/d*)^alpha along the body path;
* the bottleneck of a path is the smallest node d* along it; :meth:`FineGrid.widest`
  finds the largest one between two nodes (on the maximum spanning tree).

It is derived data of the FW (:meth:`~fws_planner.core.tree.ForceWorkspace.derived`):
built on first use, kept with it.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=5)
>>> grid = fine_grid(fw)
>>> bool(grid.d_star.min() > 0), grid.points.shape[1]
(True, 2)
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core import margin
from fws_planner.core.angles import nearest_image
from fws_planner.core.tree import linear_index
from fws_planner.planning.cells import planner_cells
from fws_planner.planning.certify import certify

if TYPE_CHECKING:
    import scipy.sparse

    from fws_planner.core.tree import ForceWorkspace

#: The grid has at least 2^GRID_LEVEL points per axis (one per finest cell when deeper).
GRID_LEVEL = 8
#: The bottleneck weight's grid: one level finer (a widest path turns on the d* at one
#: saddle, which a coarser grid misses by its gradient times half a step).
BOTTLENECK_LEVEL = 9


def _inset(n: int) -> np.ndarray:
    """Position of the points inside their grid cells (fraction of a step per axis).

    Not the centre on every axis: chosen so that no edge (king or knight move) runs along
    a cell boundary or through a cell corner, where the certificate would turn on a
    rounding error; d_i +- d_j and d_i - 2 d_j, 2 d_i + d_j, ... are all far from integers.
    """
    if n == 2:
        return np.array([0.5, 0.625])
    return 0.5 + np.arange(n) / (4.0 * n)


def _offsets(n: int) -> np.ndarray:
    """Undirected neighbour offsets: king moves, plus knight moves in 2-D."""
    king = [o for o in itertools.product((-1, 0, 1), repeat=n) if o > (0,) * n]
    extra = [(1, 2), (2, 1), (1, -2), (2, -1)] if n == 2 else []
    return np.array(king + extra, dtype=np.int64)


class FineGrid:
    """Grid points in feasible leaves, their d* and body positions, and certified edges.

    Attributes
    ----------
    level : int
        Points per axis = 2^level over the C-space box.
    step : numpy.ndarray
        (n,) grid spacing (rad).
    points : numpy.ndarray
        (N, n) configurations (rad), in the box.
    keys : numpy.ndarray
        (N,) sorted row-major linear grid index of each point.
    d_star : numpy.ndarray
        (N,) d* (N) at the points (all > 0).
    body : numpy.ndarray
        (N, 2) body positions (m, stance frame).
    edge_u, edge_v : numpy.ndarray
        (E,) end points of the certified edges (point indices).
    edge_length : numpy.ndarray
        (E,) body travel along each edge (m).
    """

    def __init__(self, fw: ForceWorkspace, level: int = GRID_LEVEL) -> None:
        model = fw.model
        n = model.dim
        cells = planner_cells(fw)
        self.level = max(fw.depth, int(level))
        size = 1 << self.level
        self.step = cells.span / size
        self.lower = cells.lower
        self.scale = cells.scale
        self.periodic = cells.periodic
        self.model = model
        # every grid point of every feasible leaf: leaf corner + the sub-points of its
        # finest cells
        feas = np.nonzero(cells.feasible)[0]
        shift = (self.level - fw.level[feas].astype(np.int64))
        per = (1 << shift)  # grid points per axis in each leaf
        counts = per ** n
        owner = np.repeat(np.arange(feas.size), counts)
        start = np.concatenate([[0], np.cumsum(counts)[:-1]])
        local = np.arange(owner.size) - start[owner]
        g = np.zeros((owner.size, n), dtype=np.int64)
        for j in range(n - 1, -1, -1):
            g[:, j] = local % per[owner]
            local //= per[owner]
        g += fw.index[feas].astype(np.int64)[owner] << shift[owner, None]
        pts = cells.lower + (g + _inset(n)) * self.step
        d = margin.evaluate(model, pts).d_star if pts.size else np.zeros(0)
        with np.errstate(invalid="ignore"):
            keep = d > 0
        g, pts, d = g[keep], pts[keep], d[keep]
        keys = linear_index(g, size)
        order = np.argsort(keys)
        self.keys, self.points, self.d_star = keys[order], pts[order], d[order]
        grid = g[order]
        self.body = np.asarray(model.body_position(self.points), dtype=float).reshape(-1, 2)
        eu, ev = [], []
        for off in _offsets(n):
            nb = grid + off
            ok = np.ones(nb.shape[0], dtype=bool)
            for j in range(n):
                if self.periodic[j]:
                    nb[:, j] %= size
                else:
                    ok &= (nb[:, j] >= 0) & (nb[:, j] < size)
            k = linear_index(np.where(ok[:, None], nb, 0), size)
            pos = np.clip(np.searchsorted(self.keys, k), 0, max(0, self.keys.size - 1))
            hit = ok & (self.keys.size > 0) & (self.keys[pos] == k)
            u = np.nonzero(hit)[0]
            v = pos[hit]
            good = certify(fw, self.points[u], self.points[u] + off * self.step)
            eu.append(u[good])
            ev.append(v[good])
        self.edge_u = np.concatenate(eu) if eu else np.zeros(0, np.int64)
        self.edge_v = np.concatenate(ev) if ev else np.zeros(0, np.int64)
        self.edge_length = np.linalg.norm(self.body[self.edge_v] - self.body[self.edge_u],
                                          axis=-1)
        self._matrices: dict = {}
        self._tree = None

    @property
    def size(self) -> int:
        """Number of grid points (nodes)."""
        return int(self.points.shape[0])

    def matrix(self, weight: str, alpha: float = 5.0,
               allowed: np.ndarray | None = None) -> scipy.sparse.csr_matrix:
        """Sparse symmetric adjacency under ``distance`` or ``margin``, cached per (weight,
        alpha).

        ``allowed`` (N,) bool keeps only the edges between allowed nodes: the cached
        matrix's structure with the other edges' weights set to inf (not cached).
        """
        key = (weight, float(alpha))
        mat = self._matrices.get(key)
        if mat is None:
            import scipy.sparse

            w = self.edge_length.copy()
            if weight == "margin":
                dn = self.d_star / self.scale
                w = w * (0.5 * (1.0 / dn[self.edge_u] + 1.0 / dn[self.edge_v])) ** alpha
            w = np.maximum(w, 1e-15)  # csgraph drops explicit zeros
            u, v = self.edge_u, self.edge_v
            mat = scipy.sparse.csr_matrix(
                (np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))),
                shape=(self.size, self.size))
            self._matrices[key] = mat
        if allowed is None:
            return mat
        import scipy.sparse

        rows = np.repeat(np.arange(self.size), np.diff(mat.indptr))
        data = np.where(allowed[rows] & allowed[mat.indices], mat.data, np.inf)
        return scipy.sparse.csr_matrix((data, mat.indices, mat.indptr), shape=mat.shape)

    def near(self, q: np.ndarray, radius: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Grid points around q (rad): those of the (2 radius + 1)^n grid cells about q's,
        nearest first.

        Returns (nodes, images): the point indices and their images (rad) nearest q on the
        periodic axes.
        """
        q = np.asarray(q, dtype=float)
        size = 1 << self.level
        base = np.floor((q - self.lower) / self.step).astype(np.int64)
        span = range(-radius, radius + 1)
        offs = np.array(list(itertools.product(span, repeat=q.size)), dtype=np.int64)
        g = base + offs
        ok = np.all(self.periodic | ((g >= 0) & (g < size)), axis=1)
        g = np.where(self.periodic, g % size, g)[ok]
        k = linear_index(g, size)
        pos = np.clip(np.searchsorted(self.keys, k), 0, max(0, self.size - 1))
        hit = (self.size > 0) & (self.keys[pos] == k) if self.size else np.zeros(0, bool)
        nodes = pos[hit]
        images = nearest_image(self.model, self.points[nodes], q)
        order = np.argsort(np.linalg.norm(images - q, axis=-1), kind="stable")
        return nodes[order], images[order]

    def widest(self, s: int, t: int) -> float:
        """The largest bottleneck (smallest node d*, N) of a grid path from s to t, -inf if
        none: the bottleneck of their path in the maximum spanning tree of the edge
        capacities min(d_u, d_v)."""
        from scipy.sparse.csgraph import breadth_first_order

        tree = self._spanning_tree()
        _, pred = breadth_first_order(tree, int(s), directed=False, return_predecessors=True)
        if s != t and pred[t] < 0:
            return -np.inf
        return float(np.min(self.d_star[predecessor_path(pred, s, t)]))

    def _spanning_tree(self) -> scipy.sparse.csr_matrix:
        if self._tree is None:
            import scipy.sparse
            from scipy.sparse.csgraph import minimum_spanning_tree

            cap = np.minimum(self.d_star[self.edge_u], self.d_star[self.edge_v])
            top = float(cap.max(initial=0.0))
            w = (top - cap) + 1e-9 * (1.0 + top)  # positive: csgraph drops zeros
            mat = scipy.sparse.csr_matrix((w, (self.edge_u, self.edge_v)),
                                          shape=(self.size, self.size))
            self._tree = minimum_spanning_tree(mat).tocsr()
        return self._tree


def cheapest_route(mat: scipy.sparse.csr_matrix, starts: np.ndarray, w_start: np.ndarray,
                   ends: np.ndarray, w_end: np.ndarray) -> tuple[list[int], float] | None:
    """The cheapest path through the symmetric graph ``mat`` (N x N) that enters it at one
    of ``starts`` (paying ``w_start``) and leaves it at one of ``ends`` (paying ``w_end``):
    one directed Dijkstra from a virtual node N joined to the starts (its row appended to
    the CSR arrays, the graph itself not rebuilt), then the best end by its total.

    Returns
    -------
    tuple or None
        (the grid nodes from a start to an end, the total cost), None if no end is reached.

    Examples
    --------
    >>> import scipy.sparse
    >>> m = scipy.sparse.csr_matrix(([1.0, 1.0, 1.0, 1.0], ([0, 1, 1, 2], [1, 0, 2, 1])),
    ...                             shape=(3, 3))       # a path 0 - 1 - 2
    >>> cheapest_route(m, np.array([0, 2]), np.array([5.0, 0.5]), np.array([0]),
    ...                np.array([0.0]))
    ([2, 1, 0], 2.5)
    >>> cheapest_route(m, np.array([2, 2]), np.array([9.0, 0.5]), np.array([0, 1]),
    ...                np.array([4.0, 0.25]))        # a start twice: its cheaper entry
    ([2, 1], 1.75)
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    n = mat.shape[0]
    order = np.lexsort((w_start, starts))  # by node, the cheapest entry of each first
    starts, w_start = starts[order], w_start[order]
    first = np.concatenate([[True], starts[1:] != starts[:-1]])  # CSR would add duplicates
    starts, w_start = starts[first], np.maximum(w_start[first], 1e-15)
    ext = csr_matrix((np.concatenate([mat.data, w_start]),
                      np.concatenate([mat.indices, starts]),
                      np.concatenate([mat.indptr, [mat.indptr[-1] + starts.size]])),
                     shape=(n + 1, n + 1))
    dist, pred = dijkstra(ext, directed=True, indices=n, return_predecessors=True)
    total = dist[ends] + w_end
    if total.size == 0 or not np.isfinite(total.min()):
        return None
    k = int(np.argmin(total))
    return predecessor_path(pred, n, int(ends[k]))[1:], float(total[k])


def predecessor_path(pred: np.ndarray, s: int, t: int) -> list[int]:
    """Nodes from s to t following a predecessor array (scipy csgraph's), t reached."""
    out = [int(t)]
    while out[-1] != s:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def fine_grid(fw: ForceWorkspace, level: int = GRID_LEVEL) -> FineGrid:
    """The :class:`FineGrid` of ``fw`` with 2^level points per axis (at least one per finest
    cell), built on first use and kept with the FW."""
    level = max(fw.depth, int(level))
    return fw.derived(f"fine_grid_{level}", lambda f: FineGrid(f, level))

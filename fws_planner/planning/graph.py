"""The search graph of a force workspace: feasible leaves and their face neighbours.

Nodes are the indices of the FEASIBLE leaves of a :class:`~fws_planner.core.tree.ForceWorkspace`.
Two leaves are joined when their boxes share a face, i.e. an (n-1)-dimensional piece of
boundary, whatever their tree levels (a big cell next to many small ones gets an edge to
each). Periodic axes wrap: a leaf touching q_j = upper_j is a neighbour of the leaves
touching q_j = lower_j (the +-pi seam of an angle).

Neighbour finding works on the dyadic integer coordinates of the finest level D: a leaf
at level l with index i spans [i 2^(D-l), (i+1) 2^(D-l)) per axis. For every feasible leaf
and every axis and side, one *probe* cell of the finest grid just across the face (at the
face's low corner) is located among all leaves. If the leaf found is at the same or a
coarser level, it covers the whole face (dyadic alignment), so the pair is an edge. If it
is finer, the pair is found by the finer leaf's own probe from the other side. Every
adjacent pair has a smaller-or-equal member, so every edge is found: 2n probes per leaf,
located level by level with one ``searchsorted`` each, all vectorised.

:func:`neighbour_pairs_reference` is the slow, obviously correct route (a pairwise box
test) that the tests compare against.

Edge attributes: ``distance`` = body travel between the cell centres (m) and ``margin`` =
the design note's weight ``distance * ((W/d1* + W/d2*) / 2) ** 5`` (alpha = 5). Node
attributes: ``centre`` (rad), ``body`` (m, stance frame), ``d_star`` (N), ``level``.

The graph is built once per FW and cached with it (a weak-keyed dictionary, so it dies
with the FW). Treat it as read-only.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=5)
>>> g = search_graph(fw)
>>> g is search_graph(fw)
True
>>> sorted(g.graph["edge_u"].shape) == [g.number_of_edges()]
True
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import linear_index

if TYPE_CHECKING:
    from fws_planner.core.tree import ForceWorkspace

#: Default alpha of the ``margin`` edge attribute (the paper's value).
DEFAULT_ALPHA = 5.0


def finest_bounds(fw: ForceWorkspace) -> tuple[np.ndarray, np.ndarray]:
    """Integer boxes [lo, hi) of every leaf on the finest grid of ``fw``: two (N, n) arrays."""
    shift = (fw.depth - fw.level.astype(np.int64))[:, None]
    lo = fw.index.astype(np.int64) << shift
    hi = (fw.index.astype(np.int64) + 1) << shift
    return lo, hi


class IntegerLocator:
    """Leaf containing each cell of the finest grid (integer coordinates), vectorised."""

    def __init__(self, fw: ForceWorkspace) -> None:
        self.depth = fw.depth
        self.tables = []
        for lev in np.unique(fw.level):
            rows = np.nonzero(fw.level == lev)[0]
            keys = linear_index(fw.index[rows].astype(np.int64), 1 << int(lev))
            order = np.argsort(keys)
            self.tables.append((int(lev), keys[order], rows[order]))

    def __call__(self, cell: np.ndarray) -> np.ndarray:
        """Leaf row of each finest cell (M, n) (coordinates in [0, 2^D)); -1 if none."""
        out = np.full(cell.shape[0], -1, dtype=np.int64)
        for lev, keys, rows in self.tables:
            key = linear_index(cell >> (self.depth - lev), 1 << lev)
            pos = np.clip(np.searchsorted(keys, key), 0, len(keys) - 1)
            hit = (keys[pos] == key) & (out < 0)
            out[hit] = rows[pos[hit]]
        return out


def neighbour_pairs(fw: ForceWorkspace) -> np.ndarray:
    """Face-adjacent pairs (E, 2) of feasible leaves (rows of ``fw``), i < j, sorted."""
    n = fw.model.dim
    size = 1 << fw.depth
    feas = np.nonzero(fw.label == FEASIBLE)[0]
    if feas.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    lo, hi = finest_bounds(fw)
    locate = IntegerLocator(fw)
    found_a, found_b = [], []
    for j in range(n):
        for side in (-1, 1):
            probe = lo[feas].copy()
            probe[:, j] = hi[feas, j] if side > 0 else lo[feas, j] - 1
            if fw.model.periodic[j]:
                probe[:, j] %= size
                ok = np.ones(feas.size, dtype=bool)
            else:
                ok = (probe[:, j] >= 0) & (probe[:, j] < size)
            other = np.full(feas.size, -1, dtype=np.int64)
            other[ok] = locate(probe[ok])
            good = other >= 0
            good[good] = (fw.label[other[good]] == FEASIBLE) & (
                fw.level[other[good]] <= fw.level[feas[good]]) & (other[good] != feas[good])
            found_a.append(feas[good])
            found_b.append(other[good])
    a = np.concatenate(found_a)
    b = np.concatenate(found_b)
    pairs = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1)
    if pairs.shape[0] == 0:
        return pairs.reshape(0, 2)
    return np.unique(pairs, axis=0)


def neighbour_pairs_reference(fw: ForceWorkspace) -> np.ndarray:
    """Slow reference: every pair of feasible boxes tested for a shared face.

    Boxes i and k share a face when, on exactly one axis, they touch (hi_i = lo_k or
    hi_k = lo_i, or across the seam of a periodic axis) and, on every other axis, their
    open intervals overlap. Quadratic in the number of feasible leaves: tests only.
    """
    size = 1 << fw.depth
    feas = [int(i) for i in np.nonzero(fw.label == FEASIBLE)[0]]
    lo, hi = finest_bounds(fw)
    periodic = fw.model.periodic
    out = []
    for x, i in enumerate(feas):
        for k in feas[x + 1:]:
            touch = overlap = 0
            for j in range(fw.model.dim):
                a0, a1, b0, b1 = lo[i, j], hi[i, j], lo[k, j], hi[k, j]
                if a0 < b1 and b0 < a1:
                    overlap += 1
                elif a1 == b0 or b1 == a0 or (
                        periodic[j] and ((a1 == size and b0 == 0) or (b1 == size and a0 == 0))):
                    touch += 1
            if touch == 1 and overlap == fw.model.dim - 1:
                out.append((i, k))
    return np.array(sorted(out), dtype=np.int64).reshape(-1, 2)


def margin_weights(distance: np.ndarray, d_u: np.ndarray, d_v: np.ndarray,
                   alpha: float = DEFAULT_ALPHA) -> np.ndarray:
    """The design note's margin weight ``distance * ((1/d_u + 1/d_v) / 2) ** alpha`` (m, as
    ``distance``).

    ``d_u``, ``d_v`` are non-dimensional margins d*/W (> 0) at the two cell centres.

    >>> float(margin_weights(np.array([2.0]), np.array([1.0]), np.array([1.0]))[0])
    2.0
    """
    return distance * (0.5 * (1.0 / d_u + 1.0 / d_v)) ** alpha


def build_search_graph(fw: ForceWorkspace) -> nx.Graph:
    """Build (without caching) the search graph of ``fw``; see the module docstring."""
    pairs = neighbour_pairs(fw)
    feas = np.nonzero(fw.label == FEASIBLE)[0]
    centres = fw.centres
    body = np.asarray(fw.model.body_position(centres), dtype=float)
    u, v = pairs[:, 0], pairs[:, 1]
    dist = np.linalg.norm(body[u] - body[v], axis=-1)
    scale = float(getattr(fw.model, "force_scale", 1.0))
    dn = fw.d_star / scale
    marg = margin_weights(dist, dn[u], dn[v]) if pairs.size else dist
    g = nx.Graph()
    g.add_nodes_from(
        (int(i), {"centre": centres[i], "body": body[i], "d_star": float(fw.d_star[i]),
                  "level": int(fw.level[i])})
        for i in feas
    )
    g.add_edges_from(
        (int(a), int(b), {"distance": float(d), "margin": float(m)})
        for a, b, d, m in zip(u, v, dist, marg)
    )
    # array views for vectorised consumers (the planner's Dijkstra)
    g.graph.update(edge_u=u, edge_v=v, edge_distance=dist, nodes=feas, depth=fw.depth)
    return g


def search_graph(fw: ForceWorkspace) -> nx.Graph:
    """The search graph of ``fw``, built on first use and cached with the FW."""
    return fw.derived("search_graph", build_search_graph)


def components(fw: ForceWorkspace) -> np.ndarray:
    """Connected-component label of every leaf of ``fw`` (-1 for non-feasible leaves)."""
    return fw.derived("components", _components)


def _components(fw: ForceWorkspace) -> np.ndarray:
    g = search_graph(fw)
    return connected_labels(fw.n_leaves, g.graph["edge_u"], g.graph["edge_v"],
                            fw.label == FEASIBLE)


def connected_labels(n: int, u: np.ndarray, v: np.ndarray, members: np.ndarray) -> np.ndarray:
    """Connected-component labels of an undirected graph: the one component routine.

    Parameters
    ----------
    n : int
        Number of nodes (0 .. n-1).
    u, v : numpy.ndarray
        Edge end points, (E,) integer arrays.
    members : numpy.ndarray
        (n,) bool: the nodes to label (edges should join members only).

    Returns
    -------
    numpy.ndarray
        (n,) int64: 0, 1, ... per component of the members (numbered by their smallest
        node), -1 elsewhere.

    Examples
    --------
    >>> connected_labels(5, np.array([0, 3]), np.array([1, 4]), np.array([1, 1, 0, 1, 1], bool))
    array([ 0,  0, -1,  1,  1])
    """
    import scipy.sparse
    import scipy.sparse.csgraph

    u, v = np.asarray(u, dtype=np.int64), np.asarray(v, dtype=np.int64)
    adj = scipy.sparse.coo_matrix((np.ones(u.size, dtype=np.int8), (u, v)), shape=(n, n))
    _, lab = scipy.sparse.csgraph.connected_components(adj, directed=False)
    out = np.full(n, -1, dtype=np.int64)
    members = np.asarray(members, dtype=bool)
    out[members] = np.unique(lab[members], return_inverse=True)[1]
    return out


def grid_components(mask: np.ndarray, periodic: Sequence[bool]) -> np.ndarray:
    """Connected components (face neighbours) of the true cells of a grid whose periodic
    axes wrap around, by :func:`connected_labels`.

    Parameters
    ----------
    mask : numpy.ndarray
        Boolean grid, one axis per C-space axis.
    periodic : sequence of bool
        Per axis: whether its first and last layers are neighbours.

    Returns
    -------
    numpy.ndarray
        Component label (0, 1, ...) per grid point, -1 where ``mask`` is false.

    Examples
    --------
    >>> m = np.array([[1, 0, 1], [0, 0, 0], [1, 0, 1]], dtype=bool)
    >>> int(grid_components(m, (True, True)).max()) + 1, int(grid_components(m, (0, 0)).max()) + 1
    (1, 4)
    """
    mask = np.asarray(mask, dtype=bool)
    index = np.arange(mask.size, dtype=np.int64).reshape(mask.shape)
    us, vs = [], []
    for ax, per in enumerate(periodic):
        nb = np.roll(index, -1, axis=ax)
        both = mask & np.roll(mask, -1, axis=ax)
        if not per:  # the last layer has no neighbour beyond it
            last = [slice(None)] * mask.ndim
            last[ax] = -1
            both[tuple(last)] = False
        us.append(index[both])
        vs.append(nb[both])
    lab = connected_labels(mask.size, np.concatenate(us), np.concatenate(vs), mask.reshape(-1))
    return lab.reshape(mask.shape)

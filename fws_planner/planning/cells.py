"""Point location for the planner: the leaf of many configurations at once, in O(1) each.

:class:`PlannerCells` keeps, per FW, a dense raster of the finest grid (leaf row per
finest cell; when it has at most ``RASTER_LIMIT`` cells), the feasible mask, 1/d* per
leaf and the sparse adjacency of the search graph under each weight. It is derived data
of the FW (:meth:`~fws_planner.core.tree.ForceWorkspace.derived`): built once, kept with it.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table2")), depth=5)
>>> cells = planner_cells(fw)
>>> q = fw.centres[:3]
>>> bool((cells.leaf(fw, q) == fw.locate(q)).all())
True
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

from fws_planner.core.angles import wrap_into
from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import linear_index
from fws_planner.planning import graph as fwgraph

if TYPE_CHECKING:
    import scipy.sparse

    from fws_planner.core.tree import ForceWorkspace

#: Dense raster for point location when it has at most this many finest cells.
RASTER_LIMIT = 1 << 18


class PlannerCells:
    """Per-FW helpers for the planner: fast leaf lookup of points, finest side."""

    def __init__(self, fw: ForceWorkspace) -> None:
        model = fw.model
        self.lower = np.asarray(model.lower, dtype=float)
        self.span = np.asarray(model.upper, dtype=float) - self.lower
        self.size = 1 << fw.depth
        self.finest = self.span / self.size
        self.step = float(np.min(self.finest)) / 4.0
        self.feasible = fw.label == FEASIBLE
        scale = float(getattr(model, "force_scale", 1.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            self.inv_d = np.where(self.feasible, scale / fw.d_star, np.inf)
        self.raster = None
        if self.size ** model.dim <= RASTER_LIMIT:
            grid = np.stack(np.meshgrid(*[np.arange(self.size)] * model.dim, indexing="ij"),
                            axis=-1).reshape(-1, model.dim)
            self.raster = fwgraph.IntegerLocator(fw)(grid.astype(np.int64))
        self.scale = scale
        self.d_star = np.array(fw.d_star, dtype=float)
        self.centres = np.array(fw.centres, dtype=float)

        self.periodic = np.asarray(model.periodic, dtype=bool)
        self.nodes = np.nonzero(self.feasible)[0]
        self._locator = fwgraph.IntegerLocator(fw) if self.raster is None else None
        self._matrices: dict = {}

    def matrix(self, g: nx.Graph, weight: str, alpha: float) -> scipy.sparse.csr_matrix:
        """Sparse (compact node index) adjacency of the search graph under ``weight``."""
        key = (weight, alpha)
        m = self._matrices.get(key)
        if m is None:
            import scipy.sparse

            eu, ev = g.graph["edge_u"], g.graph["edge_v"]
            w = np.asarray(g.graph["edge_distance"], dtype=float)
            if weight == "margin":
                dn = self.d_star / self.scale
                w = fwgraph.margin_weights(w, dn[eu], dn[ev], alpha)
            # csgraph drops explicit zeros: a zero-length edge must still be an edge
            w = np.maximum(w, 1e-15)
            u, v = np.searchsorted(self.nodes, eu), np.searchsorted(self.nodes, ev)
            n = self.nodes.size
            m = scipy.sparse.csr_matrix((w, (u, v)), shape=(n, n))
            self._matrices[key] = m
        return m

    def leaf_of_cells(self, cell: np.ndarray) -> np.ndarray:
        """Leaf row of each finest cell (m, n) (integer coordinates; periodic axes wrapped,
        -1 for a cell outside a bounded axis)."""
        cell = np.array(cell, dtype=np.int64, copy=True).reshape(-1, self.lower.size)
        cell[:, self.periodic] %= self.size
        inside = np.all((cell >= 0) & (cell < self.size), axis=1)
        out = np.full(cell.shape[0], -1, dtype=np.int64)
        if self.raster is not None:
            out[inside] = self.raster[linear_index(cell[inside], self.size)]
        else:
            out[inside] = self._locator(cell[inside])
        return out

    def feasible_cells(self, cell: np.ndarray) -> np.ndarray:
        """Whether each finest cell (m, n) (integer coordinates) lies in a feasible leaf."""
        leaf = self.leaf_of_cells(cell)
        return (leaf >= 0) & self.feasible[np.maximum(leaf, 0)]

    def leaf(self, fw: ForceWorkspace, q: np.ndarray) -> np.ndarray:
        """Leaf row of each point q (m, n) (rad, any angles; periodic axes wrapped)."""
        if self.raster is None:
            return fw.locate(q)
        q = wrap_into(fw.model, q)
        cell = np.floor((q - self.lower) / self.finest).astype(np.int64)
        cell = np.clip(cell, 0, self.size - 1)
        return self.raster[linear_index(cell, self.size)]


def planner_cells(fw: ForceWorkspace) -> PlannerCells:
    """The :class:`PlannerCells` of ``fw``, built on first use and kept with the FW."""
    return fw.derived("planner_cells", PlannerCells)

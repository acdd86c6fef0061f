"""The FW seen in body space: the position (X, Y) of joint 2 in ``world`` (Figure 8).

For a body position the left limb has two inverse-kinematic branches, elbow ``down``
(knee clockwise of C_L -> X) and ``up``; each branch is one configuration q, whose leaf
of the tree gives the label. A body-space map is therefore one raster per branch.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
>>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=5)
>>> bm = body_map(fw, resolution=0.01)
>>> bm.category.shape == (bm.y.size, bm.x.size)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core.robot import BIND_JOINT, BIND_KINEMATIC, FEASIBLE, INFEASIBLE, is_geometric

if TYPE_CHECKING:
    from fws_planner.core.tree import ForceWorkspace

#: Display categories, the colours of the figures: out of reach, a force obstacle (torque or
#: friction binds), feasible, mixed (unresolved), a joint-range obstacle, a geometric
#: obstacle (a wall, an obstacle or the other limb in the way).
OUT_OF_REACH, OBSTACLE, FREE, UNRESOLVED, JOINT_RANGE, GEOMETRIC = 0, 1, 2, 3, 4, 5
CATEGORY_NAMES = ("out of reach", "force obstacle", "feasible", "mixed",
                  "joint-range obstacle", "geometric obstacle")


def leaf_categories(fw: ForceWorkspace) -> np.ndarray:
    """Per leaf: OUT_OF_REACH, OBSTACLE (force), FREE, UNRESOLVED, JOINT_RANGE or GEOMETRIC
    (an infeasible leaf by what binds at its centre)."""
    cat = np.full(fw.n_leaves, UNRESOLVED, dtype=np.int8)
    cat[fw.label == FEASIBLE] = FREE
    inf = fw.label == INFEASIBLE
    cat[inf] = OBSTACLE
    cat[inf & (fw.binding == BIND_KINEMATIC)] = OUT_OF_REACH
    cat[inf & (fw.binding == BIND_JOINT)] = JOINT_RANGE
    cat[inf & is_geometric(fw.binding)] = GEOMETRIC
    return cat


@dataclass(frozen=True, repr=False)
class BodyMap:
    """A raster of the FW over body positions (m, in ``world``).

    Attributes
    ----------
    x, y: cell-centre coordinates of the raster columns / rows (m).
    category: (ny, nx) display category; OUT_OF_REACH where limb 1 cannot reach.
    label: (ny, nx) tree label (INFEASIBLE where limb 1 cannot reach).
    leaf: (ny, nx) leaf index, -1 where limb 1 cannot reach.
    q: (ny, nx, 2) configuration of each raster cell (rad), NaN out of reach.
    elbow: the left limb's branch.
    resolution: raster cell size (m).

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=4)
    >>> m = body_map(fw, resolution=0.02)
    >>> m.category.shape == (m.y.size, m.x.size), m.area(FREE) >= 0
    (True, True)
    """

    x: np.ndarray
    y: np.ndarray
    category: np.ndarray
    label: np.ndarray
    leaf: np.ndarray
    q: np.ndarray
    elbow: str
    resolution: float

    def __repr__(self) -> str:
        ny, nx = self.category.shape
        return (f"BodyMap({nx}x{ny} cells of {self.resolution:g} m, elbow={self.elbow!r}, "
                f"free={self.area(FREE):.4g} m^2)")

    @property
    def extent(self) -> tuple[float, float, float, float]:
        r = 0.5 * self.resolution
        return (self.x[0] - r, self.x[-1] + r, self.y[0] - r, self.y[-1] + r)

    def area(self, category: int) -> float:
        """Body-space area (m^2) of raster cells in ``category``."""
        return float((self.category == category).sum()) * self.resolution**2


def body_map(fw: ForceWorkspace, resolution: float = 0.005, elbow: str = "down",
             y_offset: float = 0.0, x_offset: float = 0.0) -> BodyMap:
    """The FW of a climber stance as a raster over body positions (one sheet of the left limb).

    The raster covers the disc limb 1 can reach, |X - C_L| <= a + b; each cell takes the
    label of the leaf its configuration (left limb on the ``elbow`` branch) lies in.

    Parameters
    ----------
    fw : ForceWorkspace
        The FW of a climber stance (its model needs ``params`` and ``ik_body``).
    resolution : float
        Raster cell size (m).
    elbow : str
        Branch of the left limb, ``"down"`` or ``"up"``.
    y_offset, x_offset : float
        Position of the stance's left contact in ``world`` (m).

    Returns
    -------
    BodyMap
        Categories, labels, leaves and configurations per raster cell.

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=5)
    >>> m = body_map(fw, resolution=0.01)
    >>> m
    BodyMap(61x61 cells of 0.01 m, elbow='down', free=... m^2)
    >>> m.area(FREE) > 0
    True
    """
    p = fw.model.params
    reach = p.a + p.b
    n = max(2, int(np.ceil(2 * reach / resolution)))
    xs = -reach + resolution * (np.arange(n) + 0.5)
    ys = -reach + resolution * (np.arange(n) + 0.5)
    X, Y = np.meshgrid(xs, ys)
    q = fw.model.ik_body(np.stack([X, Y], axis=-1), elbow=elbow)
    ok = np.all(np.isfinite(q), axis=-1)
    leaf = np.full(X.shape, -1, dtype=np.int64)
    leaf[ok] = fw.locate(q[ok])
    cats = leaf_categories(fw)
    category = np.full(X.shape, OUT_OF_REACH, dtype=np.int8)
    category[ok] = cats[leaf[ok]]
    label = np.full(X.shape, INFEASIBLE, dtype=np.int8)
    label[ok] = fw.label[leaf[ok]]
    return BodyMap(xs + x_offset, ys + y_offset, category, label, leaf, q, elbow, resolution)

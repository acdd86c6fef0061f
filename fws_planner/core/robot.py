"""The small interface between a robot model and the tree, margin and planner.

A model describes one stance of one robot: a box-shaped configuration space, a signed
kinematic reach, optional joint ranges, and the force constraints written in the
coordinates of the (here one-dimensional) null space of its equilibrium matrix:

    G_k(q) * lam <= R_k(q),   k = 1..K,   lam in newtons along an orthonormal basis.

A new robot adds a module implementing :class:`RobotModel`; neither the tree nor the
planner changes. :mod:`fws_planner.core.climber` is the reference robot and
:mod:`fws_planner.core.analytic` an n-dimensional test model.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Protocol, runtime_checkable

import numpy as np

from fws_planner.core.interval import Interval


class Label(IntEnum):
    """Label of a cell of the 2^n-tree, as stored in :attr:`ForceWorkspace.label` (int8).

    ``INFEASIBLE``: no configuration in the cell satisfies every limit; ``FEASIBLE``: every
    configuration does (proven by the cell tests); ``MIXED``: undecided at this depth, never
    planned through.

    Examples
    --------
    >>> Label.FEASIBLE == 1, Label(2).name
    (True, 'MIXED')
    """

    INFEASIBLE = 0
    FEASIBLE = 1
    MIXED = 2


INFEASIBLE, FEASIBLE, MIXED = Label.INFEASIBLE, Label.FEASIBLE, Label.MIXED
#: JSON names of the labels.
LABEL_NAMES = {INFEASIBLE: "infeasible", FEASIBLE: "feasible", MIXED: "mixed"}

#: Binding codes below zero are not force rows.
BIND_NONE, BIND_KINEMATIC, BIND_JOINT = -1, -2, -3
#: Geometric binding codes: a joint in the left or right wall, the two limbs touching.
BIND_WALL_LEFT, BIND_WALL_RIGHT, BIND_LIMB_CONTACT = -4, -5, -6
#: A link touches obstacle k of the model's world: code ``BIND_OBSTACLE - k``.
BIND_OBSTACLE = -100
#: Names of the non-force binding codes (obstacles: ``"obstacle"``).
BIND_NAMES = {BIND_KINEMATIC: "kinematic", BIND_JOINT: "joint_limit",
              BIND_WALL_LEFT: "wall_left", BIND_WALL_RIGHT: "wall_right",
              BIND_LIMB_CONTACT: "limb_contact"}


def is_geometric(code: np.ndarray | int) -> np.ndarray:
    """Whether binding codes are geometric (walls, obstacles, limb contact).

    >>> bool(is_geometric(BIND_WALL_LEFT)), bool(is_geometric(BIND_OBSTACLE - 2))
    (True, True)
    >>> bool(is_geometric(BIND_JOINT)), bool(is_geometric(3))
    (False, False)
    """
    c = np.asarray(code)
    return ((c <= BIND_WALL_LEFT) & (c >= BIND_LIMB_CONTACT)) | (c <= BIND_OBSTACLE)


def geometry_ok(model: RobotModel, q: np.ndarray) -> np.ndarray:
    """True where configurations q (..., n) (rad) are clear of every geometric limit.

    >>> from fws_planner import BallModel
    >>> bool(geometry_ok(BallModel(dim=2), np.zeros(2)))
    True
    """
    q = np.asarray(q, dtype=float)
    codes = getattr(model, "geometry_binding", None)
    if codes is None:
        return np.ones(q.shape[:-1], dtype=bool)
    return np.asarray(codes(q)) == BIND_NONE


@runtime_checkable
class RobotModel(Protocol):
    """What the tree, the margin routes and the planner need from a robot (one stance).

    A new robot is one module with a class that has these attributes and methods; the
    tree, the margin routes, the graph and the planner use nothing else. The planner and
    the body-space maps also use ``ik_body`` and ``contact_report`` where a model has them.

    A robot that lives among geometric limits (walls, obstacles, its own limbs) also has

    * ``geometry_binding(q)``: the geometric limit violated at configurations q (..., n)
      (rad): BIND_NONE where clear, else BIND_WALL_LEFT, BIND_WALL_RIGHT,
      ``BIND_OBSTACLE - k`` (obstacle k) or BIND_LIMB_CONTACT (int16 array (...));
    * ``geometry_box(lo, hi)``: the label of the geometric test over boxes (M, n) (rad):
      FEASIBLE only if every configuration of the box is clear, INFEASIBLE only if none is;
    * ``obstacle_names``: the names of its obstacles, by index k.

    A model without them has no geometric limits (:func:`geometry_ok` is then all true).

    Examples
    --------
    >>> from fws_planner import BallModel, ClimberParams, PlanarClimber
    >>> isinstance(PlanarClimber(ClimberParams.from_name("table1")), RobotModel)
    True
    >>> isinstance(BallModel(dim=3), RobotModel)
    True
    """

    #: Dimension n of the configuration space.
    dim: int
    #: Root box of the configuration space, arrays of shape (n,) (rad).
    lower: np.ndarray
    upper: np.ndarray
    #: Per axis: whether the axis wraps around (period ``upper - lower``).
    periodic: tuple[bool, ...]
    #: Name of each force row (length K), e.g. ``"actuator_1"``; rows may share a name.
    row_names: tuple[str, ...]
    #: Force scale (N) that makes d* non-dimensional (the climber's weight W).
    force_scale: float

    def body_position(self, q: np.ndarray) -> np.ndarray:
        """Body position for configurations ``q`` of shape (..., n): shape (..., 2) (m)."""
        ...

    def reach(self, q: np.ndarray) -> np.ndarray:
        """Signed kinematic margin (m): > 0 inside the kinematic workspace, shape (...)."""
        ...

    def reach_box(self, lo: np.ndarray, hi: np.ndarray) -> Interval:
        """Enclosure of :meth:`reach` (m) over boxes ``[lo, hi]`` of shape (M, n) (rad)."""
        ...

    def joint_ok(self, q: np.ndarray) -> np.ndarray:
        """True where every joint is inside its range, shape (...)."""
        ...

    def joint_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Label (INFEASIBLE/FEASIBLE/MIXED) of the joint-range test over boxes (M, n) (rad)."""
        ...

    def rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force rows (G, R) at configurations ``q`` (..., n) (rad): two arrays (..., K).

        Only meaningful where :meth:`reach` > 0.
        """
        ...

    def rows_box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[Interval, Interval]:
        """Enclosures of G and R over boxes (M, n) (rad) inside the kinematic workspace."""
        ...

    def lp_rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference route: rows (K, k) and right-hand sides (K,) at one configuration (rad),
        derived independently (e.g. from the equilibrium matrix by pinv / null_space)."""
        ...

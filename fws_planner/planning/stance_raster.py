"""The body-space raster of transfer regions and the pointwise data of a stance on it.

Transfer regions are sets of points of one raster in ``world`` (:class:`Raster`: columns
between the walls, rows at multiples of the resolution), so that two stances compare on
the same points. For each stance and point, for either branch of the left limb (elbow
down / up), a :class:`Record` holds the configuration q (rad, the stance's chart) and d*
(N) evaluated pointwise (:func:`pointwise_record`); it depends on the stance's model and
on where its left contact falls between two rows only, so translated stances share it.
:func:`component_labels` places the points in the feasible cells of the stance's FW.

Example
-------
>>> from fws_planner import ClimberParams, PlanarClimber
>>> rec = pointwise_record(PlanarClimber(ClimberParams.from_name("table3")),
...                        Raster(1.0, 0.1, 1.0), 0.0)
>>> rec.d.shape, rec.q.shape, rec.feasible
((23, 10, 2), (23, 10, 2, 2), True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from fws_planner.core import margin
from fws_planner.planning.cells import planner_cells
from fws_planner.planning.graph import components

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.tree import ForceWorkspace


@dataclass(frozen=True)
class Raster:
    """The body-space raster of transfer regions in ``world``.

    Attributes
    ----------
    L : float
        Wall separation (m): columns at ``(i + 0.5) * L / nx``.
    res : float
        Row spacing (m): rows at ``(j + 0.5) * res``, j any integer.
    reach : float
        Limb reach a + b (m): a stance's rows lie within it of its left contact.

    Examples
    --------
    >>> r = Raster(1.0, 0.25, 0.5)
    >>> r.nx, r.K, r.xs.tolist(), r.row_y(np.array([0, -1])).tolist()
    (4, 3, [0.125, 0.375, 0.625, 0.875], [0.125, -0.125])
    >>> r.base(0.6)
    (2, 0.4)
    """

    L: float
    res: float
    reach: float
    nx: int = field(init=False, repr=False, compare=False)
    K: int = field(init=False, repr=False, compare=False)
    xs: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        nx = max(1, round(self.L / self.res))
        object.__setattr__(self, "nx", nx)
        object.__setattr__(self, "K", math.ceil(self.reach / self.res) + 1)
        object.__setattr__(self, "xs", (np.arange(nx) + 0.5) * (self.L / nx))

    def row_y(self, j: np.ndarray | int) -> np.ndarray:
        """World height (m) of row j."""
        return (np.asarray(j) + 0.5) * self.res

    def base(self, y_left: float) -> tuple[int, float]:
        """The row below the left contact and the contact's fraction of a row above it."""
        b = math.floor(y_left / self.res + 1e-9)
        return b, round(max(0.0, y_left / self.res - b), 9)

    def size(self) -> int:
        """Points x branches of one stance record."""
        return (2 * self.K + 1) * self.nx * 2


@dataclass(frozen=True)
class Record:
    """Pointwise data of one stance on its rows: q (R, nx, 2, 2) (rad; axis 2 the left
    elbow, down then up) and d (R, nx, 2) (N; -inf where out of reach, outside a joint
    range or d* <= 0)."""

    q: np.ndarray
    d: np.ndarray
    feasible: bool = field(init=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "feasible", bool(np.isfinite(self.d).any()))


def pointwise_record(model: PlanarClimber, raster: Raster, frac: float) -> Record:
    """q and pointwise d* of ``model`` on rows -K..K around a left contact ``frac`` of a
    row above its base row."""
    k = np.arange(-raster.K, raster.K + 1)
    y_local = (k + 0.5 - frac) * raster.res
    X, Y = np.meshgrid(raster.xs, y_local)
    pts = np.stack([X.ravel(), Y.ravel()], axis=-1)
    # the right limb must reach too: |X - C_R| <= a + b (cheap, before any IK)
    near = np.hypot(pts[:, 0] - model.params.L, pts[:, 1] - model.params.h) <= raster.reach
    q = np.full((pts.shape[0], 2, 2), np.nan)
    if near.any():
        q[near] = np.stack([model.ik_body(pts[near], elbow="down"),
                            model.ik_body(pts[near], elbow="up")], axis=1)
    flat = q.reshape(-1, 2)
    d = np.full(flat.shape[0], -np.inf)
    ok = np.nonzero(np.all(np.isfinite(flat), axis=-1))[0]
    if ok.size:
        with np.errstate(invalid="ignore"):
            ok = ok[model.reach(flat[ok]) > 0]
    if ok.size:
        qo = flat[ok]
        dd = margin.evaluate(model, qo).d_star
        with np.errstate(invalid="ignore"):
            good = margin.admissible(model, qo) & np.isfinite(dd) & (dd > 0)
        d[ok[good]] = dd[good]
    shape = (k.size, raster.nx, 2)
    return Record(q.reshape(*shape, 2), d.reshape(shape))


def component_labels(fw: ForceWorkspace, record: Record) -> np.ndarray:
    """Component of the feasible cell each record point lies in (-1: none)."""
    cells = planner_cells(fw)
    comp = components(fw)
    flat_q = record.q.reshape(-1, 2)
    lab = np.full(flat_q.shape[0], -1, dtype=np.int64)
    ok = np.nonzero(np.isfinite(record.d.reshape(-1)))[0]
    if ok.size:
        leaf = cells.leaf(fw, flat_q[ok])
        lab[ok] = np.where(cells.feasible[leaf], comp[leaf], -1)
    return lab.reshape(record.d.shape)


def feasible_at(fw: ForceWorkspace, y_left: float, bodies: np.ndarray) -> np.ndarray:
    """True where a body position (m, ``world``; (n, 2)) of the stance whose left contact
    is at ``y_left`` (m) lies in a feasible cell of its FW, with either left-limb branch.

    >>> from fws_planner import ClimberParams, PlanarClimber, build_force_workspace
    >>> fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table3")), depth=5)
    >>> feasible_at(fw, 1.0, np.array([[0.5, 1.6], [0.5, 9.0]])).tolist()
    [True, False]
    """
    cells = planner_cells(fw)
    local = np.asarray(bodies, dtype=float) - np.array([0.0, float(y_left)])
    out = np.zeros(local.shape[0], dtype=bool)
    for elbow in ("down", "up"):
        q = fw.model.ik_body(local, elbow=elbow)
        ok = np.nonzero(np.all(np.isfinite(q), axis=-1))[0]
        if ok.size:
            out[ok] |= cells.feasible[cells.leaf(fw, q[ok])]
    return out

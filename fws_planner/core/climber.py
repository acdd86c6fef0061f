"""The reference robot: the planar two-limb climber braced between two walls.

Implements :class:`~fws_planner.core.robot.RobotModel` for one stance (contacts at (0, 0) and
(L, h) in the stance frame) and one pose P of limb 2. C-space: q = (q1, q2) in
[-pi, pi)^2, both axes periodic.

Example
-------
>>> import numpy as np
>>> from fws_planner.core.params import ClimberParams
>>> m = PlanarClimber(ClimberParams.from_name("table1"), pose=1)
>>> q = m.ik_body(np.array([0.152, -0.10]))
>>> bool(m.reach(q) > 0)
True
>>> [round(float(v), 6) for v in m.body_position(q)]
[0.152, -0.1]
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fws_planner.core import chain_geometry, dual, statics
from fws_planner.core import interval as iv
from fws_planner.core import kinematics as kin
from fws_planner.core.angles import wrap_angle
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import BIND_NONE, FEASIBLE, INFEASIBLE, MIXED
from fws_planner.exceptions import ParameterError


@dataclass(frozen=True)
class PlanarClimber:
    """One stance of the planar climber.

    Attributes
    ----------
    params: the robot and load (N, m, N m).
    pose: P of limb 2: 1 elbow-down (J3 clockwise of X2 -> C_R), 2 elbow-up.

    Examples
    --------
    >>> from fws_planner import ClimberParams, PlanarClimber
    >>> m = PlanarClimber(ClimberParams.from_name("table1"), pose=1)
    >>> q = m.ik_body(np.array([0.152, -0.1]))
    >>> [round(float(v), 6) for v in m.body_position(q)], bool(m.reach(q) > 0)
    ([0.152, -0.1], True)
    """

    params: ClimberParams
    pose: int = 1
    dim: int = 2
    lower: np.ndarray = field(default_factory=lambda: np.array([-np.pi, -np.pi]), repr=False)
    upper: np.ndarray = field(default_factory=lambda: np.array([np.pi, np.pi]), repr=False)
    periodic: tuple[bool, ...] = (True, True)
    row_names: tuple[str, ...] = statics.ROW_NAMES
    axis_names: tuple[str, ...] = ("q1", "q2")
    #: intersect the Lipschitz reach bound with a mean-value one (False: the paper's test)
    mean_value_reach: bool = True

    def __post_init__(self) -> None:
        if self.pose not in kin.POSE_SIGMA:
            raise ParameterError("pose", self.pose, "must be 1 (elbow-down) or 2 (elbow-up)")

    # ----------------------------------------------------------------- basics
    @property
    def force_scale(self) -> float:
        """W (N): d*/W is the non-dimensional margin."""
        return self.params.W

    @property
    def contact_right(self) -> tuple[float, float]:
        """C_R in the stance frame (m)."""
        return (self.params.L, self.params.h)

    @property
    def sigma(self) -> float:
        return kin.POSE_SIGMA[self.pose]

    def key(self) -> str:
        """Stable identifier of robot parameters, load and pose (for caches)."""
        return f"climber-{self.params.key()}-P{self.pose}"

    def points(
        self, q: np.ndarray | tuple[kin.Value, kin.Value]
    ) -> tuple[kin.Vec, kin.Vec, kin.Vec]:
        """(J1, X2, J3) (m, stance frame) for q (..., 2) arrays (rad), or for (q1, q2)
        Intervals (or Duals)."""
        p = self.params
        q1, q2 = (q[..., 0], q[..., 1]) if isinstance(q, np.ndarray) else q
        J1, X2 = kin.limb1_points(q1, q2, p.a, p.b)
        with np.errstate(invalid="ignore", divide="ignore"):
            J3 = kin.limb2_knee(X2, self.contact_right, p.a, p.b, self.sigma)
        return J1, X2, J3

    def body_position(self, q: np.ndarray) -> np.ndarray:
        """X2 (..., 2) (m) in the stance frame."""
        q = np.asarray(q, dtype=float)
        _, X2 = kin.limb1_points(q[..., 0], q[..., 1], self.params.a, self.params.b)
        return np.stack(X2, axis=-1)

    def ik_body(self, X: np.ndarray, elbow: str = "down") -> np.ndarray:
        """(q1, q2) (rad) of a body position X (..., 2) (m) in the stance frame; NaN if out of
        reach."""
        return kin.ik_limb1(X, self.params.a, self.params.b, elbow)

    # ----------------------------------------------------------------- kinematic test
    def reach(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        _, X2 = kin.limb1_points(q[..., 0], q[..., 1], self.params.a, self.params.b)
        return kin.reach_margin(X2, self.contact_right, self.params.a, self.params.b)

    def reach_box(self, lo: np.ndarray, hi: np.ndarray) -> iv.Interval:
        """Enclosure of the signed reach over boxes: the paper's Lipschitz bound intersected
        with a mean-value bound (both sound, so their intersection is).

        Lipschitz (design note, section 4): |u(s) - u(t)| <= |s - t|, so X2 moves at most
        a*w1 + b*w2 from its centre value over a box of half-widths (w1, w2), and the signed
        distance is 1-Lipschitz in X2. With equal half-widths s/2 this is the paper's B s / 2
        with B = a + b. It is tight when X2 moves straight at C_R and loose when it moves
        along a circle about C_R; the mean-value bound of d = |C_R - X2| (its interval
        gradient over the box) is tight in the second case and halves the unresolved band
        at the edge of the workspace. ``mean_value_reach=False`` keeps the paper's alone."""
        c = 0.5 * (lo + hi)
        w = 0.5 * (hi - lo)
        g = self.reach(c)
        r = self.params.a * w[..., 0] + self.params.b * w[..., 1]
        lip = iv.Interval(g - r, g + r)
        if not self.mean_value_reach:
            return lip
        # tighter where X2 moves along the circles: the mean-value form of d = |C_R - X2|
        # (interval gradient over the box), then g = min(d - |a - b|, a + b - d)
        p = self.params
        with np.errstate(invalid="ignore", divide="ignore"):
            q = dual.seed([iv.Interval(lo[:, 0], hi[:, 0]), iv.Interval(lo[:, 1], hi[:, 1])])
            _, X2 = kin.limb1_points(q[0], q[1], p.a, p.b)
            d = iv.sqrt(iv.sq(p.L - X2[0]) + iv.sq(p.h - X2[1]))
            Xc = kin.limb1_points(c[:, 0], c[:, 1], p.a, p.b)[1]
            dc = np.hypot(p.L - Xc[0], p.h - Xc[1])
            de = dual.mean_value(dc, d, w)
        inner, outer = abs(p.a - p.b), p.a + p.b
        g_lo = np.minimum(de.lo - inner, outer - de.hi)
        g_hi = np.minimum(de.hi - inner, outer - de.lo)
        ok = ~(np.isnan(g_lo) | np.isnan(g_hi))
        return iv.Interval(np.where(ok, np.maximum(lip.lo, g_lo), lip.lo),
                           np.where(ok, np.minimum(lip.hi, g_hi), lip.hi))

    # ----------------------------------------------------------------- joint ranges
    def _joint_angles(
        self, q: np.ndarray | tuple[kin.Value, kin.Value]
    ) -> tuple[kin.Value, kin.Value, kin.Value]:
        J1, X2, J3 = self.points(q)
        q1, q2 = (q[..., 0], q[..., 1]) if isinstance(q, np.ndarray) else q
        return kin.joint_angles(q1, q2, J1, X2, J3, self.contact_right)

    def joint_ok(self, q: np.ndarray) -> np.ndarray:
        p = self.params
        q = np.asarray(q, dtype=float)
        if p.joint_min is None or p.joint_max is None:
            return np.ones(q.shape[:-1], dtype=bool)
        ok = np.ones(q.shape[:-1], dtype=bool)
        with np.errstate(invalid="ignore"):
            for i, th in enumerate(self._joint_angles(q)):
                w = wrap_angle(th)
                ok &= (w >= p.joint_min[i]) & (w <= p.joint_max[i])
        return ok

    def joint_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Exact interval (rad) for joint 1 (q2 - q1); interval-arithmetic enclosures for joints
        2 and 3 (angles of interval vectors, bounded at the corners of their boxes)."""
        p = self.params
        n = lo.shape[0]
        if p.joint_min is None or p.joint_max is None:
            return np.full(n, FEASIBLE, dtype=np.int8)
        box = (iv.Interval(lo[:, 0], hi[:, 0]), iv.Interval(lo[:, 1], hi[:, 1]))
        label = np.full(n, FEASIBLE, dtype=np.int8)
        with np.errstate(invalid="ignore", divide="ignore"):
            for i, th in enumerate(self._joint_angles(box)):
                lab = _range_label(th, p.joint_min[i], p.joint_max[i])
                label = np.where(
                    (label == INFEASIBLE) | (lab == INFEASIBLE),
                    INFEASIBLE,
                    np.where((label == MIXED) | (lab == MIXED), MIXED, FEASIBLE),
                ).astype(np.int8)
        return label

    # ----------------------------------------------------------------- geometry
    @property
    def obstacle_names(self) -> tuple[str, ...]:
        """Names of the obstacles of this stance's world, by index k."""
        return tuple(o.name for o in self.params.obstacles)

    def geometry_binding(self, q: np.ndarray) -> np.ndarray:
        """Geometric limit violated at q (..., 2) (rad) (:func:`chain_geometry.binding`):
        BIND_NONE where the chain is clear of the walls, the obstacles and (with
        ``limbs_share_plane``) itself."""
        q = np.asarray(q, dtype=float)
        if not self.params.has_geometry:
            return np.full(q.shape[:-1], BIND_NONE, dtype=np.int16)
        J1, X2, J3 = (np.stack(v, axis=-1) for v in self.points(q))
        return chain_geometry.binding(J1, X2, J3, self.params)

    def geometry_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Geometric cell test over boxes (M, 2) (rad): interval enclosures of J1, X2 and J3
        (those of the force rows) into :func:`chain_geometry.box_label`."""
        if not self.params.has_geometry:
            return np.full(lo.shape[0], FEASIBLE, dtype=np.int8)
        box = (iv.Interval(lo[:, 0], hi[:, 0]), iv.Interval(lo[:, 1], hi[:, 1]))
        with np.errstate(invalid="ignore", divide="ignore"):
            J1, X2, J3 = (tuple(c if isinstance(c, iv.Interval) else iv.Interval.point(c)
                                for c in v) for v in self.points(box))
        return chain_geometry.box_label(J1, X2, J3, self.params)

    # ----------------------------------------------------------------- force rows
    def _rows(
        self, J1: kin.Vec, X2: kin.Vec, J3: kin.Vec
    ) -> tuple[list[kin.Value], list[kin.Value]]:
        p = self.params
        return statics.closed_form_rows(
            J1, X2, J3, p.L, p.h, p.force, p.mu_left, p.mu_right, p.tau_min, p.tau_max
        )

    def rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=float)
        G, R = self._rows(*self.points(q))
        shape = q.shape[:-1]
        G = np.stack([np.broadcast_to(np.asarray(g, dtype=float), shape) for g in G], axis=-1)
        R = np.stack([np.broadcast_to(np.asarray(r, dtype=float), shape) for r in R], axis=-1)
        return G, R

    def rows_box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[iv.Interval, iv.Interval]:
        box = (iv.Interval(lo[:, 0], hi[:, 0]), iv.Interval(lo[:, 1], hi[:, 1]))
        with np.errstate(invalid="ignore", divide="ignore"):
            G, R = self._rows(*self.points(box))
        n = lo.shape[0]

        def stack(items: Sequence[kin.Value]) -> iv.Interval:
            los, his = [], []
            for x in items:
                x = x if isinstance(x, iv.Interval) else iv.Interval.point(x)
                los.append(np.broadcast_to(x.lo, (n,)))
                his.append(np.broadcast_to(x.hi, (n,)))
            return iv.Interval(np.stack(los, axis=-1), np.stack(his, axis=-1))

        return stack(G), stack(R)

    def ratio_box(self, lo: np.ndarray, hi: np.ndarray) -> iv.Interval:
        """Mean-value enclosures of every row's bound R/G over boxes (M, n): (M, K).

        R/G at the box centre plus the interval gradient of R/G over the box times the
        half-widths (:meth:`ratio_gradient_box`). Valid where G keeps its sign over the box;
        elsewhere the gradient enclosure is unbounded and so is the result. The force test
        intersects it with the plain enclosure of R / G.
        """
        c = 0.5 * (lo + hi)
        w = 0.5 * (hi - lo)
        Gc, Rc = self.rows(c)
        with np.errstate(divide="ignore", invalid="ignore"):
            centre = Rc / Gc
        radius = np.zeros_like(centre)
        for j, g in enumerate(self.ratio_gradient_box(lo, hi)):
            m = np.maximum(np.abs(g.lo), np.abs(g.hi))
            m = np.where(np.isnan(m), np.inf, m)
            with np.errstate(invalid="ignore"):
                radius = radius + np.where(m == 0.0, 0.0, m * w[:, j:j + 1])
        return iv.Interval(centre - radius, centre + radius)

    def ratio_gradient_box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[iv.Interval, ...]:
        """Enclosures of the partial derivatives of every row's bound R/G over boxes (M, n).

        Forward-mode derivatives (:mod:`fws_planner.core.dual`) evaluated in interval
        arithmetic over the whole box: entry j is an Interval (M, K) that contains
        d(R_k/G_k)/dq_j (N/rad) at every configuration of the box. Valid where G_k keeps its
        sign over the box; elsewhere the bounds are infinite or NaN (read as unbounded).
        The force test uses them for mean-value enclosures and, where a derivative keeps
        its sign, for monotonicity (the extremes of a row difference then lie on a face).
        """
        n = lo.shape[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            q = dual.seed([iv.Interval(lo[:, 0], hi[:, 0]), iv.Interval(lo[:, 1], hi[:, 1])])
            G, R = self._rows(*self.points(tuple(q)))
            grads: list[tuple[list[np.ndarray], list[np.ndarray]]] = [([], []), ([], [])]
            for g, r in zip(G, R):
                ratio = r / g
                for j in range(2):
                    d = ratio.grad[j] if isinstance(ratio, dual.Dual) else 0.0
                    d = d if isinstance(d, iv.Interval) else iv.Interval.point(d)
                    grads[j][0].append(np.broadcast_to(d.lo, (n,)))
                    grads[j][1].append(np.broadcast_to(d.hi, (n,)))
        return tuple(iv.Interval(np.stack(a, -1), np.stack(b, -1)) for a, b in grads)

    # ----------------------------------------------------------------- reference route
    def statics_matrices(
        self, q: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A (3, 4), rhs (3,), H (10, 4), k (10,) at one configuration q (2,) (rad)."""
        p = self.params
        J1, X2, J3 = (tuple(float(v) for v in pt) for pt in self.points(np.asarray(q, float)))
        A, rhs = statics.equilibrium(X2, self.contact_right, p.force)
        T = statics.torque_matrix(J1, X2, J3, self.contact_right)
        H, k = statics.constraint_matrix(T, p.mu_left, p.mu_right, p.tau_min, p.tau_max)
        return A, rhs, H, k

    def lp_rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g, r, _, _ = statics.reference_rows(*self.statics_matrices(q))
        return g, r

    # ----------------------------------------------------------------- reporting
    def contact_report(self, q: np.ndarray, lam: np.ndarray) -> dict[str, np.ndarray]:
        """Wall forces (N), joint torques (N m) and friction ratios at squeeze ``lam``.

        Returns a dict of arrays: ``f_left``, ``f_right`` (..., 2), ``torques`` (..., 3),
        ``friction_ratio`` (..., 2) (tangential / normal, left then right).
        """
        p = self.params
        q = np.asarray(q, dtype=float)
        J1, X2, J3 = self.points(q)
        fL, fR = statics.contact_forces(X2, np.asarray(lam, float), p.L, p.h, p.force)
        tau = statics.torques(J1, X2, J3, fL, fR, p.L, p.h)
        return {
            "f_left": fL,
            "f_right": fR,
            "torques": tau,
            "friction_ratio": statics.friction_ratios(fL, fR),
        }


def _range_label(th: iv.Interval, jmin: float, jmax: float) -> np.ndarray:
    """Label of an (unwrapped) angle interval against the range [jmin, jmax] mod 2 pi."""
    width = th.hi - th.lo
    shift = 2 * np.pi * np.floor((th.mid + np.pi) / (2 * np.pi))
    lo, hi = th.lo - shift, th.hi - shift  # centre now in [-pi, pi)
    inside = (lo >= jmin) & (hi <= jmax)
    # disjoint from [jmin, jmax] + 2 pi k for k = -1, 0, 1 (width < 2 pi)
    disjoint = np.ones_like(inside)
    for k in (-1, 0, 1):
        a, b = jmin + 2 * np.pi * k, jmax + 2 * np.pi * k
        disjoint &= (hi < a) | (lo > b)
    ok = np.isfinite(width) & (width < 2 * np.pi)
    return np.where(
        ok & inside, FEASIBLE, np.where(ok & disjoint, INFEASIBLE, MIXED)
    ).astype(np.int8)

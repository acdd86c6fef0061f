"""The margin d*: radius of the largest ball inside the polytope of admissible squeezes.

Constraints are rows ``G_k lam <= R_k`` with lam the coordinate along an orthonormal
null-space basis (N). d* (N) is the Chebyshev radius: the LP

    max d   s.t.   G_k lam + ||G_k|| d <= R_k   for all k.

d* > 0: feasible with room; d* < 0: infeasible, -d* measures the violation. A row with
G_k = 0 does not depend on lam; if its R_k < 0 nothing helps and d* = -inf.

Three interchangeable routes:

* :func:`d_star_closed_form` - vectorised, for a one-dimensional null space: every row is
  an upper bound R/G (G > 0) or a lower bound (G < 0), and
  d* = (min upper - max lower) / 2. One numpy call for any number of configurations.
* :func:`d_star_clarabel` - the LP above solved by clarabel, one configuration a call.
* :func:`d_star_highs` - the same LP by scipy's HiGHS, as a cross-check.

Example
-------
>>> import numpy as np
>>> G = np.array([[1.0, -1.0]]); R = np.array([[3.0, 1.0]])   # -1 <= lam <= 3
>>> m = d_star_closed_form(G, R)
>>> float(m.d_star[0]), float(m.lam[0])
(2.0, 1.0)
>>> round(d_star_clarabel(G[0][:, None], R[0]), 6), round(d_star_highs(G[0][:, None], R[0]), 6)
(2.0, 2.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize
import scipy.sparse

from fws_planner.core.robot import geometry_ok

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel

#: |G_k| below this (N per N) counts as zero: the row does not depend on lam.
G_EPS = 1e-12


@dataclass(frozen=True)
class MarginResult:
    """Closed-form margin at many configurations (arrays of the batch shape).

    Attributes
    ----------
    d_star: the margin (N); NaN where the rows are NaN (out of reach).
    lam: the squeeze at the Chebyshev centre (N), which maximises the margin.
    upper_row, lower_row: index of the binding upper / lower row (-1 where none).
    """

    d_star: np.ndarray
    lam: np.ndarray
    upper_row: np.ndarray
    lower_row: np.ndarray


def d_star_closed_form(G: np.ndarray, R: np.ndarray) -> MarginResult:
    """Vectorised d* (N) for a one-dimensional null space; G, R of shape (..., K)."""
    G = np.asarray(G, dtype=float)
    R = np.asarray(R, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ratio = R / G
    upper = np.where(G > G_EPS, ratio, np.inf)
    lower = np.where(G < -G_EPS, ratio, -np.inf)
    u_row = np.argmin(upper, axis=-1)
    l_row = np.argmax(lower, axis=-1)
    u = np.take_along_axis(upper, u_row[..., None], axis=-1)[..., 0]
    lo = np.take_along_axis(lower, l_row[..., None], axis=-1)[..., 0]
    with np.errstate(invalid="ignore"):
        d = 0.5 * (u - lo)
        lam = np.where(np.isfinite(u) & np.isfinite(lo), 0.5 * (u + lo),
                       np.where(np.isfinite(u), u, np.where(np.isfinite(lo), lo, 0.0)))
    dead = np.any((np.abs(G) <= G_EPS) & (R < 0.0), axis=-1)
    d = np.where(dead, -np.inf, d)
    nan = np.any(np.isnan(G) | np.isnan(R), axis=-1)
    d = np.where(nan, np.nan, d)
    u_row = np.where(np.isfinite(u), u_row, -1)
    l_row = np.where(np.isfinite(lo), l_row, -1)
    return MarginResult(d, lam, u_row, l_row)


def _lp_data(g: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    g = np.atleast_2d(np.asarray(g, dtype=float))
    if g.shape[0] != np.asarray(r).shape[0]:
        g = g.T
    norms = np.linalg.norm(g, axis=1)
    return np.hstack([g, norms[:, None]]), np.asarray(r, dtype=float)


def d_star_clarabel(g: np.ndarray, r: np.ndarray) -> float:
    """d* (N) by the Chebyshev-centre LP with clarabel; g (K, k), r (K,). -inf if infeasible.

    The reference route (one solve a configuration): clarabel is imported here, so that
    building an FW or running the node never loads it (it has no rosdep key).
    """
    import clarabel

    M, b = _lp_data(g, r)
    nv = M.shape[1]
    P = scipy.sparse.csc_matrix((nv, nv))
    q = np.zeros(nv)
    q[-1] = -1.0
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solver = clarabel.DefaultSolver(
        P, q, scipy.sparse.csc_matrix(M), b, [clarabel.NonnegativeConeT(M.shape[0])], settings
    )
    sol = solver.solve()
    status = str(sol.status)
    if ("Solved" in status and "Almost" not in status) or status.endswith("AlmostSolved"):
        return float(sol.x[-1])
    if "PrimalInfeasible" in status:
        return -np.inf
    if "DualInfeasible" in status:
        return np.inf
    raise RuntimeError(f"clarabel failed on the d* LP: {status}")


def d_star_highs(g: np.ndarray, r: np.ndarray) -> float:
    """d* (N) by the same LP with scipy's HiGHS; -inf if infeasible, inf if unbounded."""
    M, b = _lp_data(g, r)
    nv = M.shape[1]
    c = np.zeros(nv)
    c[-1] = -1.0
    res = scipy.optimize.linprog(c, A_ub=M, b_ub=b, bounds=[(None, None)] * nv, method="highs")
    if res.status == 0:
        return float(res.x[-1])
    if res.status == 2:
        return -np.inf
    if res.status == 3:
        return np.inf
    raise RuntimeError(f"HiGHS failed on the d* LP: {res.message}")


def feasible_by_force_lp(A: np.ndarray, rhs: np.ndarray, H: np.ndarray, k: np.ndarray) -> bool:
    """Plain feasibility LP over the contact forces c (N): is there c with A c = rhs,
    H c <= k?"""
    res = scipy.optimize.linprog(
        np.zeros(A.shape[1]), A_ub=H, b_ub=k, A_eq=A, b_eq=rhs,
        bounds=[(None, None)] * A.shape[1], method="highs",
    )
    return res.status == 0


def evaluate(model: RobotModel, q: np.ndarray) -> MarginResult:
    """Closed-form margin (N) of ``model`` at configurations q (..., n) (rad); NaN out of
    reach."""
    q = np.asarray(q, dtype=float)
    G, R = model.rows(q)
    res = d_star_closed_form(G, R)
    reach = model.reach(q)
    d = np.where(reach > 0, res.d_star, np.nan)
    return MarginResult(d, res.lam, res.upper_row, res.lower_row)


def admissible(model: RobotModel, q: np.ndarray, geometry: bool = True) -> np.ndarray:
    """True where q (..., n) (rad) is reachable, inside its joint ranges and clear of every
    geometric limit (walls, obstacles, its own limbs): every limit but the forces.
    ``geometry=False`` leaves the geometric limits out (for points known to be clear)."""
    q = np.asarray(q, dtype=float)
    with np.errstate(invalid="ignore"):
        ok = (model.reach(q) > 0) & model.joint_ok(q)
        return ok & geometry_ok(model, q) if geometry else ok


def feasible(model: RobotModel, q: np.ndarray, geometry: bool = True) -> np.ndarray:
    """True where q (..., n) (rad) is admissible (:func:`admissible`) and has d* > 0."""
    q = np.asarray(q, dtype=float)
    d = evaluate(model, q).d_star
    with np.errstate(invalid="ignore"):
        return admissible(model, q, geometry) & (d > 0)

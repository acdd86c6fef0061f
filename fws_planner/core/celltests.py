"""Node tests of the 2^n-tree: each labels whole boxes feasible, infeasible or mixed.

All tests take boxes as arrays ``lo, hi`` of shape (M, n) (rad) and return int8 labels
(:data:`~fws_planner.core.robot.FEASIBLE`, ``INFEASIBLE``, ``MIXED``) for all M boxes at once.

* :func:`kinematic_test` - the paper's Lipschitz test: the model encloses its signed reach
  over the box (for the climber: centre value +- a w1 + b w2).
* :func:`joint_test` - the model's interval bounds of the joint angles.
* :func:`force_test` (the default) - rigorous interval bounds on every row G lam <= R.
  A label it gives holds for every configuration of the box; where it cannot prove one
  it answers mixed, and the tree subdivides.
* :func:`force_test_paper` - the source paper's test: d* at the centre by an LP, then a
  local optimisation of d* over the box (minimise if the centre is feasible, maximise if
  not). A local optimiser can miss a pocket, so its labels can be wrong; it is kept for
  comparison and benchmarks.

How the default force test bounds hold
--------------------------------------
For each row the model returns enclosures G in [Gl, Gh], R in [Rl, Rh] valid over the box
(interval arithmetic on the trigonometric expressions of q). Then for every q in the box
the row's admissible set of lam contains:

* (-inf, min R/G] if Gl > 0 (an upper bound, enclosure by interval division);
* [max R/G, inf) if Gh < 0 (a lower bound);
* [Rl/Gl, Rl/Gh] if G changes sign in the box but Rl > 0 (at G = 0 the row holds, and
  the bound R/G moves away from zero on either side);
* everything, if G is identically 0 and Rl > 0; nothing if G = 0 and Rh < 0.

The box is feasible if the largest lower bound stays below the smallest upper bound
(every q then has a non-empty interval, d* > 0). It is infeasible if some fixed pair of
an upper row and a lower row has sup(upper) < inf(lower) over the box: that pair alone
empties every configuration's interval. Otherwise it is mixed.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize

from fws_planner.core import margin
from fws_planner.core.interval import SLACK, Interval
from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel

FORCE_TESTS = ("default", "paper")


def _label(lo_pos: np.ndarray, hi_neg: np.ndarray) -> np.ndarray:
    """FEASIBLE where lo_pos, INFEASIBLE where hi_neg, MIXED elsewhere."""
    return np.where(lo_pos, FEASIBLE, np.where(hi_neg, INFEASIBLE, MIXED)).astype(np.int8)


def kinematic_test(model: RobotModel, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Labels from the model's enclosure of its signed reach (m) over each box."""
    r: Interval = model.reach_box(lo, hi)
    return _label(r.lo > 0.0, r.hi < 0.0)


def joint_test(model: RobotModel, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Labels from the model's joint-range bounds over each box."""
    return model.joint_box(lo, hi)


def _tol(x: np.ndarray) -> np.ndarray:
    return SLACK * (1.0 + np.abs(x))


def force_test(model: RobotModel, lo: np.ndarray, hi: np.ndarray, split: int = 1) -> np.ndarray:
    """Rigorous force test (see the module docstring). Boxes must be kinematically feasible.

    With ``split = k > 1`` each box is cut into k^n sub-boxes that are bounded separately:
    the box is feasible if every sub-box is, infeasible if every sub-box is. Interval
    enclosures overestimate in proportion to the box's width, so this labels boxes that a
    single enclosure leaves mixed, at k^n times the (vectorised) cost.
    """
    if split > 1:
        # bound each box whole first; split only the boxes that leaves mixed
        labels = force_test(model, lo, hi)
        und = np.nonzero(labels == MIXED)[0]
        if und.size == 0:
            return labels
        n = lo.shape[1]
        grid = np.array(list(itertools.product(range(split), repeat=n)), dtype=float)
        w = (hi[und] - lo[und]) / split
        sub_lo = (lo[und][:, None, :] + grid[None, :, :] * w[:, None, :]).reshape(-1, n)
        sub = force_test(model, sub_lo, sub_lo + np.repeat(w, len(grid), axis=0)).reshape(
            und.size, len(grid)
        )
        labels[und] = _label((sub == FEASIBLE).all(axis=1), (sub == INFEASIBLE).all(axis=1))
        return labels
    G, R = model.rows_box(lo, hi)
    labels = _decide(G, R, R / G)
    if hasattr(model, "ratio_box"):
        # tighter mean-value enclosure of R/G, computed only where the plain one left the
        # box undecided (it costs a few times more)
        und = np.nonzero(labels == MIXED)[0]
        if und.size:
            Gu = Interval(G.lo[und], G.hi[und])
            Ru = Interval(R.lo[und], R.hi[und])
            plain = Ru / Gu
            mv = model.ratio_box(lo[und], hi[und])
            ratio = Interval(
                np.where(np.isnan(mv.lo), plain.lo, np.maximum(plain.lo, mv.lo)),
                np.where(np.isnan(mv.hi), plain.hi, np.minimum(plain.hi, mv.hi)),
            )
            labels[und] = _decide(Gu, Ru, ratio)
    return labels


def _decide(G: Interval, R: Interval, ratio: Interval) -> np.ndarray:
    """Labels from row enclosures G, R and an enclosure of R/G (used on sign-definite rows)."""
    eps = margin.G_EPS
    valid = np.isfinite(G.lo) & np.isfinite(G.hi) & ~np.isnan(R.lo) & ~np.isnan(R.hi)
    pos = valid & (G.lo > eps)
    neg = valid & (G.hi < -eps)
    zero = valid & (G.lo >= -eps) & (G.hi <= eps)
    straddle = valid & ~pos & ~neg & ~zero
    inf = np.inf
    # --- proving feasibility: an interval of lam common to every q in the box
    up_inf = np.where(pos, ratio.lo, inf)
    low_sup = np.where(neg, ratio.hi, -inf)
    st_ok = straddle & (R.lo > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        # G touching 0 from one side only gives no bound on the other side
        up_inf = np.minimum(up_inf, np.where(st_ok & (G.hi > 0.0), R.lo / G.hi, inf))
        low_sup = np.maximum(low_sup, np.where(st_ok & (G.lo < 0.0), R.lo / G.lo, -inf))
    U = np.min(up_inf, axis=-1)
    Lw = np.max(low_sup, axis=-1)
    blocked = np.any(~valid | (straddle & ~st_ok) | (zero & ~(R.lo > 0.0)), axis=-1)
    with np.errstate(invalid="ignore"):
        feas = ~blocked & (Lw + _tol(Lw) < U - _tol(U))
    # --- proving infeasibility: one fixed pair empties every q's interval
    up_sup = np.min(np.where(pos, ratio.hi, inf), axis=-1)
    low_inf = np.max(np.where(neg, ratio.lo, -inf), axis=-1)
    with np.errstate(invalid="ignore"):
        infeas = (up_sup + _tol(up_sup) < low_inf - _tol(low_inf)) | np.any(
            zero & (R.hi < 0.0), axis=-1
        )
    return _label(feas & ~infeas, infeas)


def force_test_paper(model: RobotModel, lo: np.ndarray,
                     hi: np.ndarray) -> tuple[np.ndarray, int]:
    """The paper's test: centre LP (HiGHS), then L-BFGS-B on the closed-form d* over the box.

    Returns (labels, number of d* evaluations: LPs plus optimiser function calls).
    """
    labels = np.full(lo.shape[0], MIXED, dtype=np.int8)
    evals = 0
    for i in range(lo.shape[0]):
        c = 0.5 * (lo[i] + hi[i])
        g, r = model.lp_rows(c)
        d0 = margin.d_star_highs(g, r)
        evals += 1
        sign = 1.0 if d0 > 0 else -1.0

        def f(q: np.ndarray, sign: float = sign) -> float:
            d = margin.evaluate(model, q[None, :]).d_star[0]
            if not np.isfinite(d):
                d = -1e9 if np.isnan(d) or d < 0 else 1e9
            return sign * float(d)

        res = scipy.optimize.minimize(
            f, c, method="L-BFGS-B", bounds=list(zip(lo[i], hi[i])),
            options={"maxiter": 30},
        )
        evals += int(res.nfev)
        extreme = sign * float(res.fun)
        if d0 > 0 and extreme > 0:
            labels[i] = FEASIBLE
        elif d0 <= 0 and extreme < 0:
            labels[i] = INFEASIBLE
    return labels, evals

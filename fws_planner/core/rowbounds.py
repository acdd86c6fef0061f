"""Deciding a box from enclosures of its force rows: the arithmetic of the default force test.

A model writes its force constraints as rows ``G_k lam <= R_k`` (:mod:`~fws_planner.core.robot`).
Over a box of configurations each row has enclosures G in [Gl, Gh], R in [Rl, Rh]; a row
with G > 0 on the whole box bounds lam from above by u_k = R_k/G_k, one with G < 0 from
below by l_j = R_j/G_j. A configuration is feasible (d* > 0) iff every upper bound exceeds
every lower bound there.

* :func:`decide` - the *decoupled* test: feasible if the smallest upper bound over the box
  exceeds the largest lower bound over the box; infeasible if one fixed pair has
  sup u_k < inf l_j. It compares bounds taken at different configurations, so it loses
  whenever an upper and a lower bound move together.
* :func:`decide_pairs` - the *pairwise* test: for each pair (k, j) of an upper and a lower
  row, the difference f_kj = u_k - l_j is bounded over the box directly, using the sign
  of its derivatives (monotonicity) and the mean-value form (see :func:`pair_bound`). The
  box is feasible iff min f_kj > 0 for every pair, which is exact when each pair's
  minimum is; infeasible if one pair has max f_kj < 0.

Rows whose G changes sign in the box (``straddle``) give the decoupled bounds of the
module docstring of :mod:`~fws_planner.core.celltests` (constant over the box) or block
feasibility; both tests treat them alike.

Rounding is not directed: every comparison keeps a relative slack (:func:`tol`).

Example
-------
>>> import numpy as np
>>> from fws_planner.core.interval import Interval
>>> G = Interval(np.array([[1.0, -1.0]]), np.array([[1.0, -1.0]]))   # lam <= R0, lam >= -R1
>>> R = Interval(np.array([[2.0, 1.0]]), np.array([[3.0, 1.5]]))     # upper 2..3, lower -1.5..-1
>>> int(decide(G, R, R / G)[0])                                       # feasible
1
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from fws_planner.core.interval import SLACK, Interval
from fws_planner.core.margin import G_EPS
from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED


def tol(x: np.ndarray) -> np.ndarray:
    """Safety slack against rounding: SLACK (1 + |x|), 0 for infinite bounds."""
    ax = np.abs(x)
    return np.where(np.isinf(ax), 0.0, SLACK * (1.0 + ax))


def label(proven_feasible: np.ndarray, proven_infeasible: np.ndarray) -> np.ndarray:
    """FEASIBLE where proven feasible, INFEASIBLE where proven infeasible, MIXED elsewhere."""
    return np.where(proven_feasible, FEASIBLE,
                    np.where(proven_infeasible, INFEASIBLE, MIXED)).astype(np.int8)


def sub_boxes(lo: np.ndarray, hi: np.ndarray, split: int) -> tuple[np.ndarray, np.ndarray]:
    """The split^n equal sub-boxes of each box (M, n) (rad): two arrays (M split^n, n), box by
    box (the sub-boxes of box i are rows i split^n ... (i + 1) split^n - 1).

    >>> lo, hi = sub_boxes(np.zeros((1, 2)), np.ones((1, 2)), 2)
    >>> lo.tolist(), hi[-1].tolist()
    ([[0.0, 0.0], [0.0, 0.5], [0.5, 0.0], [0.5, 0.5]], [1.0, 1.0])
    """
    n = lo.shape[1]
    grid = np.array(list(itertools.product(range(split), repeat=n)), dtype=float)
    w = (hi - lo) / split
    sub_lo = (lo[:, None, :] + grid[None, :, :] * w[:, None, :]).reshape(-1, n)
    sub_hi = (lo[:, None, :] + (grid[None, :, :] + 1.0) * w[:, None, :]).reshape(-1, n)
    return sub_lo, sub_hi


def stencil(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 3^n points c + o w of each box, o in {-1, 0, 1}^n (centre, face centres, corners):
    (M, 3^n, n) (rad), row-major in o + 1, so the centre is point (3^n - 1) / 2.

    >>> stencil(np.zeros((1, 1)), np.ones((1, 1)))[0, :, 0].tolist()
    [0.0, 0.5, 1.0]
    """
    n = lo.shape[1]
    offs = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=n)))
    c, w = 0.5 * (lo + hi), 0.5 * (hi - lo)
    return c[:, None, :] + offs[None, :, :] * w[:, None, :]


def radius(g_lo: np.ndarray, g_hi: np.ndarray, w: np.ndarray) -> np.ndarray:
    """max(|g_lo|, |g_hi|) w: the mean-value radius of a derivative enclosure over a
    half-width w; unbounded where the enclosure is NaN, 0 where it is exactly 0."""
    m = np.maximum(np.abs(g_lo), np.abs(g_hi))
    m = np.where(np.isnan(m), np.inf, m)
    with np.errstate(invalid="ignore"):
        return np.where(m == 0.0, 0.0, m * w)


@dataclass(frozen=True)
class RowClasses:
    """What each row of each box (M, K) is over the box.

    Attributes
    ----------
    pos, neg : numpy.ndarray
        G > 0 (an upper bound of lam) / G < 0 (a lower bound) on the whole box.
    blocked : numpy.ndarray
        (M,) some row can fail whatever lam is (G crosses 0 with R possibly negative, G = 0
        with R possibly negative, or an undefined enclosure): feasibility is not provable.
    st_up, st_low : numpy.ndarray
        (M,) constant bounds of lam valid at every configuration, from the rows whose G
        crosses 0 with R > 0 (inf / -inf where none).
    dead : numpy.ndarray
        (M,) a row with G = 0 and R < 0 everywhere: infeasible whatever lam is.
    """

    pos: np.ndarray
    neg: np.ndarray
    blocked: np.ndarray
    st_up: np.ndarray
    st_low: np.ndarray
    dead: np.ndarray


def classes(G: Interval, R: Interval) -> RowClasses:
    """Classify the rows (M, K) of each box from their enclosures G, R."""
    valid = np.isfinite(G.lo) & np.isfinite(G.hi) & ~np.isnan(R.lo) & ~np.isnan(R.hi)
    pos = valid & (G.lo > G_EPS)
    neg = valid & (G.hi < -G_EPS)
    zero = valid & (G.lo >= -G_EPS) & (G.hi <= G_EPS)
    straddle = valid & ~pos & ~neg & ~zero
    st_ok = straddle & (R.lo > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        # G crossing 0 with R > 0: at G = 0 the row holds, and R/G moves away from zero on
        # either side, so lam <= Rl/Gh and lam >= Rl/Gl hold at every configuration; G
        # touching 0 from one side only gives no bound on the other side
        st_up = np.min(np.where(st_ok & (G.hi > 0.0), R.lo / G.hi, np.inf), axis=-1)
        st_low = np.max(np.where(st_ok & (G.lo < 0.0), R.lo / G.lo, -np.inf), axis=-1)
    blocked = np.any(~valid | (straddle & ~st_ok) | (zero & ~(R.lo > 0.0)), axis=-1)
    dead = np.any(zero & (R.hi < 0.0), axis=-1)
    return RowClasses(pos, neg, blocked, st_up, st_low, dead)


def decide(G: Interval, R: Interval, ratio: Interval) -> np.ndarray:
    """Decoupled labels of boxes from row enclosures G, R (M, K) and an enclosure ``ratio``
    of R/G (used on the sign-definite rows)."""
    rc = classes(G, R)
    up_inf = np.min(np.where(rc.pos, ratio.lo, np.inf), axis=-1)
    low_sup = np.max(np.where(rc.neg, ratio.hi, -np.inf), axis=-1)
    U = np.minimum(up_inf, rc.st_up)
    Lw = np.maximum(low_sup, rc.st_low)
    with np.errstate(invalid="ignore"):
        feas = ~rc.blocked & (Lw + tol(Lw) < U - tol(U))
        up_sup = np.min(np.where(rc.pos, ratio.hi, np.inf), axis=-1)
        low_inf = np.max(np.where(rc.neg, ratio.lo, -np.inf), axis=-1)
        infeas = (up_sup + tol(up_sup) < low_inf - tol(low_inf)) | rc.dead
    return label(feas & ~infeas, infeas)


def pair_bound(values: np.ndarray, grad: tuple[Interval, ...], w: np.ndarray,
               m: np.ndarray, k: np.ndarray, j: np.ndarray, sign: int) -> np.ndarray:
    """Lower (``sign = -1``) or upper (``+1``) bound of f = u_k - l_j over box m, per triple.

    How it holds: d f / d q_i lies in grad_i[m, k] - grad_i[m, j] (interval subtraction of
    the row derivative enclosures). On every axis where that interval excludes 0, f is
    monotone over the box, so its minimum (maximum) lies on the face at the decreasing
    (increasing) end: the axis is fixed there. Over the remaining axes the mean-value form
    applies around the centre p of that face: f(q) >= f(p) - sum_i max|d_i f| w_i. p is
    one of the 3^n stencil points, where ``values`` holds R/G exactly (point rows).
    Monotone on every axis, the bound is the exact value at a corner.

    Parameters
    ----------
    values : numpy.ndarray
        (M, 3^n, K) R/G at the stencil points of each box (:func:`stencil`).
    grad : tuple of Interval
        Per axis i, (M, K) enclosures of d(R/G)/dq_i over each box.
    w : numpy.ndarray
        (M, n) half-widths (rad).
    m, k, j : numpy.ndarray
        (T,) box, upper row and lower row of each triple.
    sign : int
        -1 for the lower bound, +1 for the upper bound.

    Returns
    -------
    numpy.ndarray
        (T,) the bounds (N); -sign inf where undefined.
    """
    s = np.zeros(m.shape, dtype=np.int64)
    rad = np.zeros(m.shape)
    for i, g in enumerate(grad):
        d_lo = g.lo[m, k] - g.hi[m, j]
        d_hi = g.hi[m, k] - g.lo[m, j]
        with np.errstate(invalid="ignore"):
            inc, dec = d_lo > 0.0, d_hi < 0.0
        s = s * 3 + np.where(inc, sign, np.where(dec, -sign, 0)) + 1
        rad = rad + np.where(inc | dec, 0.0, radius(d_lo, d_hi, w[m, i]))
    with np.errstate(invalid="ignore"):
        f = values[m, s, k] - values[m, s, j] + sign * rad
    return np.where(np.isnan(f), -sign * np.inf, f)


def decide_pairs(G: Interval, R: Interval, ratio: Interval, values: np.ndarray,
                 grad: tuple[Interval, ...], w: np.ndarray) -> np.ndarray:
    """Labels of boxes by the decoupled test, then the pairwise test where it is undecided.

    Only the pairs that can change the answer are bounded: for feasibility, the pairs of
    boxes whose every pair is positive at the centre and whose decoupled bound of the pair
    is not already positive; for infeasibility, the pairs negative at the centre.

    Parameters
    ----------
    G, R : Interval
        (M, K) row enclosures over each box.
    ratio : Interval
        (M, K) enclosure of R/G (plain, or intersected with the mean-value form).
    values : numpy.ndarray
        (M, 3^n, K) R/G at the stencil points (:func:`stencil`).
    grad : tuple of Interval
        Per axis, (M, K) enclosures of d(R/G)/dq over each box.
    w : numpy.ndarray
        (M, n) half-widths (rad).

    Returns
    -------
    numpy.ndarray
        (M,) int8 labels.
    """
    labels = decide(G, R, ratio)
    und = labels == MIXED
    if not und.any():
        return labels
    rc = classes(G, R)
    centre = values[:, (values.shape[1] - 1) // 2, :]
    pair = rc.pos[:, :, None] & rc.neg[:, None, :] & und[:, None, None]
    slack = tol(ratio.lo)[:, :, None] + tol(ratio.hi)[:, None, :]
    with np.errstate(invalid="ignore"):
        f_c = centre[:, :, None] - centre[:, None, :]
        plain_lo = ratio.lo[:, :, None] - ratio.hi[:, None, :]
        plain_hi = ratio.hi[:, :, None] - ratio.lo[:, None, :]
        # --- feasibility: the rows that are not pairs must clear the straddle bounds
        up_inf = np.min(np.where(rc.pos, ratio.lo - tol(ratio.lo), np.inf), axis=-1)
        low_sup = np.max(np.where(rc.neg, ratio.hi + tol(ratio.hi), -np.inf), axis=-1)
        can = und & ~rc.blocked & (rc.st_low + tol(rc.st_low) < up_inf)
        can &= (low_sup < rc.st_up - tol(rc.st_up))
        can &= rc.st_low + tol(rc.st_low) < rc.st_up - tol(rc.st_up)
        can &= np.all(~pair | (f_c > slack), axis=(1, 2))
        need = can[:, None, None] & pair & ~(plain_lo - slack > 0.0)
    m, k, j = np.nonzero(need)
    lb = np.fmax(pair_bound(values, grad, w, m, k, j, -1), plain_lo[m, k, j])
    fails = np.zeros(labels.shape[0], dtype=bool)
    with np.errstate(invalid="ignore"):
        fails[m[~(lb - slack[m, k, j] > 0.0)]] = True
        # --- infeasibility: one pair negative over the whole box
        need = pair & (f_c < -slack)
    feas = can & ~fails
    m, k, j = np.nonzero(need)
    ub = np.fmin(pair_bound(values, grad, w, m, k, j, 1), plain_hi[m, k, j])
    infeas = np.zeros(labels.shape[0], dtype=bool)
    with np.errstate(invalid="ignore"):
        infeas[m[ub + slack[m, k, j] < 0.0]] = True
    labels[feas & ~infeas] = FEASIBLE
    labels[infeas & ~feas] = INFEASIBLE
    return labels

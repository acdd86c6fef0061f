"""Node tests of the 2^n-tree: each labels whole boxes feasible, infeasible or mixed.

All tests take boxes as arrays ``lo, hi`` of shape (M, n) (rad) and return int8 labels
(:data:`~fws_planner.core.robot.FEASIBLE`, ``INFEASIBLE``, ``MIXED``) for all M boxes at once.

* :func:`kinematic_test` - the paper's Lipschitz test: the model encloses its signed reach
  over the box (for the climber: centre value +- a w1 + b w2, intersected with a
  mean-value bound).
* :func:`joint_test` - the model's interval bounds of the joint angles.
* :func:`geometry_test` - the model's geometric test (solid walls, obstacles, its own
  limbs; :mod:`fws_planner.core.chain_geometry` for the climber): enclosures of the joint
  positions over the box prove it clear or colliding.
* :func:`force_test` (the default) - rigorous bounds on every row G lam <= R. A label it
  gives holds for every configuration of the box; where it cannot prove one it answers
  mixed, and the tree subdivides.
* :func:`classify` - the four in turn, as the tree applies them to a level.
* :func:`refine` - decides a finest leaf that :func:`classify` leaves mixed by bounding
  its sub-boxes (vectorised over all such leaves); :func:`refine_reference` is the same in
  plain Python, one box at a time, for the tests.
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

Stages, each run only on the boxes the previous ones leave mixed
(:mod:`fws_planner.core.rowbounds` holds the arithmetic):

1. *Decoupled, plain intervals*: feasible if the largest lower bound stays below the
   smallest upper bound over the box; infeasible if a fixed pair of an upper and a lower
   row has sup(upper) < inf(lower).
2. *Point check*: the margin at the 3^n stencil points (centre, face centres, corners).
   A box with a feasible and an infeasible point is mixed, whatever a bound says: the
   costlier stages are skipped.
3. *Mean value*: R/G at the centre +- the interval gradient of R/G over the box times the
   half-widths (forward-mode derivatives, :mod:`fws_planner.core.dual`), intersected with
   the plain enclosure; the decoupled test again.
4. *Pairs*: for every upper row k and lower row j, f_kj = R_k/G_k - R_j/G_j bounded over
   the box with the sign of its derivatives (monotone axes fixed at a face, the
   mean-value form on the others, exact at a corner when monotone on every axis):
   feasible if every pair stays positive, infeasible if one pair stays negative
   (:func:`fws_planner.core.rowbounds.pair_bound`).
5. *Sub-boxes* (``split``, and :func:`refine` at the finest depth): a box is feasible if
   every sub-box is proven feasible, infeasible if every one is proven infeasible.

A box that reaches only partly (kinematic test mixed) is infeasible when the plain
enclosures prove every reachable configuration infeasible (:func:`classify`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.optimize

from fws_planner.core import margin, rowbounds
from fws_planner.core.interval import Interval
from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED, geometry_ok
from fws_planner.core.rowbounds import label as _label
from fws_planner.core.rowbounds import stencil, sub_boxes

#: Geometric label not known yet (the ``geometry`` arrays of :func:`classify` and
#: :func:`refine`).
UNKNOWN = -1

if TYPE_CHECKING:
    from fws_planner.core.robot import RobotModel

FORCE_TESTS = ("default", "paper")

__all__ = [
    "FORCE_TESTS",
    "classify",
    "force_test",
    "force_test_paper",
    "geometry_test",
    "joint_test",
    "kinematic_test",
    "refine",
    "refine_reference",
    "stencil",
    "stencil_feasible",
    "sub_boxes",
]


def kinematic_test(model: RobotModel, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Labels from the model's enclosure of its signed reach (m) over each box."""
    r: Interval = model.reach_box(lo, hi)
    return _label(r.lo > 0.0, r.hi < 0.0)


def joint_test(model: RobotModel, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Labels from the model's joint-range bounds over each box."""
    return model.joint_box(lo, hi)


def geometry_test(model: RobotModel, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Labels from the model's geometric test over each box (walls, obstacles, its own
    limbs); FEASIBLE for a model without geometry."""
    test = getattr(model, "geometry_box", None)
    if test is None:
        return np.full(lo.shape[0], FEASIBLE, dtype=np.int8)
    return test(lo, hi)


def force_test(model: RobotModel, lo: np.ndarray, hi: np.ndarray, split: int = 1) -> np.ndarray:
    """Rigorous force test (stages 1-5 of the module docstring) of boxes (M, n) (rad).

    Boxes must be kinematically feasible. Stages 2-4 need the model's
    ``ratio_gradient_box``; a model without it gets stages 1 and 5. With ``split = k > 1``
    each box still mixed is cut into k^n sub-boxes that are bounded separately: the box
    is feasible if every sub-box is, infeasible if every sub-box is.
    """
    if split > 1:
        # bound each box whole first; split only the boxes that leaves mixed
        labels = force_test(model, lo, hi)
        und = np.nonzero(labels == MIXED)[0]
        if und.size == 0:
            return labels
        sub_lo, sub_hi = sub_boxes(lo[und], hi[und], split)
        sub = force_test(model, sub_lo, sub_hi).reshape(und.size, -1)
        labels[und] = _label((sub == FEASIBLE).all(axis=1), (sub == INFEASIBLE).all(axis=1))
        return labels
    G, R = model.rows_box(lo, hi)
    labels = rowbounds.decide(G, R, R / G)
    if hasattr(model, "ratio_gradient_box"):
        und = np.nonzero(labels == MIXED)[0]
        if und.size:
            labels[und] = _tighter(model, lo[und], hi[und], Interval(G.lo[und], G.hi[und]),
                                   Interval(R.lo[und], R.hi[und]))
    return labels


def _tighter(model: RobotModel, lo: np.ndarray, hi: np.ndarray, G: Interval,
             R: Interval) -> np.ndarray:
    """Stages 2-4 of the force test on boxes the plain enclosures leave undecided."""
    labels = np.full(lo.shape[0], MIXED, dtype=np.int8)
    pts = stencil(lo, hi)
    Gp, Rp = model.rows(pts)
    with np.errstate(invalid="ignore"):
        d = margin.d_star_closed_form(Gp, Rp).d_star
        point_ok = d > 0.0
    sure_mixed = point_ok.any(axis=1) & ~point_ok.all(axis=1)
    c = np.nonzero(~sure_mixed)[0]
    if c.size == 0:
        return labels
    lo, hi, Gp, Rp = lo[c], hi[c], Gp[c], Rp[c]
    G, R = Interval(G.lo[c], G.hi[c]), Interval(R.lo[c], R.hi[c])
    w = 0.5 * (hi - lo)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        values = Rp / Gp
        grad = model.ratio_gradient_box(lo, hi)
        centre = values[:, (values.shape[1] - 1) // 2, :]
        rad = sum(rowbounds.radius(g.lo, g.hi, w[:, i:i + 1]) for i, g in enumerate(grad))
        plain = R / G
        mv_lo, mv_hi = centre - rad, centre + rad
        ratio = Interval(np.where(np.isnan(mv_lo), plain.lo, np.fmax(plain.lo, mv_lo)),
                         np.where(np.isnan(mv_hi), plain.hi, np.fmin(plain.hi, mv_hi)))
    labels[c] = rowbounds.decide_pairs(G, R, ratio, values, grad, w)
    return labels


def classify(model: RobotModel, lo: np.ndarray, hi: np.ndarray, test: str = "default",
             split: int = 1, geometry: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Labels of boxes (M, n) (rad) by every test in turn: kinematic, joint ranges, geometry,
    force.

    A box is feasible when every test proves it feasible, infeasible when one test proves
    it infeasible. The geometric test also runs on boxes that reach only partly, and so
    can prove them infeasible (its enclosures hold at every reachable configuration of a
    box). A box that reaches only partly (kinematic test mixed) is also infeasible
    when the plain interval enclosures of its rows prove every reachable configuration
    infeasible: those enclosures hold at every reachable configuration of the box (every
    operation is an inclusion; arccos and sqrt clip what only unreachable ones produce),
    and an unreachable configuration is infeasible anyway.

    Parameters
    ----------
    geometry : numpy.ndarray, optional
        int8 (M,), read and written in place: the label of the geometric test where it is
        known already (a box inside one proven clear is clear), :data:`UNKNOWN` where not;
        only the unknown ones are tested, and on return hold their label.

    Returns
    -------
    tuple
        (labels (M,) int8, force evaluations: boxes bounded, or the paper test's LPs and
        optimiser calls).
    """
    lab = kinematic_test(model, lo, hi)
    kin_ok = lab == FEASIBLE
    joint = np.full(lo.shape[0], FEASIBLE, dtype=np.int8)
    if kin_ok.any():
        joint[kin_ok] = joint_test(model, lo[kin_ok], hi[kin_ok])
    # geometry after reach, before force; on partly reachable boxes too (its enclosures
    # hold at every reachable configuration of a box, like the rows')
    look = (lab != INFEASIBLE) & (joint != INFEASIBLE)
    if look.any():
        if geometry is None:
            geom = geometry_test(model, lo[look], hi[look])
        else:
            unknown = look & (geometry == UNKNOWN)
            if unknown.any():
                geometry[unknown] = geometry_test(model, lo[unknown], hi[unknown])
            geom = geometry[look]
        joint[look] = np.where(geom == INFEASIBLE, INFEASIBLE,
                               np.where((geom == MIXED) | (joint[look] == MIXED), MIXED,
                                        FEASIBLE))
        lab[look & (joint == INFEASIBLE)] = INFEASIBLE
    lab = np.where(kin_ok & (joint == INFEASIBLE), INFEASIBLE, lab).astype(np.int8)
    todo = kin_ok & (joint != INFEASIBLE)
    evaluations = 0
    if todo.any():
        if test == "default":
            force = force_test(model, lo[todo], hi[todo], split=split)
            evaluations += int(todo.sum())
        else:
            force, evaluations = force_test_paper(model, lo[todo], hi[todo])
        lab[todo] = np.where(
            force == INFEASIBLE, INFEASIBLE,
            np.where((force == FEASIBLE) & (joint[todo] == FEASIBLE), FEASIBLE, MIXED),
        )
    part = (lab == MIXED) & ~todo & (joint != INFEASIBLE)
    if test == "default" and part.any():
        idx = np.nonzero(part)[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            G, R = model.rows_box(lo[idx], hi[idx])
            plain = rowbounds.decide(G, R, R / G)
        lab[idx[plain == INFEASIBLE]] = INFEASIBLE
        evaluations += int(idx.size)
    return lab, evaluations


def stencil_feasible(model: RobotModel, lo: np.ndarray, hi: np.ndarray,
                     geometry: np.ndarray | None = None) -> np.ndarray:
    """Pointwise feasibility (reach, joint ranges, geometry, d* > 0) at the 3^n stencil points
    of each box (:func:`~fws_planner.core.rowbounds.stencil`): (M, 3^n) bool.

    ``geometry`` (M,): the boxes' geometric labels where known (as in :func:`classify`);
    the points of a box proven clear skip the pointwise geometric test, those of a box
    proven to collide are infeasible without any test."""
    pts = stencil(lo, hi)
    with np.errstate(invalid="ignore", divide="ignore"):
        if geometry is None:
            return margin.feasible(model, pts)
        out = np.zeros(pts.shape[:-1], dtype=bool)
        live = np.nonzero(geometry != INFEASIBLE)[0]
        if live.size:
            out[live] = margin.feasible(model, pts[live], geometry=False)
        # the geometry of the points of geometrically mixed boxes, where nothing else fails
        rest = (geometry != INFEASIBLE) & (geometry != FEASIBLE)
        i, j = np.nonzero(rest[:, None] & out)
        if i.size:
            out[i, j] = geometry_ok(model, pts[i, j])
        return out


def refine(model: RobotModel, lo: np.ndarray, hi: np.ndarray, levels: int,
           geometry: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Decide mixed boxes (M, n) (rad) by bounding sub-boxes, all boxes at once.

    Each level halves every pending sub-box on every axis and labels the halves with
    :func:`classify`. A box is feasible when all its sub-boxes are proven feasible,
    infeasible when all are proven infeasible. A box is known to stay mixed, and is
    dropped at once, as soon as it shows both a feasible and an infeasible side: a
    feasible and an infeasible configuration among the stencil points of its sub-boxes,
    or proven sub-boxes of both labels. Sub-boxes still mixed after ``levels`` levels
    leave their box mixed. The sub-boxes are only bounds: the tree keeps its leaves.
    ``geometry`` (int8 (M,), optional): the boxes' geometric labels where known
    (:data:`UNKNOWN` where not). Each level's sub-boxes get theirs before their stencil
    points are looked at (a part of a clear box is clear; the others are tested), so that
    only the points of sub-boxes the geometry leaves mixed are tested one by one.

    Returns
    -------
    tuple
        (labels (M,) int8, force evaluations).
    """
    M, n = lo.shape
    has_f = np.zeros(M, dtype=bool)     # a feasible configuration or sub-box seen
    has_i = np.zeros(M, dtype=bool)     # an infeasible one
    proven = np.zeros(M, dtype=np.int8)  # label of the proven sub-boxes (MIXED: none yet)
    proven[:] = MIXED
    owner = np.arange(M)
    s_lo, s_hi = lo, hi
    geom = np.full(M, UNKNOWN, dtype=np.int8) if geometry is None else geometry.copy()
    evaluations = 0
    for level in range(levels + 1):
        if level:
            s_lo, s_hi = sub_boxes(s_lo, s_hi, 2)
            owner = np.repeat(owner, 1 << n)
            # a part of a clear box is clear; a part of any other box is tested
            geom = np.where(np.repeat(geom, 1 << n) == FEASIBLE, FEASIBLE, UNKNOWN)
        todo = np.nonzero(geom == UNKNOWN)[0]
        if todo.size:
            geom[todo] = geometry_test(model, s_lo[todo], s_hi[todo])
        ok = stencil_feasible(model, s_lo, s_hi, geometry=geom)
        np.logical_or.at(has_f, owner, ok.any(axis=1))
        np.logical_or.at(has_i, owner, ~ok.all(axis=1))
        live = ~(has_f & has_i)[owner]
        owner, s_lo, s_hi, geom = owner[live], s_lo[live], s_hi[live], geom[live]
        if level == 0:
            continue
        lab, ev = classify(model, s_lo, s_hi, geometry=geom)
        evaluations += ev
        for code, seen in ((FEASIBLE, has_f), (INFEASIBLE, has_i)):
            hit = owner[lab == code]
            seen[hit] = True
            proven[hit] = code
        live = (lab == MIXED) & ~(has_f & has_i)[owner]
        owner, s_lo, s_hi, geom = owner[live], s_lo[live], s_hi[live], geom[live]
        if owner.size == 0:
            break
    pending = np.zeros(M, dtype=bool)
    pending[owner] = True
    decided = ~pending & ~(has_f & has_i)
    return np.where(decided, proven, MIXED).astype(np.int8), evaluations


def refine_reference(model: RobotModel, lo: np.ndarray, hi: np.ndarray,
                     levels: int) -> np.ndarray:
    """Slow reference of :func:`refine`: one box at a time, recursive halving in plain
    Python, each sub-box labelled by :func:`classify` on its own; a box is decided when
    every sub-box (at most ``levels`` halvings deep) is proven, all with one label, and no
    stencil point of the box or its sub-boxes contradicts that label."""
    out = np.full(lo.shape[0], MIXED, dtype=np.int8)
    for i in range(lo.shape[0]):
        seen: set[int] = set()

        def look(a: np.ndarray, b: np.ndarray, seen: set[int] = seen) -> None:
            """Record which labels the stencil points of box [a, b] show."""
            pts = stencil_feasible(model, a[None], b[None])[0]
            seen.update(([FEASIBLE] if pts.any() else []) + ([INFEASIBLE] if not pts.all()
                                                              else []))

        def visit(a: np.ndarray, b: np.ndarray, left: int, seen: set[int] = seen) -> bool:
            """Prove box [a, b] through its sub-boxes; False when its owner stays mixed."""
            sa, sb = sub_boxes(a[None], b[None], 2)
            for j in range(sa.shape[0]):
                look(sa[j], sb[j])
                if len(seen) == 2:
                    return False
                lab = int(classify(model, sa[j:j + 1], sb[j:j + 1])[0][0])
                if lab != MIXED:
                    seen.add(lab)
                elif left == 1 or not visit(sa[j], sb[j], left - 1):
                    return False
                if len(seen) == 2:
                    return False
            return True

        look(lo[i], hi[i])
        if len(seen) == 2 or levels == 0:
            continue
        if visit(lo[i], hi[i], levels) and len(seen) == 1:
            out[i] = seen.pop()
    return out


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

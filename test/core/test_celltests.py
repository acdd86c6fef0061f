"""The default cell test: its labels hold on random robots (dense sampling), its pairwise
bounds enclose the row differences, and its vectorised sub-division of the finest leaves
agrees with the plain-Python per-box reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_enclosures import reachable_boxes
from test_properties import robots

from fws_planner.core import celltests, margin, rowbounds
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.interval import Interval
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE, INFEASIBLE, MIXED
from fws_planner.core.tree import build_force_workspace


def dense_points(lo: np.ndarray, hi: np.ndarray, k: int, extra: int, seed: int) -> np.ndarray:
    """A k x k grid over each box (faces and corners included) plus ``extra`` random points:
    (M, k^2 + extra, 2)."""
    u = np.linspace(0.0, 1.0, k)
    grid = np.stack(np.meshgrid(u, u, indexing="ij"), axis=-1).reshape(-1, 2)
    rnd = np.random.default_rng(seed).uniform(size=(lo.shape[0], extra, 2))
    frac = np.concatenate([np.broadcast_to(grid, (lo.shape[0],) + grid.shape), rnd], axis=1)
    return lo[:, None, :] + frac * (hi - lo)[:, None, :]


def wrong_labels(fw, k: int = 9, extra: int = 16, seed: int = 0) -> tuple[int, int]:
    """(feasible leaves holding an infeasible sample, infeasible leaves holding a feasible one)."""
    out = []
    for lab in (FEASIBLE, INFEASIBLE):
        sel = np.nonzero(fw.label == lab)[0]
        bad = 0
        for s in range(0, sel.size, 2000):
            part = sel[s:s + 2000]
            f = margin.feasible(fw.model, dense_points(fw.lo[part], fw.hi[part], k, extra,
                                                       seed))
            bad += int(((~f).any(axis=1) if lab == FEASIBLE else f.any(axis=1)).sum())
        out.append(bad)
    return out[0], out[1]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robots(), st.sampled_from((1, 2)), st.integers(0, 2**31))
def test_the_sound_test_never_mislabels_a_random_robot(params, pose, seed):
    fw = build_force_workspace(PlanarClimber(params, pose=pose), depth=5)
    assert wrong_labels(fw, k=9, extra=24, seed=seed % 1000) == (0, 0)


@pytest.mark.parametrize("name", ("table1", "table2", "table3"))
def test_labels_hold_at_depth_7_with_dense_sampling(name):
    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name(name)), depth=7)
    assert wrong_labels(fw, k=7, extra=8) == (0, 0)


@pytest.mark.parametrize("name", ("table1", "table2"))
def test_refine_agrees_with_the_per_box_reference(name):
    model = PlanarClimber(ClimberParams.from_name(name))
    fw = build_force_workspace(model, depth=5, refine=0)
    mixed = np.nonzero(fw.label == MIXED)[0]
    rng = np.random.default_rng(5)
    pick = rng.choice(mixed, size=min(60, mixed.size), replace=False)
    lo, hi = fw.lo[pick], fw.hi[pick]
    fast, _ = celltests.refine(model, lo, hi, 2)
    slow = celltests.refine_reference(model, lo, hi, 2)
    assert np.array_equal(fast, slow)
    assert (fast != MIXED).any()  # the sub-division decides some of them


def test_refine_only_decides_what_the_whole_box_left_mixed_and_helps():
    model = PlanarClimber(ClimberParams.from_name("table2"))
    plain = build_force_workspace(model, depth=6, refine=0)
    tight = build_force_workspace(model, depth=6)
    assert np.array_equal(plain.level, tight.level) and np.array_equal(plain.index,
                                                                        tight.index)
    changed = plain.label != tight.label
    assert np.all(plain.label[changed] == MIXED)
    assert tight.area(FEASIBLE) > plain.area(FEASIBLE)
    assert tight.area(MIXED) < 0.7 * plain.area(MIXED)


@pytest.mark.parametrize("name", ("table1", "table2", "table3"))
def test_pair_bounds_enclose_the_row_differences(name):
    model = PlanarClimber(ClimberParams.from_name(name), pose=1)
    lo, hi, _ = reachable_boxes(model, 1500, (0.003, 0.08), 2)
    G, _ = model.rows_box(lo, hi)
    pos, neg = G.lo > 1e-9, G.hi < -1e-9
    grad = model.ratio_gradient_box(lo, hi)
    Gs, Rs = model.rows(rowbounds.stencil(lo, hi))
    values = Rs / Gs
    m, k, j = np.nonzero(pos[:, :, None] & neg[:, None, :])
    lb = rowbounds.pair_bound(values, grad, 0.5 * (hi - lo), m, k, j, -1)
    ub = rowbounds.pair_bound(values, grad, 0.5 * (hi - lo), m, k, j, 1)
    q = dense_points(lo, hi, 5, 12, 3)
    Gq, Rq = model.rows(q)
    ratio = Rq / Gq
    f = np.take_along_axis(ratio[m], k[:, None, None], axis=2)[:, :, 0] - np.take_along_axis(
        ratio[m], j[:, None, None], axis=2)[:, :, 0]
    slack = 1e-7 * (1 + np.abs(f))
    finite = np.isfinite(lb) & np.isfinite(ub)
    assert finite.mean() > 0.5
    assert np.all(f >= lb[:, None] - slack) and np.all(f <= ub[:, None] + slack)


def test_decide_on_intervals_by_hand():
    G = Interval(np.array([[1.0, -1.0]]), np.array([[1.0, -1.0]]))
    # lam <= R0 in [2, 3], lam >= -R1 in [-1.5, -1]: feasible
    assert rowbounds.decide(G, Interval(np.array([[2.0, 1.0]]), np.array([[3.0, 1.5]])),
                            Interval(np.array([[2.0, -1.5]]), np.array([[3.0, -1.0]])))[0] == 1
    # lam <= [-3, -2], lam >= [-1, 0]: infeasible
    R = Interval(np.array([[-3.0, 0.0]]), np.array([[-2.0, 1.0]]))
    assert rowbounds.decide(G, R, R / G)[0] == INFEASIBLE

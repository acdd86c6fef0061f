"""Interval and mean-value enclosures contain every value they claim to bound."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fws_planner.core import dual
from fws_planner.core import interval as iv
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams

finite = st.floats(-10.0, 10.0)


@settings(max_examples=200, deadline=None)
@given(finite, st.floats(0.0, 8.0), st.floats(0.0, 1.0))
def test_elementary_functions_enclose_samples(a, width, u):
    x = iv.Interval(np.array([a]), np.array([a + width]))
    t = a + u * width
    for f_iv, f_np in ((iv.cos, np.cos), (iv.sin, np.sin)):
        e = f_iv(x)
        assert e.lo[0] - 1e-12 <= f_np(t) <= e.hi[0] + 1e-12
    s = iv.sq(x)
    assert s.lo[0] - 1e-12 <= t * t <= s.hi[0] + 1e-12
    y = x * iv.cos(x) - x / (x.sq() + 1.0)
    v = t * np.cos(t) - t / (t * t + 1.0)
    assert y.lo[0] - 1e-9 <= v <= y.hi[0] + 1e-9


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(finite, st.floats(0.0, 5.0), st.floats(0.0, 1.0)), min_size=2,
                max_size=2), st.sampled_from([None, "lo", "hi", "both"]), st.floats(-3, 3))
def test_products_enclose_samples_with_infinite_and_zero_bounds(parts, unbounded, k):
    """Interval x interval and interval x number, a batch of several elements where some
    bounds are infinite (one NaN check serves the batch: it must not spoil the others)."""
    (a, wa, ua), (b, wb, ub) = parts
    x = iv.Interval(np.array([a, 0.0, a]), np.array([a + wa, 0.0, a + wa]))
    lo_y = np.array([b, -np.inf if unbounded in ("lo", "both") else b, b])
    hi_y = np.array([b + wb, np.inf if unbounded in ("hi", "both") else b + wb, b + wb])
    y = iv.Interval(lo_y, hi_y)
    p, pk = x * y, x * k
    s, t = a + ua * wa, b + ub * wb
    for i in (0, 2):
        assert p.lo[i] - 1e-9 <= s * t <= p.hi[i] + 1e-9
        assert pk.lo[i] - 1e-9 <= s * k <= pk.hi[i] + 1e-9
    assert p.lo[1] == 0.0 == p.hi[1]  # an exact zero times anything, inf included, is 0
    assert not np.isnan(p.lo).any() and not np.isnan(p.hi).any()


@settings(max_examples=200, deadline=None)
@given(finite, finite, st.floats(0.01, 2.0), st.floats(0.01, 2.0), st.floats(0, 1),
       st.floats(0, 1))
def test_angle_encloses_samples_of_boxes_off_the_origin(x0, y0, wx, wy, u, v):
    x = iv.Interval(np.array([x0]), np.array([x0 + wx]))
    y = iv.Interval(np.array([y0]), np.array([y0 + wy]))
    e = iv.angle(x, y)
    if x0 <= 0 <= x0 + wx and y0 <= 0 <= y0 + wy:
        assert e.lo[0] == -np.inf and e.hi[0] == np.inf  # the origin: any angle
        return
    t = np.arctan2(y0 + v * wy, x0 + u * wx)
    # compare modulo 2 pi, relative to the enclosure's middle
    k = np.round((e.mid[0] - t) / (2 * np.pi))
    t = t + 2 * np.pi * k
    assert e.lo[0] - 1e-12 <= t <= e.hi[0] + 1e-12


def test_dual_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    x0, y0 = rng.uniform(0.5, 2.0, 50), rng.uniform(0.5, 2.0, 50)

    def f(x, y):
        return iv.sqrt(iv.sq(x) + iv.sq(y)) * iv.cos(x * y) + iv.angle(x, y) / (1.0 + x)

    x, y = dual.seed([x0, y0])
    d = f(x, y)
    h = 1e-6
    fx = (f(x0 + h, y0) - f(x0 - h, y0)) / (2 * h)
    fy = (f(x0, y0 + h) - f(x0, y0 - h)) / (2 * h)
    assert np.allclose(d.grad[0], fx, atol=1e-6) and np.allclose(d.grad[1], fy, atol=1e-6)


def reachable_boxes(model, count: int, half_widths: tuple[float, float], seed: int):
    """Random square boxes (lo, hi) wholly inside the kinematic workspace (rad)."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-np.pi, np.pi, (count, 2))
    w = rng.uniform(*half_widths, (count, 1))
    lo, hi = c - w, c + w
    inside = model.reach_box(lo, hi).lo > 0
    return lo[inside], hi[inside], rng


@pytest.mark.parametrize("name", ("table1", "table2", "table3"))
@pytest.mark.parametrize("pose", (1, 2))
def test_climber_row_enclosures_contain_sampled_rows(name, pose):
    model = PlanarClimber(ClimberParams.from_name(name), pose=pose)
    lo, hi, rng = reachable_boxes(model, 3000, (0.005, 0.1), 1)
    G, R = model.rows_box(lo, hi)
    mv = model.ratio_box(lo, hi)
    q = lo[:, None, :] + rng.uniform(size=(len(lo), 20, 2)) * (hi - lo)[:, None, :]
    Gq, Rq = model.rows(q)
    tol = 1e-9 * (1 + np.abs(Rq))
    assert np.all(Gq >= G.lo[:, None, :] - 1e-12) and np.all(Gq <= G.hi[:, None, :] + 1e-12)
    assert np.all(Rq >= R.lo[:, None, :] - tol) and np.all(Rq <= R.hi[:, None, :] + tol)
    sign_definite = (G.lo > 1e-9) | (G.hi < -1e-9)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = Rq / Gq
    ok = sign_definite[:, None, :] & np.isfinite(mv.lo[:, None, :]) & np.isfinite(
        mv.hi[:, None, :])
    ok = np.broadcast_to(ok, ratio.shape)
    rtol = 1e-9 * (1 + np.abs(ratio))
    lo_b = np.broadcast_to(mv.lo[:, None, :], ratio.shape)
    hi_b = np.broadcast_to(mv.hi[:, None, :], ratio.shape)
    assert ok.sum() > 1000
    assert np.all(ratio[ok] >= lo_b[ok] - rtol[ok]) and np.all(ratio[ok] <= hi_b[ok] + rtol[ok])


@pytest.mark.parametrize("name", ("table1", "table2"))
def test_reach_enclosure_holds_and_is_no_looser_than_the_lipschitz_bound(name):
    p = ClimberParams.from_name(name).with_overrides({"b": "0.4"})
    tight = PlanarClimber(p)
    paper = PlanarClimber(p, mean_value_reach=False)
    rng = np.random.default_rng(3)
    c = rng.uniform(-np.pi, np.pi, (4000, 2))
    w = rng.uniform(0.002, 0.2, (4000, 1))
    lo, hi = c - w, c + w
    e, lip = tight.reach_box(lo, hi), paper.reach_box(lo, hi)
    assert np.all(e.lo >= lip.lo - 1e-12) and np.all(e.hi <= lip.hi + 1e-12)
    assert np.mean(e.hi - e.lo < 0.9 * (lip.hi - lip.lo)) > 0.2  # often strictly tighter
    q = lo[:, None, :] + rng.uniform(size=(4000, 24, 2)) * (hi - lo)[:, None, :]
    g = tight.reach(q)
    assert np.all(g >= e.lo[:, None] - 1e-12) and np.all(g <= e.hi[:, None] + 1e-12)

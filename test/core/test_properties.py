"""Property tests (hypothesis) of the model over random valid robots and configurations."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fws_planner.core import margin
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams

SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def robots(draw, symmetric: bool = False):
    L = draw(st.floats(0.3, 2.0))
    a = draw(st.floats(0.3, 0.8)) * L
    b = draw(st.floats(0.3, 0.8)) * L
    W = draw(st.floats(5.0, 1000.0))
    mu_l = draw(st.floats(0.1, 1.2))
    t = [draw(st.floats(0.2, 1.0)) * W * L for _ in range(3)]
    if symmetric:
        return ClimberParams(W=W, a=a, b=b, L=L, h=0.0, mu_left=mu_l, mu_right=mu_l,
                             tau_max=(t[0], t[1], t[0]), tau_min=(-t[0], -t[1], -t[0]))
    h = draw(st.floats(-0.5, 0.5)) * L
    mu_r = draw(st.floats(0.1, 1.2))
    tmin = [-draw(st.floats(0.2, 1.0)) * W * L for _ in range(3)]
    return ClimberParams(W=W, a=a, b=b, L=L, h=h, mu_left=mu_l, mu_right=mu_r,
                         tau_max=tuple(t), tau_min=tuple(tmin))


def agree(x: float, y: float, W: float) -> bool:
    """Equal to 1e-6 W (or 1e-8 relative for large values); a row independent of the
    squeeze (e.g. h/L = mu exactly) makes a route return -inf or a huge negative number:
    both mean 'infeasible whatever the squeeze'."""
    big = 1e6 * W
    if not (np.isfinite(x) and np.isfinite(y)) or max(abs(x), abs(y)) > big:
        x_dead, y_dead = x < -big, y < -big
        return x_dead == y_dead and np.sign(x) == np.sign(y)
    # an interior-point solver is accurate relative to the magnitude of what it solves
    return abs(x - y) < max(1e-6 * W, 1e-8 * max(abs(x), abs(y)))


def reachable(model, seed, n=12):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (400, 2))
    return q[model.reach(q) > 1e-3 * model.params.L][:n]


@SETTINGS
@given(robots(), st.sampled_from((1, 2)), st.integers(0, 2**31))
def test_d_star_routes_agree(params, pose, seed):
    model = PlanarClimber(params, pose=pose)
    q = reachable(model, seed, n=6)
    d = margin.evaluate(model, q).d_star
    for i in range(len(q)):
        g, r = model.lp_rows(q[i])
        assert agree(margin.d_star_highs(g, r), d[i], params.W)
        assert agree(margin.d_star_clarabel(g, r), d[i], params.W)


@SETTINGS
@given(robots(symmetric=True), st.integers(0, 2**31))
def test_mirror_symmetry_of_the_body_space_margin(params, seed):
    """Both limbs elbow-down, h = 0, equal friction, joints 1 and 3 alike, joint 2 symmetric:
    d* at body point (x, y) equals d* at (L - x, y)."""
    model = PlanarClimber(params, pose=1)
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, params.L, (64, 2))
    X[:, 1] = rng.uniform(-params.a - params.b, params.a + params.b, 64)
    Xm = X.copy()
    Xm[:, 0] = params.L - X[:, 0]
    q, qm = model.ik_body(X, "down"), model.ik_body(Xm, "down")
    ok = np.all(np.isfinite(q), -1) & np.all(np.isfinite(qm), -1)
    ok &= (model.reach(np.nan_to_num(q)) > 0) & (model.reach(np.nan_to_num(qm)) > 0)
    d = margin.evaluate(model, q[ok]).d_star
    dm = margin.evaluate(model, qm[ok]).d_star
    assert np.allclose(d, dm, rtol=1e-7, atol=1e-7 * params.W)


@SETTINGS
@given(robots(), st.floats(0.1, 10.0), st.floats(0.1, 10.0), st.integers(0, 2**31))
def test_non_dimensional_invariance(params, kf, kl, seed):
    """d*/W depends on (q, P, mu, tau/(W L), a/L, b/L, h/L) only."""
    model = PlanarClimber(params)
    q = reachable(model, seed)
    base = margin.evaluate(model, q).d_star / params.W
    s = kf * kl  # torques scale with force x length
    scaled = ClimberParams(
        W=params.W * kf, a=params.a * kl, b=params.b * kl, L=params.L * kl, h=params.h * kl,
        mu_left=params.mu_left, mu_right=params.mu_right,
        tau_max=tuple(t * s for t in params.tau_max), tau_min=tuple(t * s for t in params.tau_min))
    other = margin.evaluate(PlanarClimber(scaled), q).d_star / scaled.W
    assert np.allclose(base, other, rtol=1e-7, atol=1e-9)


@SETTINGS
@given(robots(), st.sampled_from((1, 2)), st.integers(0, 2**31))
def test_positive_margin_has_a_squeeze_meeting_every_constraint(params, pose, seed):
    """Checked directly on the wall forces and torques, not through the LP."""
    model = PlanarClimber(params, pose=pose)
    q = reachable(model, seed, n=40)
    res = margin.evaluate(model, q)
    feas = res.d_star > 0
    if not feas.any():
        return
    rep = model.contact_report(q[feas], res.lam[feas])
    fL, fR, tau = rep["f_left"], rep["f_right"], rep["torques"]
    tol = 1e-7 * params.W * max(params.L, 1.0)
    assert np.all(np.abs(fL[:, 1]) <= params.mu_left * fL[:, 0] + tol)
    assert np.all(np.abs(fR[:, 1]) <= -params.mu_right * fR[:, 0] + tol)
    assert np.all(tau <= np.array(params.tau_max) + tol)
    assert np.all(tau >= np.array(params.tau_min) - tol)
    # moment balance about the body, directly from the geometry
    _, X2, _ = model.points(q[feas])
    X2 = np.stack(X2, -1)
    rL, rR = -X2, np.array([params.L, params.h]) - X2
    m = (rL[:, 0] * fL[:, 1] - rL[:, 1] * fL[:, 0]) + (rR[:, 0] * fR[:, 1] - rR[:, 1] * fR[:, 0])
    assert np.allclose(m, -params.force[2], atol=tol)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robots(symmetric=True))
def test_mirror_symmetry_of_the_body_space_fw(params):
    """The FW itself, not only d*: its sound labels never contradict across x = L/2."""
    from fws_planner.core.robot import FEASIBLE, INFEASIBLE
    from fws_planner.core.tree import build_force_workspace

    model = PlanarClimber(params, pose=1)
    fw = build_force_workspace(model, depth=6)
    rng = np.random.default_rng(0)
    X = np.stack([rng.uniform(0.0, params.L, 4000),
                  rng.uniform(-params.a - params.b, params.a + params.b, 4000)], -1)
    Xm = X.copy()
    Xm[:, 0] = params.L - X[:, 0]
    q, qm = model.ik_body(X, "down"), model.ik_body(Xm, "down")
    ok = np.all(np.isfinite(q), -1) & np.all(np.isfinite(qm), -1)
    lab, labm = fw.label_at(q[ok]), fw.label_at(qm[ok])
    assert not np.any((lab == FEASIBLE) & (labm == INFEASIBLE))
    assert not np.any((lab == INFEASIBLE) & (labm == FEASIBLE))

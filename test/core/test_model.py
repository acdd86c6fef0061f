"""The climber model: kinematics, statics and the three d* routes."""

from __future__ import annotations

import numpy as np
import pytest

from fws_planner.core import margin
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams

TABLES = ("table1", "table2", "table3")


def cross2(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def reachable_samples(model, n, seed=0, min_reach=1e-3):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (20 * n, 2))
    return q[model.reach(q) > min_reach][:n]


@pytest.mark.parametrize("name", TABLES)
@pytest.mark.parametrize("pose", (1, 2))
def test_three_d_star_routes_agree(name, pose):
    model = PlanarClimber(ClimberParams.from_name(name), pose=pose)
    q = reachable_samples(model, 60, seed=pose)
    fast = margin.evaluate(model, q).d_star
    W = model.params.W
    for i in range(len(q)):
        g, r = model.lp_rows(q[i])
        assert abs(margin.d_star_clarabel(g, r) - fast[i]) < 1e-6 * W
        assert abs(margin.d_star_highs(g, r) - fast[i]) < 1e-6 * W


@pytest.mark.parametrize("name", TABLES)
def test_sign_of_d_star_matches_a_plain_force_feasibility_lp(name):
    model = PlanarClimber(ClimberParams.from_name(name))
    q = reachable_samples(model, 80, seed=3)
    d = margin.evaluate(model, q).d_star
    for i in range(len(q)):
        if abs(d[i]) < 1e-6 * model.params.W:
            continue
        assert margin.feasible_by_force_lp(*model.statics_matrices(q[i])) == (d[i] > 0)


@pytest.mark.parametrize("pose", (1, 2))
def test_kinematics_close_both_chains(pose):
    p = ClimberParams.from_name("table2").with_overrides({"a": "0.6", "b": "0.45"})
    model = PlanarClimber(p, pose=pose)
    q = reachable_samples(model, 200, seed=1)
    J1, X2, J3 = (np.stack(v, -1) for v in model.points(q))
    C_R = np.array([p.L, p.h])
    assert np.allclose(np.linalg.norm(J1, axis=-1), p.a)
    assert np.allclose(np.linalg.norm(X2 - J1, axis=-1), p.b)
    assert np.allclose(np.linalg.norm(J3 - X2, axis=-1), p.b)
    assert np.allclose(np.linalg.norm(C_R - J3, axis=-1), p.a)
    # pose: J3 clockwise (P=1) or counter-clockwise (P=2) of the direction X2 -> C_R
    side = cross2(C_R - X2, J3 - X2)
    assert np.all(side < 0) if pose == 1 else np.all(side > 0)


@pytest.mark.parametrize("elbow", ("down", "up"))
def test_inverse_kinematics_inverts_forward(elbow):
    model = PlanarClimber(ClimberParams.from_name("table1"))
    rng = np.random.default_rng(5)
    X = rng.uniform(-0.25, 0.25, (500, 2))
    q = model.ik_body(X, elbow=elbow)
    ok = np.all(np.isfinite(q), axis=-1)
    assert ok.sum() > 300
    assert np.allclose(model.body_position(q[ok]), X[ok])
    J1 = np.stack(model.points(q[ok])[0], -1)
    side = cross2(X[ok], J1)
    assert np.all(side <= 1e-12) if elbow == "down" else np.all(side >= -1e-12)
    assert np.all(~np.isfinite(model.ik_body(np.array([[0.5, 0.0]]))))


def test_margin_maximising_squeeze_satisfies_every_constraint_directly():
    model = PlanarClimber(ClimberParams.from_name("table2"))
    q = reachable_samples(model, 400, seed=7)
    res = margin.evaluate(model, q)
    feas = res.d_star > 0
    assert feas.sum() > 50
    rep = model.contact_report(q[feas], res.lam[feas])
    p = model.params
    fL, fR = rep["f_left"], rep["f_right"]
    assert np.all(np.abs(fL[:, 1]) <= p.mu_left * fL[:, 0] + 1e-9)
    assert np.all(np.abs(fR[:, 1]) <= -p.mu_right * fR[:, 0] + 1e-9)
    assert np.all(rep["torques"] <= np.array(p.tau_max) + 1e-9)
    assert np.all(rep["torques"] >= np.array(p.tau_min) - 1e-9)
    # equilibrium of the whole robot
    F = np.array(p.force[:2])
    assert np.allclose(fL + fR + F, 0.0)


def test_unreachable_configuration_has_nan_margin_and_is_not_feasible():
    model = PlanarClimber(ClimberParams.from_name("table1"))
    q = np.array([[np.pi, np.pi]])  # body folded behind the left wall, out of reach
    assert model.reach(q)[0] < 0
    assert np.isnan(margin.evaluate(model, q).d_star[0])
    assert not margin.feasible(model, q)[0]


def test_a_row_independent_of_the_squeeze_with_negative_bound_is_infeasible():
    G = np.array([[0.0, 1.0, -1.0]])
    R = np.array([[-1.0, 5.0, 5.0]])
    assert margin.d_star_closed_form(G, R).d_star[0] == -np.inf
    assert margin.d_star_highs(G[0][:, None], R[0]) == -np.inf
    assert margin.d_star_clarabel(G[0][:, None], R[0]) == -np.inf


def test_joint_ranges_are_enforced_pointwise_and_per_box():
    from fws_planner.core.celltests import joint_test
    from fws_planner.core.robot import FEASIBLE, INFEASIBLE

    p = ClimberParams.from_name("table1").with_overrides(
        {"joint_min": "-2.5,-3.1,-2.5", "joint_max": "2.5,3.1,2.5"})
    model = PlanarClimber(p)
    q = reachable_samples(model, 2000, seed=11)
    ok = model.joint_ok(q)
    assert 0 < ok.sum() < len(q)
    # boxes: labels must agree with every sample inside
    rng = np.random.default_rng(0)
    lo = q - 0.02
    hi = q + 0.02
    inside = model.reach_box(lo, hi).lo > 0
    lab = joint_test(model, lo[inside], hi[inside])
    pts = lo[inside][:, None, :] + rng.uniform(size=(inside.sum(), 16, 2)) * 0.04
    okp = model.joint_ok(pts)
    assert np.all(okp[lab == FEASIBLE]) and not np.any(okp[lab == INFEASIBLE])
    assert (lab == FEASIBLE).any() and (lab == INFEASIBLE).any()

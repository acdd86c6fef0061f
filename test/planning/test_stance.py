"""Stances from contacts, joint angles <-> joint coordinates, transfers, chart paths (pure)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fws_planner.core import margin
from fws_planner.core.angles import wrapped_difference
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.exceptions import InputError
from fws_planner.planning.stance import (
    Contact,
    JointReading,
    Stance,
    chain,
    chart_name,
    derive_stance,
    joint_angles,
    parse_chart,
    pose_from_joint_angles,
    q_from_joint_angles,
    q_from_reading,
    reading_of,
    stance_after_transfer,
)

LIMBS = ("limb1", "limb2", "limb3")
T1 = ClimberParams.from_name("table1")
T2 = ClimberParams.from_name("table2")
L = T1.L


def c(limb, x, y, z=0.0, force=None):
    return Contact(limb, (x, y, z), force)


# ----------------------------------------------------------------- deriving a stance
def test_two_contacts_give_the_stance_chart_and_h():
    s = derive_stance([c("limb2", L, 0.35), c("limb3", 0.0, 0.2)], LIMBS, L)
    assert (s.left, s.right, s.y_left, s.y_right) == ("limb3", "limb2", 0.2, 0.35)
    assert s.h == pytest.approx(0.15)
    assert s.chart == "stance/limb3-limb2" == chart_name("limb3", "limb2")
    assert s.joint_names == ("limb3_knee", "limb3_limb2_body", "limb2_knee")
    assert s.params_for(T1).h == pytest.approx(0.15)
    assert s.to_world(s.to_stance_frame([0.1, 0.5])) == pytest.approx([0.1, 0.5])
    assert s.to_stance_frame([0.1, 0.5]) == pytest.approx([0.1, 0.3])
    left, right = s.contacts(L)
    assert left.point == (0.0, 0.2, 0.0) and right.point == (L, 0.35, 0.0)


def test_contacts_within_the_wall_tolerance_are_on_the_wall():
    s = derive_stance([c("limb1", 0.004, 0.0), c("limb2", L - 0.004, 0.0, 0.004)], LIMBS, L,
                      tolerance=0.005)
    assert s.chart == "stance/limb1-limb2"


@pytest.mark.parametrize("contacts, message", [
    ([], "at least two contacts, got 0"),
    ([c("limb1", 0.0, 0.0)], "at least two contacts, got 1"),
    ([c("limbX", 0.0, 0.0), c("limb2", L, 0.0)], "unknown limb 'limbX'"),
    ([c("limb1", 0.0, 0.0), c("limb1", L, 0.0)], "appears twice"),
    ([c("limb1", 0.0, math.nan), c("limb2", L, 0.0)], "non-finite"),
    ([c("limb1", 0.0, 0.0), c("limb2", math.inf, 0.0)], "non-finite"),
    ([c("limb1", 0.0, 0.0, -math.inf), c("limb2", L, 0.0)], "non-finite"),
    ([c("limb1", 0.0, 0.0, force=(math.nan, 0, 0)), c("limb2", L, 0.0)], "non-finite"),
    ([c("limb1", 0.1, 0.0), c("limb2", L, 0.0)], "on neither wall"),
    ([c("limb1", -0.05, 0.0), c("limb2", L, 0.0)], "on neither wall"),
    ([c("limb1", 0.0, 0.0, 0.2), c("limb2", L, 0.0)], "off the climbing plane"),
    ([c("limb1", 0.0, 0.0), c("limb2", 0.0, 0.2)], "all contacts are on the left wall"),
    ([c("limb1", L, 0.0), c("limb2", L, 0.2)], "all contacts are on the right wall"),
])
def test_bad_contacts_are_refused_with_the_reason(contacts, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(")):
        derive_stance(contacts, LIMBS, L)


def test_three_contacts_pick_the_loaded_limb():
    three = [c("limb1", 0.0, 0.0), c("limb3", 0.0, 0.1), c("limb2", L, 0.05)]
    assert derive_stance(three, LIMBS, L).left == "limb1"  # the lower one by default
    prev = Stance("limb3", "limb2", 0.1, 0.05)
    assert derive_stance(three, LIMBS, L, previous=prev).left == "limb3"
    forced = [c("limb1", 0.0, 0.0, force=(1.0, 0, 0)), c("limb3", 0.0, 0.1, force=(20.0, 0, 0)),
              c("limb2", L, 0.05, force=(-20.0, 0, 0))]
    assert derive_stance(forced, LIMBS, L, previous=Stance("limb1", "limb2", 0, 0.05)).left \
        == "limb3"


def test_charts_parse_back():
    assert parse_chart("stance/limb1-limb2") == ("limb1", "limb2")
    for bad in ("world", "stance/", "stance/limb1", "stance/a-b-c", "stance/-b", "Stance/a-b"):
        assert parse_chart(bad) is None


def test_same_as_compares_limbs_and_heights():
    s = Stance("limb1", "limb2", 0.0, 0.1)
    assert s.same_as(Stance("limb1", "limb2", 0.0, 0.1 + 1e-9))
    assert not s.same_as(Stance("limb1", "limb2", 0.0, 0.11))
    assert not s.same_as(Stance("limb2", "limb1", 0.0, 0.1))
    assert not s.same_as(None)


# ----------------------------------------------------------------- joint angles and q
def reachable_qs(model, n=400, seed=1):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, size=(n * 10, 2))
    q = q[model.reach(q) > 1e-3]
    return q[:n]


@pytest.mark.parametrize("params, pose", [(T1, 1), (T1, 2), (T2, 1), (T2, 2)])
def test_joint_angles_give_back_q_in_both_poses(params, pose):
    model = PlanarClimber(params, pose=pose)
    qs = reachable_qs(model)
    assert len(qs) > 100
    th = joint_angles(model, qs)
    assert th.shape == (len(qs), 3) and np.all((th >= -np.pi) & (th < np.pi))
    back = np.array([q_from_joint_angles(model, t) for t in th])
    assert np.max(np.abs(wrapped_difference(back, qs))) < 1e-9
    other = PlanarClimber(params, pose=3 - pose)
    poses = [pose_from_joint_angles(other, t) for t in th[:50]]
    assert all(p in (pose, None) for p in poses) and poses.count(pose) > 40


@settings(max_examples=60, deadline=None)
@given(q1=st.floats(-math.pi, math.pi), q2=st.floats(-math.pi, math.pi),
       h=st.floats(-0.2, 0.2))
def test_joint_angle_round_trip_for_random_stances(q1, q2, h):
    model = PlanarClimber(T1.with_overrides({"h": h}), pose=1)
    q = np.array([q1, q2])
    if not model.reach(q) > 1e-4:
        return
    back = q_from_joint_angles(model, joint_angles(model, q))
    assert np.max(np.abs(wrapped_difference(back, q))) < 1e-8


def test_joint_angles_that_do_not_close_the_loop_or_show_the_other_pose_are_refused():
    m1 = PlanarClimber(T1, pose=1)
    q = np.array([-0.3, 1.2])
    th = joint_angles(m1, q)
    with pytest.raises(InputError, match="do not close the loop"):
        q_from_joint_angles(m1, th + np.array([0.2, 0.0, 0.0]))
    with pytest.raises(InputError, match="other pose"):
        q_from_joint_angles(m1, joint_angles(PlanarClimber(T1, pose=2), q))
    with pytest.raises(InputError, match="three finite"):
        q_from_joint_angles(m1, [0.1, math.nan, 0.0])
    with pytest.raises(InputError, match="three finite"):
        q_from_joint_angles(m1, [0.1, 0.2])
    assert pose_from_joint_angles(m1, th + np.array([0.2, 0.0, 0.0])) is None


def test_readings_in_joints_or_in_chart_coordinates():
    s = Stance("limb1", "limb2", 0.3, 0.3)
    m = PlanarClimber(s.params_for(T1))
    q = np.array([-0.4, 0.9])
    r = reading_of(s, m, q)
    assert r.names == s.joint_names
    assert q_from_reading(r, s, m) == pytest.approx(q, abs=1e-9)
    extra = JointReading(("other",) + r.names, (5.0,) + r.positions)
    assert q_from_reading(extra, s, m) == pytest.approx(q, abs=1e-9)
    direct = JointReading(("q1", "q2"), (0.1, 0.2), s.chart)
    assert q_from_reading(direct, s, m).tolist() == [0.1, 0.2]
    with pytest.raises(InputError, match="chart 'stance/limb2-limb1'"):
        q_from_reading(JointReading(("q1", "q2"), (0.1, 0.2), "stance/limb2-limb1"), s, m)
    with pytest.raises(InputError, match="does not name the joints"):
        q_from_reading(JointReading(("a", "b", "c"), (0.0, 0.0, 0.0)), s, m)


@pytest.mark.parametrize("names, positions, message", [
    (("a", "b"), (0.0,), "positions"),
    (("a", "a"), (0.0, 1.0), "twice"),
    (("a",), (math.nan,), "non-finite"),
    (("a",), (-math.inf,), "non-finite"),
])
def test_bad_joint_readings_are_refused(names, positions, message):
    with pytest.raises(InputError, match=message):
        JointReading(names, positions)


# ----------------------------------------------------------------- transfers
def test_a_transfer_keeps_the_staying_limb_and_places_the_new_one():
    old = Stance("limb1", "limb2", 0.0, 0.0)
    m_old = PlanarClimber(old.params_for(T1))
    q_old = np.array([-0.2, 1.3])
    here = chain(m_old, old, q_old)
    body = here.body
    # the right limb stays; limb3 is placed on the left wall at y = 0.05
    new = Stance("limb3", "limb2", 0.05, 0.0)
    m_new = PlanarClimber(new.params_for(T1))
    q_new = m_new.ik_body(new.to_stance_frame(body), elbow="down")
    assert np.allclose(chain(m_new, new, q_new).j3, here.j3)  # premise: same right limb
    got = stance_after_transfer(old, here, "limb3", "limb2", joint_angles(m_new, q_new),
                                T1.a, T1.b, L)
    assert got.same_as(new, 1e-9)
    # the left limb stays; limb3 is placed on the right wall at y = 0.03
    new = Stance("limb1", "limb3", 0.0, 0.03)
    m_new = PlanarClimber(new.params_for(T1), pose=2)
    q_new = q_old
    assert m_new.reach(q_new) > 0
    got = stance_after_transfer(old, here, "limb1", "limb3", joint_angles(m_new, q_new),
                                T1.a, T1.b, L)
    assert got.same_as(new, 1e-9)
    with pytest.raises(InputError, match="keeps neither contact"):
        stance_after_transfer(old, here, "limb3", "limb1", joint_angles(m_new, q_new),
                              T1.a, T1.b, L)
    with pytest.raises(InputError, match="not on the walls"):
        stance_after_transfer(old, here, "limb3", "limb2", [0.3, 0.2, 0.1], T1.a, T1.b, L)


def test_chain_points_are_the_model_points_in_world():
    s = Stance("limb1", "limb2", 0.5, 0.5)
    m = PlanarClimber(s.params_for(T1))
    q = np.array([-0.3, 1.1])
    ch = chain(m, s, q)
    assert ch.body == pytest.approx(s.to_world(m.body_position(q)))
    pts = ch.polyline()
    assert pts.shape == (5, 2)
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    assert lengths == pytest.approx([T1.a, T1.b, T1.b, T1.a])
    assert pts[0] == pytest.approx([0.0, 0.5]) and pts[-1] == pytest.approx([L, 0.5])


# ----------------------------------------------------------------- chart paths
# (the time law, transfers and trajectory segments: test_chart_path.py)
def test_waypoints_through_the_library_are_feasible_where_the_fw_says():
    from fws_planner.core.tree import build_force_workspace
    from fws_planner.planning.planner import plan, resolve_body

    model = PlanarClimber(T1)
    fw = build_force_workspace(model, depth=6)
    path = plan(fw, resolve_body(fw, (0.2, 0.15)), resolve_body(fw, (0.15, 0.2)))
    qs = np.array([w.q for w in path.waypoints])
    assert margin.feasible(model, qs).all()
    th = joint_angles(model, qs)
    back = np.array([q_from_joint_angles(model, t) for t in th])
    assert np.max(np.abs(wrapped_difference(back, qs))) < 1e-9


def test_a_stance_on_holds_carries_their_coefficients_into_its_model():
    from fws_planner.core.params import ClimberParams

    base = ClimberParams.from_name("table3")
    plain = Stance("limb1", "limb2", 0.0, 0.4, 1)          # positional, as before
    on = Stance("limb1", "limb2", 0.0, 0.4, 1, 0.3, 0.8, hold_left=2, hold_right=7)
    assert plain.params_for(base).mu_left == base.mu_left
    assert on.params_for(base).mu_left == 0.3 and on.params_for(base).h == 0.4
    assert on.model(base).key() != plain.model(base).key()   # the cache keeps them apart
    moved = Stance("limb2", "limb3", 1.0, 1.4, 1, 0.3, 0.8, hold_left=4, hold_right=9)
    assert moved.model(base).key() == on.model(base).key()   # translation invariance
    assert set(on.to_dict()["left"]) == {"limb", "y", "hold", "mu"} >= set(
        plain.to_dict()["left"])
    assert on.to_dict()["right"] == {"limb": "limb2", "y": 0.4, "hold": 7, "mu": 0.8}
    assert on == Stance("limb1", "limb2", 0.0, 0.4, 1, 0.3, 0.8)   # hold indices are labels
    assert on.same_as(plain)

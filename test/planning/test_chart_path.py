"""The time law of chart paths: cubic Hermite motion within the speed limits of the
commanded joints and the body, transfers, trajectory segments (pure).

The fast routes (closed-form peaks, vectorised velocities) are held against slow, obviously
correct references: a point-by-point loop over numpy.gradient, and scipy's
CubicHermiteSpline sampled densely.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import FwsError
from fws_planner.planning import graph, planner
from fws_planner.planning.chart_path import (
    RETIME_TOLERANCE,
    ChartPath,
    Segment,
    TimeLaw,
    assemble,
    body_from_joint_angles,
    carried_body_ratios,
    coordinates,
    hermite_at,
    hermite_points,
    hermite_velocities,
    peak_ratios,
    peak_speeds,
    retimed,
    trajectory_segments,
    transfer_gaps,
    unwrap,
)
from fws_planner.planning.climb import segment_of
from fws_planner.planning.stance import Stance, joint_angles, q_from_joint_angles
from fws_planner.planning.waypoint import Waypoint

T1 = ClimberParams.from_name("table1")
CHART = "stance/limb1-limb2"
#: Samples per step of the dense references.
DENSE = 400
#: How far above body_speed the body the joints carry may get between the law's 32 instants
#: per step (measured below 0.07 %).
BODY_EXCESS = 2e-3


# ----------------------------------------------------------------- references
def dense_speeds(times, values, velocities, samples=DENSE):
    """|velocity| (steps, samples, k) of scipy's cubic Hermite spline sampled on each step."""
    spline = CubicHermiteSpline(times, values, velocities, axis=0)
    u = np.linspace(0.0, 1.0, samples)
    t = times[:-1, None] + np.diff(times)[:, None] * u[None, :]
    return np.abs(spline.derivative()(t)), spline(t)


def slow_velocities(t, y):
    """hermite_velocities point by point: numpy.gradient's second-order difference inside,
    scaled (direction kept) to at most 3x the larger component of the smaller secant."""
    v = np.zeros_like(y)
    g = np.gradient(y, t, axis=0)
    for i in range(1, len(t) - 1):
        dl = (y[i] - y[i - 1]) / (t[i] - t[i - 1])
        dr = (y[i + 1] - y[i]) / (t[i + 1] - t[i])
        cap = 3 * min(max(abs(dl)), max(abs(dr)))
        size = max(abs(g[i]))
        v[i] = g[i] if size <= cap else g[i] * cap / size
    return v


def test_velocities_are_the_second_order_difference_limited_and_at_rest_at_the_ends():
    rng = np.random.default_rng(3)
    limited = 0
    for _ in range(40):
        n = int(rng.integers(3, 30))
        t = np.cumsum(rng.uniform(0.01, 1.0, n)) - 0.3
        y = np.cumsum(rng.normal(0, 1, (n, 3)) * (rng.random((n, 3)) > 0.2), axis=0)
        v = hermite_velocities(t, y)
        ref = slow_velocities(t, y)
        assert v == pytest.approx(ref, rel=1e-9, abs=1e-12)
        assert not v[0].any() and not v[-1].any()
        g = np.gradient(y, t, axis=0)
        limited += int(np.sum(np.any(np.abs(v[1:-1] - g[1:-1]) > 1e-9, axis=1)))
        # one direction for all joints: each velocity is a multiple of the unlimited one
        inner = v[1:-1]
        cross = inner[:, :, None] * g[1:-1, None, :] - inner[:, None, :] * g[1:-1, :, None]
        assert np.abs(cross).max() <= 1e-9 * max(1.0, np.abs(g).max() ** 2)
    assert limited > 0  # the limiter was exercised


@given(st.lists(st.tuples(st.floats(-2, 2), st.floats(-3, 3), st.floats(-3, 3),
                          st.floats(0.01, 5)), min_size=1, max_size=20))
@settings(max_examples=200, deadline=None)
def test_peak_speed_in_closed_form_equals_the_densely_sampled_spline(steps):
    rest = peak_speeds(np.array([0.0, 1.0]), np.array([[0.0], [1.0]]), np.zeros((2, 1)))
    assert rest[0, 0] == pytest.approx(1.5)  # rest to rest: 1.5 x the mean speed, mid-way
    for dy_, m0_, m1_, h_ in steps:
        t = np.array([0.0, h_])
        y = np.array([[0.0], [dy_]])
        v = np.array([[m0_], [m1_]])
        exact = peak_speeds(t, y, v)[0, 0]
        sampled = dense_speeds(t, y, v, 4001)[0].max()
        assert sampled <= exact * (1 + 1e-12) + 1e-12
        assert exact <= sampled * (1 + 1e-5) + 1e-9


def test_hermite_points_and_hermite_at_are_scipys_spline():
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.1, 1.0, 12))
    y = rng.normal(0, 1, (12, 3))
    v = rng.normal(0, 1, (12, 3))
    spline = CubicHermiteSpline(t, y, v, axis=0)
    for s in rng.uniform(t[0], t[-1], 50):
        assert hermite_at(t, y, v, s) == pytest.approx(spline(s), abs=1e-12)
    assert hermite_at(t, y, v, t[0] - 1) == pytest.approx(y[0])
    assert hermite_at(t, y, v, t[-1] + 1) == pytest.approx(y[-1])
    u = np.linspace(0, 1, 7)
    pts = hermite_points(t, y, v, u)
    ref = spline(t[:-1, None] + np.diff(t)[:, None] * u[None, :])
    assert pts == pytest.approx(ref, abs=1e-12)


# ----------------------------------------------------------------- the law on random paths
def walks(draw, n, k, scale, standstill=0.2):
    steps = [[draw(st.floats(-scale, scale)) * (draw(st.floats(0, 1)) > standstill)
              for _ in range(k)] for _ in range(n - 1)]
    return np.concatenate([np.zeros((1, k)), np.cumsum(np.array(steps).reshape(-1, k), 0)])


@st.composite
def random_segments(draw):
    n = draw(st.integers(2, 30))
    coords = walks(draw, n, 3, draw(st.sampled_from([0.01, 0.05, 0.3, 1.0])))
    coords += draw(st.floats(-3.0, 3.0))
    bodies = walks(draw, n, 2, draw(st.sampled_from([0.001, 0.01, 0.05])))
    law = TimeLaw(body_speed=draw(st.sampled_from([0.02, 0.05, 0.3])),
                  joint_speed=draw(st.sampled_from([0.2, 0.5, 3.0])),
                  min_step=draw(st.sampled_from([0.001, 0.01])))
    return coords, bodies, law


@given(random_segments())
@settings(max_examples=150, deadline=None)
def test_every_joint_and_the_body_keep_their_speed_limits_at_every_instant(case):
    coords, bodies, law = case
    h = law.durations(coords, bodies)
    t = np.concatenate([[0.0], np.cumsum(h)])
    assert np.all(h >= law.min_step) and np.all(np.diff(t) > 0)
    chord = [law.step(coords[i], coords[i + 1], bodies[i], bodies[i + 1])
             for i in range(len(h))]
    assert np.all(h >= np.array(chord) * (1 - 1e-12))  # never faster than the chord allows
    v = hermite_velocities(t, coords)
    vb = hermite_velocities(t, bodies)
    assert not v[0].any() and not v[-1].any()
    speeds, pos = dense_speeds(t, coords, v)
    assert speeds.max() <= law.joint_speed * (1 + 1e-9)
    bspeed = np.hypot(*np.moveaxis(CubicHermiteSpline(t, bodies, vb, axis=0).derivative()(
        t[:-1, None] + np.diff(t)[:, None] * np.linspace(0, 1, DENSE)[None, :]), -1, 0))
    assert bspeed.max() <= law.body_speed * (1 + 1e-9)
    # no joint overshoots the points it moves between by more than its step
    lo = np.minimum(coords[:-1], coords[1:])[:, None, :]
    hi = np.maximum(coords[:-1], coords[1:])[:, None, :]
    step = np.max(hi - lo, axis=2, keepdims=True)
    assert np.all(pos >= lo - step - 1e-12) and np.all(pos <= hi + step + 1e-12)
    # and a limit binds somewhere (to the re-timing's tolerance): the law is not merely slow
    worst = peak_ratios(h, coords, bodies, law.joint_speed, law.body_speed).max()
    assert worst >= 1.0 - RETIME_TOLERANCE or np.all(h <= law.min_step * (1 + 1e-3))


def test_the_lead_example_a_body_joint_limit_now_holds_on_the_body_joint():
    """Issue 11: a 0.5 rad/s limit gave the body joint 1.55 rad/s when q was bounded."""
    model = PlanarClimber(T1, pose=1)
    fw = build_force_workspace(model, depth=6)
    path = planner.plan(fw, planner.resolve_body(fw, (0.20, 0.15)),
                        planner.resolve_body(fw, (0.15, 0.20)))
    seg = segment_of(Stance("limb1", "limb2", 0.0, 0.0), model, path.waypoints)
    law = TimeLaw(body_speed=10.0, joint_speed=0.5)  # the joint limit binds
    ts = trajectory_segments(assemble([seg], law))[0]
    peak = peak_speeds(ts.times, ts.positions, ts.velocities)
    assert peak.max() == pytest.approx(0.5, rel=1e-6)
    qs = np.array([p.q for p in seg.samples])  # q itself moves slower than its joints
    assert np.max(np.abs(np.diff(unwrap(qs), axis=0)) / np.diff(ts.times)[:, None]) < 0.5
    # the old law (chart coordinates at 0.5 rad/s, chords) drove a joint above its limit
    old = [law.step(qs[i], qs[i + 1], (0, 0), (0, 0)) for i in range(len(qs) - 1)]
    chord = np.abs(np.diff(ts.positions, axis=0)) / np.array(old)[:, None]
    assert chord.max() > 1.2 * 0.5


# ----------------------------------------------------------------- the body the joints carry
@pytest.fixture(scope="module")
def table1():
    model = PlanarClimber(T1, pose=1)
    fw = build_force_workspace(model, depth=6)
    comp = graph.components(fw)
    home = comp[fw.locate(planner.resolve_body(fw, (0.20, 0.15))[None])[0]]
    cells = fw.centres[(fw.label == FEASIBLE) & (comp == home)]
    return model, fw, cells


def test_body_from_joint_angles_is_the_model_at_closed_configurations(table1):
    model = table1[0]
    p = model.params
    f = body_from_joint_angles(p.a, p.b, p.L, p.h)
    rng = np.random.default_rng(1)
    q = table1[2][rng.choice(len(table1[2]), 200)]
    th = joint_angles(model, q)
    assert f(th) == pytest.approx(model.body_position(q), abs=1e-12)
    for a in th[:20]:
        assert f(a[None])[0] == pytest.approx(
            model.body_position(q_from_joint_angles(model, a)), abs=1e-12)


@given(st.data())
@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_plans_keep_the_joints_and_the_carried_body_within_their_limits(table1, data):
    model, fw, cells = table1
    i, j = data.draw(st.lists(st.integers(0, len(cells) - 1), min_size=2, max_size=2,
                              unique=True))
    law = TimeLaw(body_speed=data.draw(st.sampled_from([0.02, 0.05, 0.3])),
                  joint_speed=data.draw(st.sampled_from([0.3, 0.5, 3.0])))
    spacing = data.draw(st.sampled_from([0.02, 0.05, 0.15]))
    try:
        path = planner.plan(fw, cells[i], cells[j], spacing=spacing)
    except FwsError:  # a pair the planner refuses is no example
        return
    p = model.params
    body_of = body_from_joint_angles(p.a, p.b, p.L, p.h)
    seg = replace(segment_of(Stance("limb1", "limb2", 0.0, 0.0), model, path.waypoints),
                  body_of=body_of)
    cp = assemble([seg], law)
    ts = trajectory_segments(cp)[0]
    assert ts.times == pytest.approx([pt.t for pt in cp.points])
    bodies = np.array([w.body for w in seg.samples])
    chord = sum(law.step(ts.positions[k], ts.positions[k + 1], bodies[k], bodies[k + 1])
                for k in range(len(bodies) - 1))
    assert chord <= cp.duration <= 1.6 * chord  # 1.5 for a rest-to-rest step of a straight line
    assert not ts.velocities[0].any() and not ts.velocities[-1].any()
    speeds, _pos = dense_speeds(ts.times, ts.positions, ts.velocities, 100)
    assert speeds.max() <= law.joint_speed * (1 + 1e-9)  # all three joints, every instant
    # the body those joint motions carry, 8x denser than the law looks at it
    u = np.linspace(0.0, 1.0, 257)
    th = hermite_points(ts.times, ts.positions, ts.velocities, u)
    b = body_of(th.reshape(-1, 3)).reshape(len(ts.times) - 1, len(u), 2)
    dt = np.diff(ts.times)[:, None] * np.diff(u)[None, :]
    body = np.hypot(*np.moveaxis(np.diff(b, axis=1), -1, 0)) / dt
    assert body.max() <= law.body_speed * (1 + BODY_EXCESS)
    # the joint curves stay near the loop-closing configurations (the mock follows them)
    mid = th[:, len(u) // 2]
    for a in mid[:: max(1, len(mid) // 5)]:
        q_from_joint_angles(model, a, 2e-3)  # raises if the loop opens by > 2 mm


def test_carried_body_ratios_of_a_standstill_and_of_a_uniform_stretch(table1):
    model, fw, _cells = table1
    p = model.params
    f = body_from_joint_angles(p.a, p.b, p.L, p.h)
    path = planner.plan(fw, planner.resolve_body(fw, (0.20, 0.15)),
                        planner.resolve_body(fw, (0.15, 0.20)))
    th = unwrap(joint_angles(model, np.array([w.q for w in path.waypoints])))
    h = np.full(len(th) - 1, 0.1)
    r = carried_body_ratios(h, th, f, 0.05)
    assert r == pytest.approx(carried_body_ratios(2 * h, th, f, 0.05) * 2)
    assert carried_body_ratios(h[:1], np.repeat(th[:1], 2, 0), f, 0.05) == pytest.approx([0.0])


# ----------------------------------------------------------------- segments, transfers
def test_time_law_of_standstills_seams_and_a_body_bound():
    law = TimeLaw(body_speed=0.1, joint_speed=1.0, transfer_duration=0.5, min_step=0.01)
    s = [Waypoint((0.0, 1.0), (0.1, 0.0)), Waypoint((0.0, 1.0), (0.1, 0.0)),  # a standstill
         Waypoint((3.1, 1.0), (0.1, 0.0)), Waypoint((-3.1, 1.0), (0.1, 0.2))]  # across the seam
    p = assemble([Segment(CHART, s)], law)
    t = np.array([pt.t for pt in p.points])
    assert np.all(np.diff(t) > 0) and t[0] == 0.0
    assert 0.01 <= t[1] - t[0] <= 0.01 * (1 + 1e-3)  # standing still: the shortest step
    x = coordinates(p.points)
    assert x[3, 0] == pytest.approx(3.1 + (2 * np.pi - 6.2))  # unwrapped, not -3.1
    v = hermite_velocities(t, x)
    assert peak_speeds(t, x, v).max() <= 1.0 * (1 + 1e-9)
    b = np.array([pt.body for pt in p.points])
    pb = peak_speeds(t, b, hermite_velocities(t, b))
    assert np.hypot(pb[:, 0], pb[:, 1]).max() <= 0.1 * (1 + 1e-9)
    assert t[3] - t[2] >= 2.0  # 0.2 m at 0.1 m/s at least


def test_a_transfer_is_two_consecutive_points_in_different_charts():
    law = TimeLaw(transfer_duration=0.7)
    W = Waypoint
    a = Segment(CHART, [W((0.0, 1.0), (0.1, 0.0), (1, 2, 3), (0.1, 0.2), 5.0, (0.1, 0.2, 0.3)),
                        W((0.1, 1.1), (0.12, 0.0), (1, 2, 3), (0.1, 0.2), 4.0,
                          (0.2, 0.2, 0.3))], ("a", "b", "c"))
    b = Segment("stance/limb3-limb2", [
        W((0.5, -2.0), (0.12, 0.0), (3, 2, 1), (0.2, 0.1), 6.0, (0.4, 0.5, 0.6)),
        W((0.6, -2.1), (0.13, 0.01), (3, 2, 1), (0.2, 0.1), 7.0, (0.5, 0.5, 3.1)),
        W((0.7, -2.2), (0.14, 0.02), (3, 2, 1), (0.2, 0.1), 7.0, (0.6, 0.5, -3.1))],
        ("d", "e", "c"))
    p = assemble([a, b], law)
    assert p.transfers() == [1] and p.segments() == [(0, 1), (2, 4)]
    assert p.charts == ["stance/limb1-limb2", "stance/limb3-limb2"]
    assert p.points[2].t - p.points[1].t == pytest.approx(0.7)
    assert transfer_gaps(p) == [0.0]
    assert p.min_d_star == 4.0
    segs = trajectory_segments(p)
    assert [s.chart for s in segs] == p.charts and segs[1].joint_names == ("d", "e", "c")
    assert segs[0].start == 0.0 and segs[1].start == pytest.approx(p.points[2].t)
    assert segs[1].times[0] == 0.0 and segs[1].positions[0].tolist() == [0.4, 0.5, 0.6]
    assert segs[1].positions[2, 2] == pytest.approx(3.1 + (2 * np.pi - 6.2))  # continuous
    assert segs[1].efforts[0].tolist() == [3, 2, 1]
    for s in segs:  # at rest at both ends, the velocities the law bounded
        assert s.velocities == pytest.approx(hermite_velocities(s.times, s.positions))
        assert not s.velocities[0].any() and not s.velocities[-1].any()
        assert peak_speeds(s.times, s.positions, s.velocities).max() <= law.joint_speed * (
            1 + 1e-9)


def test_retimed_gives_each_run_its_own_body_map_even_when_a_chart_repeats():
    law = TimeLaw(body_speed=0.05, joint_speed=0.5, transfer_duration=0.3)
    W = Waypoint

    def run(chart, y0):
        return Segment(chart, [W((0.1 * k, 1.0), (0.1 + 0.01 * k, y0), (0, 0, 0), (0, 0), 1.0,
                                 (0.0, 0.1 * k, 0.0)) for k in range(4)], ("a", "b", "c"))
    segs = [run(CHART, 0.0), run("stance/limb3-limb2", 0.0), run(CHART, 0.1)]
    plain = assemble(segs, law)
    assert retimed(plain, law).points == plain.points
    slow = lambda th: np.stack([10 * th[:, 1], 0 * th[:, 1]], -1)  # noqa: E731
    again = retimed(plain, law, [None, None, slow])
    runs = again.segments()
    assert [again.points[a].t for a, _ in runs[:2]] == [plain.points[a].t for a, _ in runs[:2]]
    last = np.diff([pt.t for pt in again.points[runs[2][0]:]])
    assert np.all(last > np.diff([pt.t for pt in plain.points[runs[2][0]:]]))
    with pytest.raises(ValueError, match="2 body maps for 3 segments"):
        retimed(plain, law, [None, None])
    assert retimed(ChartPath(()), law).points == ()


def test_a_single_point_segment_has_no_moves():
    law = TimeLaw()
    assert law.durations(np.zeros((1, 3))).shape == (0,)
    p = assemble([Segment(CHART, [Waypoint((0.1, 1.0), (0.1, 0.0), joint_angles=(1, 2, 3))])],
                 law)
    assert [pt.t for pt in p.points] == [0.0]
    s = trajectory_segments(p)[0]
    assert s.times.tolist() == [0.0] and s.velocities.tolist() == [[0.0, 0.0, 0.0]]
    assert hermite_at(s.times, s.positions, s.velocities, 0.5).tolist() == [1.0, 2.0, 3.0]

"""Trajectories a stock controller accepts, and stamps that mean time (issue 11, items 1 and
4), over real DDS: the node and the mock climber as ``python -m`` processes on the
session's private domain over loopback, a client in this process.

Every JointTrajectory the node publishes, for a plan and for a climb, is held to the rules
of ros2_controllers' joint_trajectory_controller (``jtc_rules``: a position-interface
controller of the robot's joints with ``allow_partial_joints_goal``) at the time it was
received; its joint motion, the cubic Hermite curves through its positions and velocities,
is sampled against ``joint_speed`` on all three joints, and the body those motions carry
(through the model, not the law's own kinematics) against ``body_speed``. The stamps of the
GetPlan answer and of ``~/body_path`` are absolute: the node clock at the plan's start plus
the time from the start, which is the trajectory's ``time_from_start``. With
``trajectory_effort`` the points carry the planned torques, for an effort-interface
controller only. The mock executes the position + velocity trajectories to the goal.
"""

from __future__ import annotations

import itertools
import threading
from dataclasses import replace

import numpy as np
import pytest
from jtc_rules import Controller, sanity_violations, violations
from scipy.interpolate import CubicHermiteSpline
from trajectory_msgs.msg import JointTrajectory

from fws_planner.core import margin
from fws_planner.core.angles import wrapped_difference
from fws_planner.planning.stance import (
    joint_angles,
    parse_chart,
    pose_from_joint_angles,
    q_from_joint_angles,
)
from fws_planner.ros.client import joint_error, wait_until_idle
from fws_planner.ros.harness import START_BODY, START_STANCE, model_of, stance_of, start_pair
from fws_planner.ros.inputs import robot_joint_names
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.processes import leftover_processes, private_domain
from msg_adapters.paths import Endpoint, PlanRequest, body_path_from_msg, chart_path_from_msg
from msg_adapters.stamps import nanoseconds_from_time
from msg_adapters.trajectory import trajectory_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

JOINT_SPEED, BODY_SPEED, TRANSFER = 2.0, 0.2, 0.5
PARAMS = {"body_speed": BODY_SPEED, "joint_speed": JOINT_SPEED,
          "transfer_duration": TRANSFER, "diagnostics_period": 0.5}
JOINTS = tuple(sorted(n for n in robot_joint_names(("limb1", "limb2", "limb3"))
                      if n not in ("q1", "q2")))
POSITION = Controller(JOINTS, allow_partial_joints_goal=True)
EFFORT = replace(POSITION, has_effort_command_interface=True)
#: How far above body_speed the body may get between the law's instants (see
#: test/planning/test_chart_path.py: measured below 0.07 %).
BODY_EXCESS = 2e-3
CLIMB_GOAL = (0.15, 0.30)


class Received:
    """Every ~/joint_trajectory message with the client clock's time of receipt (ns), and
    the time the planner published it (the DDS source timestamp, ns: the same system
    clock, and free of the client's own callback delays)."""

    def __init__(self, client) -> None:
        self.client = client
        self.lock = threading.Lock()
        self.items: list[tuple[int, JointTrajectory]] = []
        self.sent: list[int] = []
        client.node.create_subscription(JointTrajectory, f"{client.planner}/joint_trajectory",
                                        self._on, 100)

    def _on(self, msg: JointTrajectory, info: dict) -> None:
        now = self.client.node.get_clock().now().nanoseconds
        with self.lock:
            self.items.append((now, msg))
            self.sent.append(int(info["source_timestamp"]))

    def since(self, k: int) -> list[tuple[int, JointTrajectory]]:
        with self.lock:
            return list(self.items[k:])

    def sent_since(self, k: int) -> list[int]:
        with self.lock:
            return list(self.sent[k:])


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    p = start_pair(tmp_path_factory.mktemp("ros_trajectories"), PARAMS)
    p.received = Received(p.client)
    yield p
    p.stop()
    assert not leftover_processes(p.pids)


def now_ns(pair) -> int:
    return pair.client.node.get_clock().now().nanoseconds


def ask(pair, goal, climb=False):
    """A plan from the mock's joint state, once the mock is at rest: (answer, the client
    clock just before the call and just after the answer (ns), index of the first
    trajectory it publishes)."""
    c = pair.client
    if c.snapshot("trajectories"):
        wait_until_idle(c, 60)
    k = len(pair.received.since(0))
    before = now_ns(pair)
    resp = c.plan(PlanRequest(None, Endpoint("world", *goal)), timeout=90, climb=climb)
    after = now_ns(pair)
    assert len(resp.plan.poses) >= 2, pair.logs_text()
    return resp, before, after, k


def stamps_ns(path_msg) -> np.ndarray:
    return np.array([nanoseconds_from_time(ps.header.stamp) for ps in path_msg.poses])


def check_motion(seg, model, stance) -> tuple[float, float]:
    """The largest joint speed (rad/s) and carried body speed (m/s) of one trajectory
    segment, sampled on scipy's cubic Hermite spline through its points (64 instants per
    step), the body through the model (q_from_joint_angles); asserts the joint curves
    close the loop within 2 mm where sampled."""
    t, x, v = seg.times, np.unwrap(seg.positions, axis=0), seg.velocities
    spline = CubicHermiteSpline(t, x, v, axis=0)
    u = np.linspace(0.0, 1.0, 65)
    tt = (t[:-1, None] + np.diff(t)[:, None] * u[None, :]).ravel()
    joint = float(np.max(np.abs(spline.derivative()(tt))))
    th = spline(tt)
    qs = np.array([q_from_joint_angles(model, a, 2e-3) for a in th])
    b = np.array([stance.to_world(model.body_position(q)) for q in qs])
    b = b.reshape(len(t) - 1, len(u), 2)
    dt = np.diff(t)[:, None] * np.diff(u)[None, :]
    body = float(np.max(np.hypot(*np.moveaxis(np.diff(b, axis=1), -1, 0)) / dt))
    return joint, body


def accepted(items, controller=POSITION) -> None:
    for received_ns, msg in items:
        assert violations(msg, controller, received_ns) == []
        assert sanity_violations(msg) == []


# ----------------------------------------------------------------- a plan in one stance
def test_a_plans_trajectory_passes_a_stock_controller_and_keeps_the_joint_speed(pair):
    resp, before, after, k = ask(pair, DEMO_GOAL)
    c = pair.client
    assert c.wait_for(lambda: len(pair.received.since(k)) >= 1, 10)
    items = pair.received.since(k)
    assert len(items) == 1
    accepted(items)
    msg = items[0][1]
    assert nanoseconds_from_time(msg.header.stamp) == 0  # start on receipt
    assert all(len(p.velocities) == 3 and not p.effort and not p.accelerations
               for p in msg.points)
    assert list(msg.points[0].velocities) == list(msg.points[-1].velocities) == [0.0] * 3
    seg = trajectory_from_msg(msg)
    stance = START_STANCE
    model = model_of(stance, pose_from_joint_angles(model_of(stance), seg.positions[0]) or 1)
    joint, body = check_motion(seg, model, stance)
    assert joint <= JOINT_SPEED * (1 + 1e-6) and body <= BODY_SPEED * (1 + BODY_EXCESS)
    assert max(joint / JOINT_SPEED, body / BODY_SPEED) > 0.99  # a limit binds: not slow
    # the positions are the answer's configurations' joint angles
    cp = chart_path_from_msg(resp.plan)
    qs = np.array([p.q for p in cp.points])
    assert np.max(np.abs(wrapped_difference(seg.positions, joint_angles(model, qs)))) < 1e-9

    # stamps: absolute, the plan's start (within the call) plus the time from the start
    st = stamps_ns(resp.plan)
    assert before <= st[0] <= after
    assert np.all(np.diff(st) > 0)
    tfs = np.array([nanoseconds_from_time(p.time_from_start) for p in msg.points])
    assert (st - st[0]).tolist() == tfs.tolist()  # to the nanosecond
    assert c.wait_for(lambda: c.snapshot("body_path") is not None
                      and stamps_ns(c.snapshot("body_path"))[0] == st[0], 10)
    bp = c.snapshot("body_path")
    assert stamps_ns(bp).tolist() == st.tolist()
    xy, t = body_path_from_msg(bp)
    assert t == pytest.approx((st - st[0]) * 1e-9, abs=1e-9)
    assert xy[-1] == pytest.approx(DEMO_GOAL, abs=1e-6)
    chords = np.hypot(*np.diff(xy, axis=0).T) / np.diff(t)
    assert chords.max() <= BODY_SPEED * (1 + 1e-6)


def test_the_mock_executes_positions_and_velocities_to_the_goal(pair):
    c = pair.client
    resp, _before, _after, _k = ask(pair, START_BODY)
    cp = chart_path_from_msg(resp.plan)
    assert c.wait_for(lambda: joint_error(c) < 1e-3, cp.duration + 15, 0.05), pair.logs_text()
    js = c.snapshot("joint_states")
    th = [dict(zip(js.name, js.position))[n] for n in START_STANCE.joint_names]
    model = model_of(START_STANCE, pose_from_joint_angles(model_of(START_STANCE), th) or 1)
    q = q_from_joint_angles(model, th, 2e-3)
    assert model.body_position(q) == pytest.approx(START_BODY, abs=1e-3)
    assert "interpolating linearly" not in pair.mock.log()  # it followed the joint curves
    assert "trajectory refused" not in pair.mock.log()


# ----------------------------------------------------------------- a climb
def test_every_segment_of_a_climb_passes_and_its_stamps_queue_up(pair):
    c = pair.client
    n_stances = len(c.snapshot("stances"))
    resp, before, after, k = ask(pair, CLIMB_GOAL, climb=True)
    cp = chart_path_from_msg(resp.plan)
    charts = cp.charts
    assert len(cp.transfers()) >= 1, pair.logs_text()
    assert c.wait_for(lambda: len(pair.received.since(k)) >= len(charts), cp.duration + 10)
    items = pair.received.since(k)
    assert [m.header.frame_id for _, m in items] == charts
    accepted(items)
    st = stamps_ns(resp.plan)
    assert before <= st[0] <= after and np.all(np.diff(st) > 0)
    sent = pair.received.sent_since(k)
    ends = []
    for (first, _last), (_received, msg), published in zip(cp.segments(), items, sent):
        start = nanoseconds_from_time(msg.header.stamp)
        if ends:  # a controller replaces its trajectory with each message: a later segment
            # is sent once the one before has ended, and before it is due
            assert ends[-1] <= published <= start, (ends[-1], published, start)
        ends.append(st[first] + nanoseconds_from_time(msg.points[-1].time_from_start))
        # the first starts on receipt; each next one at the absolute time of its first pose
        assert start == (0 if first == 0 else st[first])
        tfs = np.array([nanoseconds_from_time(p.time_from_start) for p in msg.points])
        # to the nanosecond (times from the segment's start are rounded once more)
        assert np.abs(st[first:first + len(tfs)] - st[first] - tfs).max() <= 1
        assert all(not p.effort and len(p.velocities) == 3 for p in msg.points)
    for i in cp.transfers():  # the transfer time between the two sides
        assert st[i + 1] - st[i] == round(TRANSFER * 1e9)
    bp = c.wait_for(lambda: (lambda m: m if m is not None and len(m.poses) == len(cp)
                             else None)(c.snapshot("body_path")), 10)
    assert stamps_ns(bp).tolist() == st.tolist()

    # the mock executes it, and every segment kept its limits in its own stance
    assert c.wait_for(lambda: joint_error(c) < 1e-3 and stance_of(c.snapshot("stance")).chart
                      == charts[-1], cp.duration + 30, 0.05), pair.logs_text()
    stances = [START_STANCE]
    for m in c.snapshot("stances")[n_stances:]:
        s = stance_of(m)
        if not s.same_as(stances[-1], 1e-9):
            stances.append(s)
    assert [s.chart for s in stances] == charts
    worst = [0.0, 0.0]
    for (_r, msg), stance in zip(items, stances):
        seg = trajectory_from_msg(msg)
        model = model_of(stance, pose_from_joint_angles(model_of(stance), seg.positions[0]) or 1)
        joint, body = check_motion(seg, model, stance)
        worst = [max(worst[0], joint), max(worst[1], body)]
    assert worst[0] <= JOINT_SPEED * (1 + 1e-6) and worst[1] <= BODY_SPEED * (1 + BODY_EXCESS)
    for a, b in itertools.pairwise(charts):  # one limb stays at each transfer
        assert len(set(parse_chart(a)) & set(parse_chart(b))) == 1


# ----------------------------------------------------------------- effort for an effort controller
def test_trajectory_effort_adds_the_planned_torques_for_an_effort_controller(launched,
                                                                              tmp_path):
    # a domain of its own: the module's pair is still up, and a second /fws_planner there
    # would answer in its place
    p = launched(start_pair, tmp_path, {**PARAMS, "trajectory_effort": True},
                 domain=private_domain(), client_name="fws_effort_client")
    p.received = Received(p.client)
    resp, _before, _after, k = ask(p, DEMO_GOAL)
    assert p.client.wait_for(lambda: len(p.received.since(k)) >= 1, 10)
    (received_ns, msg), = p.received.since(k)
    assert violations(msg, EFFORT, received_ns) == [] and sanity_violations(msg) == []
    refused = violations(msg, POSITION, received_ns)
    assert refused and all("effort" in r for r in refused)
    cp = chart_path_from_msg(resp.plan)
    qs = np.array([pt.q for pt in cp.points])
    seg = trajectory_from_msg(msg)
    model = model_of(START_STANCE, pose_from_joint_angles(model_of(START_STANCE),
                                                          seg.positions[0]) or 1)
    tau = model.contact_report(qs, margin.evaluate(model, qs).lam)["torques"]
    assert seg.efforts == pytest.approx(np.asarray(tau), abs=1e-9)  # N m, at each point
    assert all(len(pt.velocities) == 3 for pt in msg.points)

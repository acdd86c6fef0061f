"""What the adapters make, held to the rules a stock controller applies, and stamps that
mean time.

``jtc_rules`` (test/ros/jtc_rules.py) transcribes ros2_controllers'
joint_trajectory_controller ``validate_trajectory_msg``; here it checks the adapter's
JointTrajectory of library plans (no effort by default, effort only for an effort-interface
controller) and is itself shown to refuse what the controller refuses. The DDS tests apply
it to what the node publishes (test/ros/test_trajectories.py).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import pytest
from builtin_interfaces.msg import Duration, Time
from std_msgs.msg import Header

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import planner
from fws_planner.planning.chart_path import (
    ChartPath,
    TimeLaw,
    assemble,
    body_from_joint_angles,
    trajectory_segments,
)
from fws_planner.planning.climb import segment_of
from fws_planner.planning.stance import Stance
from fws_planner.planning.waypoint import Waypoint
from fws_planner.ros.inputs import robot_joint_names
from msg_adapters.paths import (
    body_path_from_msg,
    body_path_to_msg,
    chart_path_from_msg,
    chart_path_to_msg,
)
from msg_adapters.stamps import nanoseconds_from_time, seconds_between
from msg_adapters.trajectory import trajectory_to_msg

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "ros"))
from jtc_rules import Controller, sanity_violations, violations

#: The robot's joints; a position-interface controller of all of them that takes
#: trajectories of some (each plan commands the three joints of one pair).
JOINTS = tuple(sorted(n for n in robot_joint_names(("limb1", "limb2", "limb3"))
                      if n not in ("q1", "q2")))
POSITION = Controller(JOINTS, allow_partial_joints_goal=True)
EFFORT = replace(POSITION, has_effort_command_interface=True)
NOW = 1_700_000_000 * 10**9  # ns


@pytest.fixture(scope="module")
def plan_segments():
    stance = Stance("limb1", "limb2", 0.0, 0.0)
    model = PlanarClimber(stance.params_for(ClimberParams.from_name("table1")), pose=1)
    fw = build_force_workspace(model, depth=6)
    p = model.params
    out = []
    for goal in ((0.15, 0.20), (0.24, 0.13)):
        path = planner.plan(fw, planner.resolve_body(fw, (0.20, 0.15)),
                            planner.resolve_body(fw, goal))
        seg = replace(segment_of(stance, model, path.waypoints),
                      body_of=body_from_joint_angles(p.a, p.b, p.L, p.h))
        out += trajectory_segments(assemble([seg], TimeLaw()))
    return out


def test_the_adapters_trajectories_pass_a_position_controller(plan_segments):
    for seg in plan_segments:
        for stamp in (0.0, NOW * 1e-9 + 1.0):
            msg = trajectory_to_msg(seg, stamp)
            assert violations(msg, POSITION, NOW) == [] and sanity_violations(msg) == []
            assert all(len(p.velocities) == 3 and not p.effort and not p.accelerations
                       for p in msg.points)
            assert list(msg.points[-1].velocities) == [0.0, 0.0, 0.0]
            assert list(msg.points[0].velocities) == [0.0, 0.0, 0.0]
        # the joints are the pair's only: the controller's own check without partial goals
        strict = replace(POSITION, allow_partial_joints_goal=False)
        assert violations(trajectory_to_msg(seg), strict, NOW)[0].startswith("joints on")


def test_efforts_go_only_to_an_effort_interface_controller(plan_segments):
    seg = plan_segments[0]
    msg = trajectory_to_msg(seg, effort=True)
    assert violations(msg, EFFORT, NOW) == []
    assert [list(p.effort) for p in msg.points] == seg.efforts.tolist()
    refused = violations(msg, POSITION, NOW)
    assert len(refused) == len(msg.points) and all("effort" in r for r in refused)


def test_the_rules_refuse_what_the_controller_refuses(plan_segments):
    """The checker is no rubber stamp: each rule of validate_trajectory_msg, broken once."""
    good = trajectory_to_msg(plan_segments[0])
    cases = {
        "empty joint names": lambda m: setattr(m, "joint_names", []),
        "empty trajectory": lambda m: setattr(m, "points", []),
        "doesn't match the controller's joints":
            lambda m: setattr(m, "joint_names", ["limb1_knee", "limb1_limb2_body", "elbow"]),
        "last point is not zero": lambda m: setattr(m.points[-1], "velocities", [0.0, 1e-3, 0]),
        "ends in the past": lambda m: setattr(m.header, "stamp", Time(sec=1000)),
        "not strictly increasing": lambda m: setattr(m.points[2], "time_from_start",
                                                     m.points[1].time_from_start),
        "positions (2)": lambda m: setattr(m.points[1], "positions", [0.0, 0.0]),
        "velocities (1)": lambda m: setattr(m.points[1], "velocities", [0.0]),
        "accelerations (2)": lambda m: setattr(m.points[1], "accelerations", [0.0, 0.0]),
        "effort given": lambda m: setattr(m.points[3], "effort", [0.0, 0.0, 0.0]),
    }
    for needle, edit in cases.items():
        msg = trajectory_to_msg(plan_segments[0])
        edit(msg)
        found = violations(msg, POSITION, NOW)
        assert found and needle in found[0], (needle, found)  # what the controller logs
    # a start in the future is fine, and so is one that ends just now
    last = nanoseconds_from_time(good.points[-1].time_from_start)
    good.header.stamp = Time(sec=(NOW - last) // 10**9, nanosec=(NOW - last) % 10**9)
    assert violations(good, POSITION, NOW) == []
    good.points[0].positions = [float("nan"), 0.0, 0.0]  # the controller does not look
    assert violations(good, POSITION, NOW) == []
    assert sanity_violations(good) == ["point 0: non-finite positions"]
    integrating = replace(POSITION, allow_integration_in_goal_trajectories=True)
    msg = trajectory_to_msg(plan_segments[0])
    msg.points[1].positions = []
    assert violations(msg, integrating, NOW) == []
    msg.points[1].velocities = []
    assert "no position, velocity or acceleration" in violations(msg, integrating, NOW)[0]


def test_the_first_point_may_be_at_zero_and_time_is_read_to_the_nanosecond(plan_segments):
    msg = trajectory_to_msg(plan_segments[0])
    assert msg.points[0].time_from_start == Duration(sec=0, nanosec=0)
    msg.points[1].time_from_start = Duration(sec=0, nanosec=1)
    msg.points[2].time_from_start = Duration(sec=0, nanosec=2)
    assert violations(msg, POSITION, NOW) == []


# ----------------------------------------------------------------- stamps that mean time
def timed_path() -> ChartPath:
    a, b = "stance/limb1-limb2", "stance/limb3-limb2"
    return ChartPath((Waypoint((0.1, 1.2), (0.15, 0.1), chart=a, t=0.0),
                      Waypoint((0.2, 1.1), (0.16, 0.1), chart=a, t=0.4),
                      Waypoint((-0.5, 2.0), (0.16, 0.1), chart=b, t=1.4),
                      Waypoint((-0.4, 2.1), (0.17, 0.12), chart=b, t=1.9)))


def test_plan_and_body_path_stamps_are_the_start_plus_the_time_from_it():
    p = timed_path()
    start = Time(sec=1_765_000_000, nanosec=987_654_321)
    header = Header(stamp=start, frame_id="world")
    for to_msg in (chart_path_to_msg, body_path_to_msg):
        for msg in (to_msg(p, header), to_msg(p, Header(), start=start)):
            got = [nanoseconds_from_time(ps.header.stamp) for ps in msg.poses]
            want = [nanoseconds_from_time(start) + round(pt.t * 1e9) for pt in p.points]
            assert got == want  # to the nanosecond, though the epoch is 1.8e18 ns
    msg = chart_path_to_msg(p, Header(), start=1_765_000_000.5)
    assert seconds_between(msg.poses[-1].header.stamp, Time(sec=1_765_000_000)) == \
        pytest.approx(0.5 + 1.9, abs=1e-6)
    # back: times from the start, the first pose's stamp unless the start is given
    back = chart_path_from_msg(chart_path_to_msg(p, header))
    assert [x.t for x in back.points] == pytest.approx([x.t for x in p.points], abs=1e-9)
    later = chart_path_from_msg(chart_path_to_msg(p, header), start=start)
    assert [x.t for x in later.points] == pytest.approx([x.t for x in p.points], abs=1e-9)
    earlier = chart_path_from_msg(chart_path_to_msg(p, header),
                                  start=Time(sec=start.sec - 1, nanosec=start.nanosec))
    assert [x.t for x in earlier.points] == pytest.approx([1 + x.t for x in p.points])
    xy, t = body_path_from_msg(body_path_to_msg(p, header))
    assert t == pytest.approx([x.t for x in p.points], abs=1e-9)
    assert xy.tolist() == [list(x.body) for x in p.points]
    _, t = body_path_from_msg(body_path_to_msg(p, header),
                              start=Time(sec=start.sec + 1, nanosec=start.nanosec))
    assert t == pytest.approx([x.t - 1 for x in p.points])
    # without a header nor a start, time zero: the stamps are the times themselves
    msg = chart_path_to_msg(p)
    assert [nanoseconds_from_time(ps.header.stamp) for ps in msg.poses] == \
        [round(x.t * 1e9) for x in p.points]

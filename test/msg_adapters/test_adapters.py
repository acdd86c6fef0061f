"""Every msg_adapters conversion, both ways, and its refusals (no DDS: messages only)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetPlan
from sensor_msgs.msg import JointState, MultiDOFJointState
from std_msgs.msg import Header, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from fws_planner.core import margin
from fws_planner.core.bodyspace import (
    CATEGORY_NAMES,
    FREE,
    GEOMETRIC,
    JOINT_RANGE,
    OBSTACLE,
    OUT_OF_REACH,
    UNRESOLVED,
    body_map,
)
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.core.tree import build_force_workspace
from fws_planner.exceptions import InputError
from fws_planner.planning.chart_path import ChartPath, TrajectorySegment
from fws_planner.planning.stance import Contact, JointReading
from fws_planner.planning.waypoint import Waypoint
from fws_planner.viz import palette
from msg_adapters.contacts import contacts_from_msg, contacts_to_msg
from msg_adapters.diagnostics import (
    ERROR,
    OK,
    WARN,
    Diagnostic,
    diagnostics_from_msg,
    diagnostics_to_msg,
)
from msg_adapters.grid import (
    OCCUPANCY,
    OccupancyData,
    occupancy_from_body_map,
    occupancy_from_msg,
    occupancy_to_msg,
)
from msg_adapters.joints import joint_state_from_msg, joint_state_to_msg
from msg_adapters.load import load_from_msg, load_to_msg
from msg_adapters.markers import MarkerScene, markers_from_msg, markers_to_msg, wall_segments
from msg_adapters.paths import (
    Endpoint,
    PlanRequest,
    body_path_from_msg,
    body_path_to_msg,
    chart_path_from_msg,
    chart_path_to_msg,
    plan_request_from_msg,
    plan_request_to_msg,
)
from msg_adapters.stamps import (
    duration_from_seconds,
    seconds_from_duration,
    seconds_from_time,
    time_from_seconds,
)
from msg_adapters.status import status_from_msg, status_to_msg
from msg_adapters.trajectory import trajectory_from_msg, trajectory_to_msg

NAN, INF = math.nan, math.inf


# ----------------------------------------------------------------- stamps
@pytest.mark.parametrize("t", [0.0, 1e-9, 0.5, 1.25, 3.999999999, 12345.678])
def test_times_and_durations_round_trip(t):
    assert seconds_from_time(time_from_seconds(t)) == pytest.approx(t, abs=1e-9)
    d = duration_from_seconds(t)
    assert 0 <= d.nanosec < 1_000_000_000
    assert seconds_from_duration(d) == pytest.approx(t, abs=1e-9)


@pytest.mark.parametrize("t", [-1.0, NAN, INF])
def test_bad_times_are_refused(t):
    with pytest.raises(InputError):
        time_from_seconds(t)
    with pytest.raises(InputError):
        duration_from_seconds(t)


# ----------------------------------------------------------------- stance
def test_contacts_round_trip_with_and_without_forces():
    plain = [Contact("limb1", (0.0, 0.1, 0.0)), Contact("limb2", (0.304, 0.25, 0.0))]
    msg = contacts_to_msg(plain)
    assert isinstance(msg, MultiDOFJointState) and msg.header.frame_id == "world"
    assert list(msg.joint_names) == ["limb1", "limb2"] and len(msg.wrench) == 0
    assert contacts_from_msg(msg) == plain
    forced = [Contact("limb1", (0.0, 0.1, 0.0), (10.0, 5.0, 0.0)),
              Contact("limb3", (0.304, 0.2, 0.0), (-10.0, 30.0, 0.0))]
    msg = contacts_to_msg(forced)
    assert len(msg.wrench) == 2 and msg.wrench[1].force.z == 30.0  # planar y is world z
    assert contacts_from_msg(msg) == forced
    mixed = [forced[0], plain[1]]  # not every force known: none is sent
    assert all(c.force is None for c in contacts_from_msg(contacts_to_msg(mixed)))
    empty = MultiDOFJointState()
    assert contacts_from_msg(empty) == []  # an empty frame means world


def test_malformed_stance_messages_are_refused():
    msg = contacts_to_msg([Contact("limb1", (0.0, 0.0, 0.0)), Contact("limb2", (0.3, 0.0, 0.0))])
    msg.transforms.pop()
    with pytest.raises(InputError, match="names 2 limbs but gives 1 contact points"):
        contacts_from_msg(msg)
    msg = contacts_to_msg([Contact("limb1", (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
                           Contact("limb2", (0.3, 0.0, 0.0), (1.0, 0.0, 0.0))])
    msg.wrench.pop()
    with pytest.raises(InputError, match="1 wrenches for 2 limbs"):
        contacts_from_msg(msg)
    msg.header.frame_id = "map"
    with pytest.raises(InputError, match="frame 'map'"):
        contacts_from_msg(msg)


# ----------------------------------------------------------------- load
def test_load_round_trip_and_out_of_plane_noise_ignored():
    assert load_from_msg(load_to_msg((1.5, -37.81, 0.25))) == (1.5, -37.81, 0.25)
    msg = load_to_msg((0.0, -10.0, 0.0))
    assert isinstance(msg, WrenchStamped) and msg.header.frame_id == "world"
    msg.wrench.force.y = 0.4  # within force_tolerance (0.5 N); world y leaves the plane
    msg.wrench.torque.x = 0.03  # within moment_tolerance (0.05 N m)
    assert load_from_msg(msg) == (0.0, -10.0, 0.0)
    msg.header.frame_id = ""
    assert load_from_msg(msg) == (0.0, -10.0, 0.0)


@pytest.mark.parametrize("field, value", [("force.x", NAN), ("force.y", INF), ("force.z", NAN),
                                          ("torque.x", -INF), ("torque.z", NAN)])
def test_non_finite_loads_are_refused(field, value):
    msg = load_to_msg((0.0, -10.0, 0.0))
    part, comp = field.split(".")
    setattr(getattr(msg.wrench, part), comp, value)
    with pytest.raises(InputError, match="non-finite"):
        load_from_msg(msg)


def test_a_load_in_another_frame_is_refused():
    msg = load_to_msg((0.0, -10.0, 0.0))
    msg.header.frame_id = "base_link"
    with pytest.raises(InputError, match="frame 'base_link'"):
        load_from_msg(msg)


# ----------------------------------------------------------------- joint states
def test_joint_states_round_trip():
    r = JointReading(("limb1_knee", "limb1_limb2_body", "limb2_knee"), (1.0, -2.0, 0.5))
    msg = joint_state_to_msg(r)
    assert isinstance(msg, JointState) and list(msg.name) == list(r.names)
    assert joint_state_from_msg(msg) == r
    q = JointReading(("q1", "q2"), (0.1, 0.2), "stance/limb1-limb2")
    msg = joint_state_to_msg(q)
    assert msg.header.frame_id == "stance/limb1-limb2"
    assert joint_state_from_msg(msg) == q


@pytest.mark.parametrize("names, positions, message", [
    (["a", "b"], [0.0], "positions"), (["a"], [NAN], "non-finite"),
    (["a", "b"], [0.0, INF], "non-finite"), (["a", "a"], [0.0, 0.0], "twice"),
])
def test_bad_joint_states_are_refused(names, positions, message):
    msg = JointState()
    msg.name, msg.position = names, positions
    with pytest.raises(InputError, match=message):
        joint_state_from_msg(msg)


# ----------------------------------------------------------------- paths and requests
def two_chart_path() -> ChartPath:
    a, b = "stance/limb1-limb2", "stance/limb3-limb2"
    return ChartPath((Waypoint((0.1, 1.2), (0.15, 0.1), chart=a, t=0.0),
                      Waypoint((0.2, 1.1), (0.16, 0.1), chart=a, t=0.4),
                      Waypoint((-0.5, 2.0), (0.16, 0.1), chart=b, t=1.4),
                      Waypoint((-0.4, 2.1), (0.17, 0.12), chart=b, t=1.9)))


def test_chart_paths_round_trip_with_a_transfer():
    p = two_chart_path()
    msg = chart_path_to_msg(p)
    assert isinstance(msg, Path) and msg.header.frame_id == "stance/limb1-limb2"
    assert [ps.header.frame_id for ps in msg.poses] == [pt.chart for pt in p.points]
    for ps, pt in zip(msg.poses, p.points):
        o = ps.pose.orientation
        assert (o.x, o.y, o.z, o.w) == (0.0, 0.0, 0.0, 1.0)
        assert (ps.pose.position.x, ps.pose.position.y) == pt.q
        assert seconds_from_time(ps.header.stamp) == pytest.approx(pt.t, abs=1e-9)
    back = chart_path_from_msg(msg)
    assert [(x.chart, x.q) for x in back.points] == [(x.chart, x.q) for x in p.points]
    assert [x.t for x in back.points] == pytest.approx([x.t for x in p.points], abs=1e-9)
    assert back.transfers() == [1]
    assert chart_path_from_msg(chart_path_to_msg(ChartPath(()))).points == ()


def test_a_pose_outside_any_chart_is_refused():
    msg = chart_path_to_msg(two_chart_path())
    msg.poses[2].header.frame_id = "world"
    with pytest.raises(InputError, match="pose 2 in frame 'world'"):
        chart_path_from_msg(msg)


def test_body_paths_round_trip_in_world():
    p = two_chart_path()
    msg = body_path_to_msg(p)
    assert msg.header.frame_id == "world"
    assert all(ps.header.frame_id == "world" for ps in msg.poses)
    xy, t = body_path_from_msg(msg)
    assert xy.tolist() == [list(pt.body) for pt in p.points]
    assert t == pytest.approx([pt.t for pt in p.points], abs=1e-9)
    msg.poses[0].header.frame_id = "map"
    with pytest.raises(InputError, match="frame 'map'"):
        body_path_from_msg(msg)


@pytest.mark.parametrize("request_", [
    PlanRequest(None, Endpoint("world", 0.15, 0.2)),
    PlanRequest(Endpoint("world", 0.2, 0.15), Endpoint("world", 0.15, 0.2), 0.01),
    PlanRequest(Endpoint("stance/limb1-limb2", 0.1, 1.2), Endpoint("stance/limb1-limb2", -1, 2)),
])
def test_plan_requests_round_trip(request_):
    msg = plan_request_to_msg(request_)
    assert isinstance(msg, GetPlan.Request)
    back = plan_request_from_msg(msg)
    assert back.start == request_.start and back.goal == request_.goal
    assert back.tolerance == pytest.approx(request_.tolerance)  # float32 on the wire
    if request_.start is None:
        assert msg.start.header.frame_id == ""
    assert back.goal.is_world == (request_.goal.frame == "world")


@pytest.mark.parametrize("edit, message", [
    (lambda r: setattr(r.goal.header, "frame_id", "map"), "unknown frame 'map'"),
    (lambda r: setattr(r.goal.header, "frame_id", ""), "unknown frame ''"),
    (lambda r: setattr(r.goal.header, "frame_id", "stance/limb1"), "unknown frame"),
    (lambda r: setattr(r.goal.pose.position, "x", NAN), "goal has a non-finite"),
    (lambda r: setattr(r.goal.pose.position, "z", INF), "goal has a non-finite"),
    (lambda r: (setattr(r.start.header, "frame_id", "world"),
                setattr(r.start.pose.position, "y", -INF)), "start has a non-finite"),
    (lambda r: setattr(r.start.header, "frame_id", "odom"), "start in unknown frame 'odom'"),
    (lambda r: setattr(r, "tolerance", -0.5), "tolerance"),
    (lambda r: setattr(r, "tolerance", NAN), "tolerance"),
])
def test_bad_plan_requests_are_refused(edit, message):
    req = plan_request_to_msg(PlanRequest(None, Endpoint("world", 0.15, 0.2)))
    edit(req)
    with pytest.raises(InputError, match=message):
        plan_request_from_msg(req)


def test_endpoint_charts():
    assert Endpoint("stance/limb3-limb1", 0, 0).chart == ("limb3", "limb1")
    assert Endpoint("world", 0, 0).chart is None and Endpoint("world", 0, 0).is_world


# ----------------------------------------------------------------- trajectory
# (the controller's rules over these messages: test_trajectory_rules.py)
def segment(n=4, start=0.0):
    vel = np.ones((n, 3))
    vel[0] = vel[-1] = 0.0
    return TrajectorySegment("stance/limb1-limb2", ("limb1_knee", "limb1_limb2_body",
                                                     "limb2_knee"), start,
                             np.linspace(0.0, 1.5, n), np.arange(3 * n, dtype=float).reshape(n, 3),
                             -np.arange(3 * n, dtype=float).reshape(n, 3), vel)


def test_trajectories_round_trip():
    s = segment()
    msg = trajectory_to_msg(s, stamp=12.5, effort=True)
    assert isinstance(msg, JointTrajectory) and msg.header.frame_id == s.chart
    assert seconds_from_time(msg.header.stamp) == pytest.approx(12.5)
    assert all(len(p.positions) == len(p.velocities) == len(p.effort) == 3 for p in msg.points)
    b = trajectory_from_msg(msg)
    assert b.chart == s.chart and b.joint_names == s.joint_names and b.start == 12.5
    assert b.times == pytest.approx(s.times, abs=1e-9)
    assert b.positions.tolist() == s.positions.tolist()
    assert b.velocities.tolist() == s.velocities.tolist()
    assert b.efforts.tolist() == s.efforts.tolist()
    assert trajectory_from_msg(trajectory_to_msg(s)).start == 0.0  # zero stamp: start now


def test_trajectories_carry_no_effort_unless_asked():
    msg = trajectory_to_msg(segment())
    assert all(len(p.effort) == 0 and len(p.velocities) == 3 for p in msg.points)
    assert np.isnan(trajectory_from_msg(msg).efforts).all()
    nan_effort = replace(segment(), efforts=np.full((4, 3), NAN))
    assert all(not p.effort for p in trajectory_to_msg(nan_effort).points)
    with pytest.raises(InputError, match="non-finite"):
        trajectory_to_msg(nan_effort, effort=True)
    no_vel = replace(segment(), velocities=None)
    msg = trajectory_to_msg(no_vel)
    assert all(not p.velocities for p in msg.points)
    assert trajectory_from_msg(msg).velocities is None


def test_bad_trajectories_are_refused_both_ways():
    s = segment()
    bad_time = replace(s, times=np.array([0.0, 0.5, 0.5, 1.0]))
    with pytest.raises(InputError, match="strictly increasing"):
        trajectory_to_msg(bad_time)
    same_ns = replace(s, times=np.array([0.0, 0.5, 0.5 + 1e-10, 1.0]))  # equal on the wire
    with pytest.raises(InputError, match="strictly increasing"):
        trajectory_to_msg(same_ns)
    with pytest.raises(InputError, match="non-finite"):
        trajectory_to_msg(replace(s, positions=np.full_like(s.positions, NAN)))
    with pytest.raises(InputError, match="non-finite"):
        trajectory_to_msg(replace(s, velocities=np.full_like(s.positions, INF)))
    moving = s.velocities.copy()
    moving[-1, 1] = 1e-3
    with pytest.raises(InputError, match="does not end at rest"):
        trajectory_to_msg(replace(s, velocities=moving))
    with pytest.raises(InputError, match="one value per joint"):
        trajectory_to_msg(replace(s, positions=s.positions[:, :2]))
    with pytest.raises(InputError, match="no joints or no points"):
        trajectory_to_msg(replace(s, joint_names=()))
    msg = trajectory_to_msg(s)
    msg.points[1].positions = [0.0, 1.0]
    with pytest.raises(InputError, match="point 1"):
        trajectory_from_msg(msg)
    msg = trajectory_to_msg(s)
    msg.points[2].velocities = [0.0]
    with pytest.raises(InputError, match="point 2"):
        trajectory_from_msg(msg)
    msg = trajectory_to_msg(s)
    msg.points[2].time_from_start = msg.points[1].time_from_start
    with pytest.raises(InputError, match="strictly increasing"):
        trajectory_from_msg(msg)
    msg = trajectory_to_msg(s)
    msg.points[0].positions = [NAN, 0.0, 0.0]
    with pytest.raises(InputError, match="non-finite"):
        trajectory_from_msg(msg)
    msg = trajectory_to_msg(s)
    msg.points[1].velocities = [0.0, NAN, 0.0]
    with pytest.raises(InputError, match="non-finite"):
        trajectory_from_msg(msg)
    empty = JointTrajectory()
    with pytest.raises(InputError, match="no joints or no points"):
        trajectory_from_msg(empty)
    msg = JointTrajectory()
    msg.joint_names = ["a"]
    msg.points = [JointTrajectoryPoint(positions=[0.0])]
    assert trajectory_from_msg(msg).positions.tolist() == [[0.0]]


# ----------------------------------------------------------------- occupancy grid
@pytest.fixture(scope="module")
def table1_map():
    fw = build_force_workspace(PlanarClimber(ClimberParams.from_name("table1")), depth=6)
    return fw, body_map(fw, 0.01, "down", y_offset=0.3)


def test_occupancy_values_follow_the_body_map_categories(table1_map):
    fw, bm = table1_map
    g = occupancy_from_body_map(bm)
    assert g.data.shape == bm.category.shape and g.resolution == 0.01
    assert np.all(g.data[bm.category == FREE] == 0)
    assert np.all(g.data[bm.category == OBSTACLE] == 100)
    assert np.all(g.data[bm.category == OUT_OF_REACH] == 100)
    assert np.all(g.data[bm.category == UNRESOLVED] == -1)
    # solid walls (the default world): cells where a knee or the body is in a wall
    assert np.any(bm.category == GEOMETRIC), "test premise: the walls are solid"
    assert np.all(g.data[bm.category == GEOMETRIC] == 100)
    assert g.origin == pytest.approx((bm.x[0] - 0.005, bm.y[0] - 0.005))
    # cell centres in world: feasible ones are feasible configurations by the library
    i, j = np.nonzero(g.data == 0)
    x, y = g.origin[0] + (j + 0.5) * g.resolution, g.origin[1] + (i + 0.5) * g.resolution
    q = fw.model.ik_body(np.stack([x, y - 0.3], axis=-1))
    assert len(q) > 50 and margin.feasible(fw.model, q).all()
    assert g.value_at(float(x[0]), float(y[0])) == 0
    assert g.value_at(10.0, 10.0) is None


def test_every_category_has_its_occupancy_value():
    assert sorted(OCCUPANCY) == list(range(len(CATEGORY_NAMES)))
    assert {c: OCCUPANCY[c] for c in (FREE, UNRESOLVED)} == {FREE: 0, UNRESOLVED: -1}
    assert all(OCCUPANCY[c] == 100 for c in (OBSTACLE, OUT_OF_REACH, JOINT_RANGE, GEOMETRIC))
    # joint-range cells too: a FW with joint limits
    p = replace(ClimberParams.from_name("table1"), joint_min=(-1.0, -3.0, -3.0),
                joint_max=(1.0, 3.0, 3.0))
    bm = body_map(build_force_workspace(PlanarClimber(p), depth=5), 0.01, "down")
    g = occupancy_from_body_map(bm)
    assert np.any(bm.category == JOINT_RANGE), "test premise: joint ranges bind somewhere"
    assert np.all(g.data[bm.category == JOINT_RANGE] == 100)


def test_occupancy_grids_round_trip(table1_map):
    g = occupancy_from_body_map(table1_map[1])
    msg = occupancy_to_msg(g)
    assert isinstance(msg, OccupancyGrid) and msg.header.frame_id == "world"
    assert (msg.info.height, msg.info.width) == g.data.shape
    o = msg.info.origin.orientation  # upright in world's x-z plane: +90 degrees about x
    assert (o.x, o.y, o.z, o.w) == pytest.approx((math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)))
    # row-major from the lower-left cell, x fastest
    assert list(msg.data[: g.data.shape[1]]) == g.data[0].tolist()
    back = occupancy_from_msg(msg)
    assert np.array_equal(back.data, g.data) and back.origin == pytest.approx(g.origin)
    assert back.resolution == pytest.approx(g.resolution)
    small = OccupancyData(0.5, (1.0, 2.0), np.array([[0, 100, -1]], dtype=np.int8))
    assert occupancy_from_msg(occupancy_to_msg(small)).data.tolist() == [[0, 100, -1]]


def test_an_occupancy_grid_of_the_wrong_size_is_refused(table1_map):
    msg = occupancy_to_msg(occupancy_from_body_map(table1_map[1]))
    msg.info.width += 1
    with pytest.raises(InputError, match="carries"):
        occupancy_from_msg(msg)


# ----------------------------------------------------------------- markers
def test_markers_round_trip():
    scene = MarkerScene(cells={FREE: np.array([[0.1, 0.0], [0.11, 0.0]]),
                               OBSTACLE: np.array([[0.05, 0.05]])},
                        cell_size=0.01, path=np.array([[0.1, 0.0], [0.12, 0.01], [0.13, 0.03]]),
                        transfers=np.array([[0.12, 0.01]]),
                        robot=np.array([[0, 0], [0.1, 0.1], [0.15, 0.1], [0.2, 0.1], [0.3, 0.0]]))
    msg = markers_to_msg(scene)
    assert isinstance(msg, MarkerArray)
    assert msg.markers[0].action == Marker.DELETEALL
    assert all(m.header.frame_id == "world" for m in msg.markers)
    kinds = {(m.ns, m.id): m.type for m in msg.markers[1:]}
    assert kinds == {("cells", FREE): Marker.CUBE_LIST, ("cells", OBSTACLE): Marker.CUBE_LIST,
                     ("path", 0): Marker.LINE_STRIP, ("transfers", 0): Marker.SPHERE_LIST,
                     ("robot", 0): Marker.LINE_STRIP}
    colours = {m.id: (m.color.r, m.color.g, m.color.b) for m in msg.markers if m.ns == "cells"}
    assert colours[FREE] != colours[OBSTACLE]
    back = markers_from_msg(msg)
    assert sorted(back.cells) == sorted([FREE, OBSTACLE]) and back.cell_size == pytest.approx(0.01)
    for k in scene.cells:
        assert back.cells[k].tolist() == scene.cells[k].tolist()
    assert back.path.tolist() == scene.path.tolist()
    assert back.transfers.tolist() == scene.transfers.tolist()
    assert back.robot.tolist() == scene.robot.tolist()
    update = markers_to_msg(MarkerScene(path=scene.path), clear=False)
    assert [m.ns for m in update.markers] == ["path"]


def test_walls_and_obstacles_are_drawn_in_the_solid_colour_and_round_trip():
    ledge = np.array([[0.11, -0.07], [0.2, -0.07], [0.2, -0.012], [0.11, -0.012]])
    pipe = np.array([[0.05, 0.4], [0.12, 0.42], [0.08, 0.47]])
    walls = wall_segments(0.304, -0.3, 0.6)
    scene = MarkerScene(cells={GEOMETRIC: np.array([[0.01, 0.0]]),
                               JOINT_RANGE: np.array([[0.02, 0.0]])},
                        walls=walls, obstacles=(("ledge", ledge), ("pipe", pipe)))
    msg = markers_to_msg(scene)
    by = {(m.ns, m.id): m for m in msg.markers[1:]}
    assert by[("walls", 0)].type == Marker.LINE_LIST
    assert [by[("obstacles", k)].type for k in (0, 1)] == [Marker.LINE_STRIP] * 2
    assert [by[("obstacles", k)].text for k in (0, 1)] == ["ledge", "pipe"]
    solid = palette.rgba(palette.SOLID)[:3]
    for key in (("walls", 0), ("obstacles", 0), ("obstacles", 1)):
        c = by[key].color
        assert (c.r, c.g, c.b) == pytest.approx(solid)
    ring = np.array([[p.x, p.z] for p in by[("obstacles", 0)].points])
    assert np.array_equal(ring[0], ring[-1]) and np.allclose(ring[:-1], ledge)
    assert all(p.y == 0.0 for m in msg.markers for p in m.points)  # world's x-z plane
    # the new categories have their palette colours
    for cat in (GEOMETRIC, JOINT_RANGE):
        c = by[("cells", cat)].color
        assert (c.r, c.g, c.b) == pytest.approx(palette.rgba(palette.CATEGORY_COLOURS[cat])[:3])
    back = markers_from_msg(msg)
    assert np.array_equal(back.walls, walls)
    assert [n for n, _ in back.obstacles] == ["ledge", "pipe"]
    assert np.allclose(back.obstacles[0][1], ledge) and np.allclose(back.obstacles[1][1], pipe)
    assert sorted(back.cells) == sorted([GEOMETRIC, JOINT_RANGE])


# ----------------------------------------------------------------- diagnostics and status
def test_diagnostics_round_trip():
    items = [Diagnostic("fws_planner: force workspace", OK, "ready",
                        {"cache_hits": "3", "last_failure": ""}, "/fws_planner"),
             Diagnostic("other", WARN, "building"), Diagnostic("x", ERROR, "bug")]
    msg = diagnostics_to_msg(items, Header())
    assert isinstance(msg, DiagnosticArray) and len(msg.status) == 3
    assert msg.status[0].values[0].key == "cache_hits"
    assert diagnostics_from_msg(msg) == items


def test_status_lines_round_trip_as_one_line():
    assert status_from_msg(status_to_msg("FW ready")) == "FW ready"
    msg = status_to_msg("two\nlines")
    assert isinstance(msg, String) and "\n" not in msg.data
    assert status_from_msg(msg) == "two lines"

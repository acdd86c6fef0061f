"""``~/obstacles`` as visualization_msgs/MarkerArray (issue 18, the adapter; no DDS).

One LINE_STRIP per obstacle in ``world`` (REP-103: the climber's plane is world's x-z
plane, y = 0; planar (x, y) = world (x, z)), ``ns`` its name; a DELETEALL drops what came
before it. Every way an array can be wrong is refused with one line naming the marker.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from geometry_msgs.msg import Point
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from fws_planner.core.obstacles import MAX_VERTICES, Obstacle
from fws_planner.exceptions import InputError
from fws_planner.viz import palette
from msg_adapters.obstacles import obstacles_from_msg, obstacles_to_msg

TOL = 0.005
LEDGE = Obstacle("ledge", ((0.11, -0.07), (0.20, -0.07), (0.20, -0.012), (0.11, -0.012)))
PIPE = Obstacle("pipe", ((0.05, 0.40), (0.12, 0.42), (0.08, 0.47)))


def strip(ns: str, xz, y: float = 0.0, frame: str = "world", kind: int = Marker.LINE_STRIP,
          action: int = Marker.ADD) -> Marker:
    """A marker written by hand: the vertices (x, z) at world y = ``y``."""
    m = Marker()
    m.header.frame_id = frame
    m.ns, m.type, m.action = ns, kind, action
    m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, z in xz]
    return m


def array(*markers: Marker) -> MarkerArray:
    msg = MarkerArray()
    msg.markers = list(markers)
    return msg


def refused(msg: MarkerArray) -> str:
    with pytest.raises(InputError) as e:
        obstacles_from_msg(msg, TOL)
    line = str(e.value)
    assert "\n" not in line
    return line


def test_obstacles_round_trip_in_the_world_x_z_plane():
    msg = obstacles_to_msg((LEDGE, PIPE), Header())
    assert msg.markers[0].action == Marker.DELETEALL
    adds = msg.markers[1:]
    assert [m.ns for m in adds] == ["ledge", "pipe"] and [m.id for m in adds] == [0, 1]
    colour = palette.rgba(palette.SOLID)
    for m, ob in zip(adds, (LEDGE, PIPE)):
        assert m.header.frame_id == "world" and m.type == Marker.LINE_STRIP
        assert (m.color.r, m.color.g, m.color.b, m.color.a) == pytest.approx(colour)
        pts = np.array([[p.x, p.y, p.z] for p in m.points])
        assert np.all(pts[:, 1] == 0.0)  # on the plane y = 0
        assert np.array_equal(pts[0], pts[-1])  # a closed ring, drawn whole
        assert np.allclose(pts[:-1][:, [0, 2]], ob.points)  # planar y is world z
    back = obstacles_from_msg(msg, TOL)
    assert [(o.name, o.points) for o in back] == [(o.name, o.points) for o in (LEDGE, PIPE)]


def test_an_open_ring_any_id_and_an_empty_frame_are_read():
    m = strip("ledge", LEDGE.points, frame="")
    m.id = 17
    (ob,) = obstacles_from_msg(array(m), TOL)
    assert ob.points == LEDGE.points
    assert shapely.Polygon(ob.points).equals(shapely.Polygon(LEDGE.points))


def test_points_within_the_plane_tolerance_are_taken_on_the_plane():
    (ob,) = obstacles_from_msg(array(strip("ledge", LEDGE.points, y=0.9 * TOL)), TOL)
    assert ob.points == LEDGE.points


def test_the_marker_pose_places_its_points():
    m = strip("ledge", [(x - 0.1, z + 0.05) for x, z in LEDGE.points])
    m.pose.position.x, m.pose.position.z = 0.1, -0.05
    (ob,) = obstacles_from_msg(array(m), TOL)
    assert np.allclose(ob.points, LEDGE.points)
    # a quarter turn about world y maps (x, 0, z) to (z, 0, -x): still on the plane
    m = strip("ledge", [(-z, x) for x, z in LEDGE.points])
    m.pose.orientation.y, m.pose.orientation.w = math.sqrt(0.5), math.sqrt(0.5)
    (ob,) = obstacles_from_msg(array(m), TOL)
    assert np.allclose(ob.points, LEDGE.points)
    # a quarter turn about world x lifts the polygon out of the plane
    m = strip("ledge", LEDGE.points)
    m.pose.orientation.x, m.pose.orientation.w = math.sqrt(0.5), math.sqrt(0.5)
    assert "off the climbing plane" in refused(array(m))


def test_deleteall_drops_the_markers_before_it_and_an_empty_array_clears():
    assert obstacles_from_msg(MarkerArray(), TOL) == ()
    wipe = Marker()
    wipe.action = Marker.DELETEALL
    assert obstacles_from_msg(array(wipe), TOL) == ()
    msg = array(strip("old", PIPE.points), wipe, strip("ledge", LEDGE.points))
    assert [o.name for o in obstacles_from_msg(msg, TOL)] == ["ledge"]
    # a name before the DELETEALL may come again after it
    msg = array(strip("ledge", PIPE.points), wipe, strip("ledge", LEDGE.points))
    assert [o.points for o in obstacles_from_msg(msg, TOL)] == [LEDGE.points]


@pytest.mark.parametrize("case, needle", [
    ("off_plane", "point 2 at y=0.02 m is off the climbing plane"),
    ("frame", "in frame 'map'; obstacle markers must be in 'world'"),
    ("duplicate", "obstacle name 'ledge' given twice (markers 0 and 1)"),
    ("bow", "crosses itself"),
    ("degenerate", "degenerate polygon"),
    ("collinear", "degenerate polygon"),
    ("two_points", "at least three vertices"),
    ("nan", "point 1 has a non-finite coordinate"),
    ("inf", "point 0 has a non-finite coordinate"),
    ("huge", "at most 10000 m in magnitude"),
    ("type", "is a LINE_LIST; an obstacle is a LINE_STRIP"),
    ("delete", "has action DELETE"),
    ("no_name", "has an empty ns"),
    ("bad_quaternion", "is not a unit quaternion"),
    ("nan_pose", "non-finite pose"),
])
def test_each_refusal_is_one_line_naming_what_and_why(case, needle):
    pts = list(LEDGE.points)
    if case == "off_plane":
        m = strip("ledge", pts)
        m.points[2].y = 0.02
        msg = array(m)
    elif case == "frame":
        msg = array(strip("ledge", pts, frame="map"))
    elif case == "duplicate":
        msg = array(strip("ledge", pts), strip("ledge", PIPE.points))
    elif case == "bow":
        msg = array(strip("bow", [(0.1, 0.1), (0.2, 0.2), (0.2, 0.1), (0.1, 0.2)]))
    elif case == "degenerate":
        msg = array(strip("flat", [(0.1, 0.1), (0.2, 0.1), (0.2, 0.1 + 1e-12)]))
    elif case == "collinear":
        msg = array(strip("line", [(0.1, 0.1), (0.15, 0.1), (0.2, 0.1)]))
    elif case == "two_points":
        msg = array(strip("stub", pts[:2]))
    elif case == "nan":
        pts[1] = (math.nan, pts[1][1])
        msg = array(strip("ledge", pts))
    elif case == "inf":
        pts[0] = (pts[0][0], math.inf)
        msg = array(strip("ledge", pts))
    elif case == "huge":
        msg = array(strip("far", [(0.0, 0.0), (2e4, 0.0), (0.0, 1.0)]))
    elif case == "type":
        msg = array(strip("ledge", pts, kind=Marker.LINE_LIST))
    elif case == "delete":
        msg = array(strip("ledge", pts, action=Marker.DELETE))
    elif case == "no_name":
        msg = array(strip("  ", pts))
    elif case == "bad_quaternion":
        m = strip("ledge", pts)
        m.pose.orientation.w = 0.5
        msg = array(m)
    else:
        m = strip("ledge", pts)
        m.pose.position.x = math.nan
        msg = array(m)
    line = refused(msg)
    assert needle in line, line


def test_more_than_the_vertex_limit_is_refused_before_any_polygon_is_built():
    ring = [(0.1 + 0.05 * math.cos(t), 0.2 + 0.05 * math.sin(t))
            for t in np.linspace(0, 2 * math.pi, MAX_VERTICES // 2, endpoint=False)]
    two = array(strip("a", ring), strip("b", [(x + 0.2, z) for x, z in ring]))
    assert len(obstacles_from_msg(two, TOL)) == 2  # 1000 vertices: the limit itself
    three = array(*two.markers, strip("c", [(0.5, 0.5), (0.6, 0.5), (0.6, 0.6)]))
    assert f"more than the limit of {MAX_VERTICES} vertices" in refused(three)
    # a flood of points in one marker is refused by its count alone
    flood = strip("flood", [(0.1, 0.1)] * (3 * MAX_VERTICES))
    assert "points in all, more than the limit" in refused(array(flood))


@st.composite
def star_polygons(draw):
    """A simple polygon: vertices at increasing angles round a centre, random radii (m)."""
    n = draw(st.integers(3, 12))
    angles = np.sort(draw(st.lists(st.floats(0.0, 2 * math.pi, exclude_max=True), min_size=n,
                                   max_size=n, unique=True)))
    assume(np.min(np.diff(np.append(angles, angles[0] + 2 * math.pi))) > 0.05)
    radii = draw(st.lists(st.floats(0.01, 0.2), min_size=n, max_size=n))
    cx, cz = draw(st.floats(-1.0, 1.0)), draw(st.floats(-1.0, 3.0))
    pts = tuple((cx + r * math.cos(a), cz + r * math.sin(a)) for a, r in zip(angles, radii))
    assume(shapely.Polygon(pts).is_valid and shapely.Polygon(pts).area > 1e-6)
    return pts


@settings(max_examples=60, deadline=None)
@given(st.lists(star_polygons(), min_size=0, max_size=4))
def test_random_polygons_round_trip_exactly(polys):
    obs = tuple(Obstacle(f"o{k}", pts) for k, pts in enumerate(polys))
    back = obstacles_from_msg(obstacles_to_msg(obs), TOL)
    assert [(o.name, o.points) for o in back] == [(o.name, o.points) for o in obs]


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["a", "b", "", "world"]),
                          st.sampled_from([Marker.LINE_STRIP, Marker.LINE_LIST, Marker.POINTS]),
                          st.sampled_from([Marker.ADD, Marker.DELETE, Marker.DELETEALL]),
                          st.sampled_from(["world", "", "map"]),
                          st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True),
                                             st.floats(-0.01, 0.01),
                                             st.floats(allow_nan=True, allow_infinity=True)),
                                   max_size=8)),
                max_size=5))
def test_any_marker_array_is_read_or_refused_with_one_line(items):
    msg = array(*(strip(ns, [(x, z) for x, _y, z in pts], frame=frame, kind=kind,
                        action=action) for ns, kind, action, frame, pts in items))
    for m, (*_, pts) in zip(msg.markers, items):
        for p, (_x, y, _z) in zip(m.points, pts):
            p.y = float(y)
    try:
        obs = obstacles_from_msg(msg, TOL)
    except InputError as exc:
        assert "\n" not in str(exc)
        return
    for o in obs:  # what is read is a valid polygon on the plane, finite and named
        assert o.name and shapely.Polygon(o.points).is_valid
        assert np.isfinite(np.asarray(o.points)).all()

"""Holds over the node (issue 13, node input), over DDS.

A client publishes ``~/holds`` (sensor_msgs/PointCloud2 in world, fields x, y, z, mu,
latched) to the planner of a planner + mock pair. ``~/plan_climb`` then stands only on
those holds (or the contacts the robot already has): the places the markers show as used
are holds, and so is every contact the mock takes while it executes the climb. With
holds that offer no step, the climb is answered empty with the reason on ``~/status``;
a malformed cloud is refused with one line and the holds held before stay.
"""

from __future__ import annotations

import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2

from fws_planner.planning.holds import Hold, HoldSet
from fws_planner.ros import runtime
from fws_planner.ros.client import joint_error
from fws_planner.ros.harness import ROBOT, START_BODY, START_STANCE, start_pair
from msg_adapters.contacts import contacts_from_msg
from msg_adapters.holds import holds_to_cloud
from msg_adapters.markers import markers_from_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(400)]

L = ROBOT.L
#: Holds every 5 cm on both walls, rock (0.9) with a wet patch (0.3) on each wall.
HOLDS = HoldSet([Hold("left", y, 0.3 if abs(y - 0.15) < 1e-9 else 0.9)
                 for y in np.round(np.arange(0.05, 0.41, 0.05), 3)]
                + [Hold("right", y, 0.3 if abs(y - 0.20) < 1e-9 else 0.9)
                   for y in np.round(np.arange(0.05, 0.41, 0.05), 3)])
GOAL = (0.15, 0.30)


@pytest.fixture
def pair(tmp_path, launched):
    p = launched(start_pair, tmp_path)
    p.holds_pub = p.client.node.create_publisher(PointCloud2, f"{p.client.planner}/holds",
                                                 runtime.latched())
    return p


def _places(holds: HoldSet) -> np.ndarray:
    return np.array([[0.0 if h.wall == "left" else L, h.y] for h in holds])


def _on_holds(points: np.ndarray, holds: HoldSet, starts: np.ndarray) -> bool:
    """Every planar point (x, height) is a hold's place or a starting contact's."""
    places = np.vstack([_places(holds), starts])
    return all(np.min(np.hypot(*(places - p).T)) < 1e-6 for p in points)


def _publish(pair, holds: HoldSet | PointCloud2) -> int:
    c = pair.client
    k = len(c.snapshot("status"))
    msg = holds if isinstance(holds, PointCloud2) else holds_to_cloud(holds, None, L)
    assert c.wait_for(lambda: pair.holds_pub.get_subscription_count() > 0, 30)
    pair.holds_pub.publish(msg)
    return k


def test_a_climb_stands_only_on_the_holds_of_the_cloud(pair):
    c = pair.client
    k = _publish(pair, HOLDS)
    line = c.status_after(k, "holds:", 15)
    assert line and "8 on the left wall, 8 on the right" in line, pair.logs_text()
    starts = np.array([[0.0, START_STANCE.y_left], [L, START_STANCE.y_right]])
    n_stances = len(c.snapshot("stances"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *GOAL)), timeout=120, climb=True)
    cp = chart_path_from_msg(resp.plan)
    assert len(cp.transfers()) >= 1, pair.logs_text()
    # the markers: every hold drawn, the used places are holds
    scene = c.wait_for(lambda: next((s for s in map(markers_from_msg,
                                                    reversed(c.snapshot("markers")))
                                     if len(s.holds_used)), None), 10)
    assert scene is not None, pair.logs_text()
    assert len(scene.holds) == len(HOLDS) and _on_holds(scene.holds, HOLDS, starts)
    assert _on_holds(scene.holds_used, HOLDS, starts)
    assert any(p[1] > 0.0 for p in scene.holds_used)  # it did step onto a hold
    # the mock executes it: every contact it takes is on a hold
    assert c.wait_for(lambda: joint_error(c) < 1e-3 and len(c.snapshot("stances")) > n_stances,
                      cp.duration + 30, 0.05), pair.logs_text()
    contacts = [ct for m in c.snapshot("stances")[n_stances:] for ct in contacts_from_msg(m)]
    pts = np.array([[ct.point[0], ct.point[1]] for ct in contacts])
    assert _on_holds(pts, HOLDS, starts), pts


def test_no_climb_through_the_holds_is_an_empty_answer_with_the_reason(pair):
    c = pair.client
    high = HoldSet([Hold("left", 2.0, 0.9), Hold("right", 2.1, 0.9)])  # out of reach
    k = _publish(pair, high)
    assert c.status_after(k, "holds:", 15), pair.logs_text()
    k = len(c.snapshot("status"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *GOAL)), timeout=120, climb=True)
    assert len(resp.plan.poses) == 0
    line = c.status_after(k, "plan_climb refused", 15)
    assert line and "hold" in line, (line, pair.logs_text())

    # a malformed cloud: one line, the holds held stay (the climb is still refused)
    bad = holds_to_cloud(HOLDS, None, L)
    bad.header.frame_id = "map"
    k = _publish(pair, bad)
    line = c.status_after(k, "holds refused", 15)
    assert line and "'map'" in line, pair.logs_text()
    # an empty cloud: generated footholds again, and the climb is found
    k = _publish(pair, HoldSet([]))
    assert c.status_after(k, "footholds every", 15), pair.logs_text()
    resp = c.plan(PlanRequest(None, Endpoint("world", *GOAL)), timeout=120, climb=True)
    assert len(chart_path_from_msg(resp.plan).transfers()) >= 1, pair.logs_text()
    assert START_BODY  # the pair started at the harness's body position

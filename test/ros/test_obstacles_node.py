"""Obstacles over the node (issue 18, the robot in its world), over DDS.

A client publishes ``~/obstacles`` (visualization_msgs/MarkerArray in world, one
LINE_STRIP per obstacle, latched) to the planner of a planner + mock pair, its links
capsules of ``robot.link_radius`` = 5 mm between solid walls (the default). The ledge
lies below the knees, where the margin path between the mock's start body and the demo
goal dips without it (checked with the library: the test is not vacuous). Every plan the
node then sends keeps the chain C_L, J1, X2, J3, C_R clear of the ledge by more than the
link radius, and its knees and body in the gap, at every waypoint and at points between:
checked here with shapely on the model's points, not with the code under test. A
malformed array is refused with one status line and the ledge stays in force: the plan
back is clear of it too.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from visualization_msgs.msg import MarkerArray

from fws_planner.core.angles import wrapped_difference
from fws_planner.core.obstacles import Obstacle
from fws_planner.planning import planner
from fws_planner.ros import runtime
from fws_planner.ros.client import joint_error
from fws_planner.ros.harness import (
    ROBOT,
    START_BODY,
    START_STANCE,
    fw_of,
    model_of,
    start_pair,
)
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.markers import markers_from_msg
from msg_adapters.obstacles import obstacles_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(400)]

L = ROBOT.L
RADIUS = 0.005  # m: robot.link_radius of the planner
LEDGE = Obstacle("ledge", ((0.11, -0.07), (0.20, -0.07), (0.20, -0.012), (0.11, -0.012)))
POLY = shapely.Polygon(LEDGE.points)
BETWEEN = 4  # points checked inside each segment, besides the waypoints


@pytest.fixture
def pair(tmp_path, launched):
    # a FW with the ledge takes a few seconds at depth 8 on a busy machine
    p = launched(start_pair, tmp_path,
                 planner_params={"robot.link_radius": RADIUS, "build_timeout": 60.0})
    p.obstacles_pub = p.client.node.create_publisher(
        MarkerArray, f"{p.client.planner}/obstacles", runtime.latched())
    return p


def _publish(pair, msg: MarkerArray) -> int:
    c = pair.client
    k = len(c.snapshot("status"))
    assert c.wait_for(lambda: pair.obstacles_pub.get_subscription_count() > 0, 30)
    pair.obstacles_pub.publish(msg)
    return k


def _configurations(qs: np.ndarray) -> np.ndarray:
    """The waypoints and BETWEEN points inside each straight segment (rad)."""
    t = np.arange(1, BETWEEN + 1) / (BETWEEN + 1)
    a, d = qs[:-1], wrapped_difference(qs[1:], qs[:-1])
    inner = (a[:, None, :] + t[None, :, None] * d[:, None, :]).reshape(-1, 2)
    return np.vstack([qs, inner])


def chain_clearance(qs: np.ndarray) -> tuple[float, float]:
    """(smallest distance (m) of the chain C_L J1 X2 J3 C_R from the ledge, smallest
    distance of a knee or the body from a wall) over the configurations of a plan in the
    start stance, by shapely on the model's points."""
    model = model_of(START_STANCE, 1)
    J1, X2, J3 = (np.stack(v, axis=-1) for v in model.points(_configurations(qs)))
    assert np.isfinite(J1).all() and np.isfinite(J3).all()
    ledge = min(POLY.distance(shapely.LineString([(0.0, 0.0), j1, x2, j3, (L, 0.0)]))
                for j1, x2, j3 in zip(J1, X2, J3))
    xs = np.concatenate([J1[:, 0], X2[:, 0], J3[:, 0]])
    return float(ledge), float(min(xs.min(), L - xs.max()))


def _library_plan(a, b) -> np.ndarray:
    """The node's plan in the open world (no ledge, no radius), by the library."""
    fw = fw_of(START_STANCE)
    p = planner.plan(fw, planner.resolve_body(fw, a), planner.resolve_body(fw, b),
                     weight="margin", alpha=5.0, spacing=0.05)
    return np.array([w.q for w in p.waypoints])


def _plan_to(pair, goal) -> np.ndarray:
    resp = pair.client.plan(PlanRequest(None, Endpoint("world", *goal)), timeout=120)
    cp = chart_path_from_msg(resp.plan)
    assert len(cp.points) >= 2, pair.logs_text()
    assert {p.chart for p in cp.points} == {START_STANCE.chart}
    return np.array([p.q for p in cp.points])


def test_plans_keep_clear_of_the_obstacles_and_a_bad_array_keeps_them(pair):
    c = pair.client
    for a, b in ((START_BODY, DEMO_GOAL), (DEMO_GOAL, START_BODY)):  # premise: not vacuous
        assert chain_clearance(_library_plan(a, b))[0] == 0.0
    k = _publish(pair, obstacles_to_msg((LEDGE,)))
    line = c.status_after(k, "obstacles: 1 ('ledge')", 30)
    assert line and "in force" in line, pair.logs_text()
    assert c.status_after(k, "FW ready", 60), pair.logs_text()

    qs = _plan_to(pair, DEMO_GOAL)
    ledge, wall = chain_clearance(qs)
    assert ledge > RADIUS and wall >= RADIUS, (ledge, wall)
    # ~/markers: the ledge and the solid walls, in world's x-z plane
    scene = c.wait_for(lambda: next((s for s in map(markers_from_msg,
                                                    reversed(c.snapshot("markers")))
                                     if s.obstacles and len(s.path)), None), 15)
    assert scene is not None and [n for n, _ in scene.obstacles] == ["ledge"]
    assert np.allclose(scene.obstacles[0][1], LEDGE.points)
    assert sorted({round(float(x), 9) for x in scene.walls[:, 0]}) == [0.0, L]
    assert c.wait_for(lambda: joint_error(c) < 1e-3, 60, 0.05), pair.logs_text()

    # a malformed array (a polygon crossing itself): one line, the ledge stays
    bow = obstacles_to_msg((LEDGE,))
    bow.markers[1].points[1], bow.markers[1].points[2] = (bow.markers[1].points[2],
                                                          bow.markers[1].points[1])
    k = _publish(pair, bow)
    line = c.status_after(k, "obstacles refused", 15)
    assert line and "'ledge'" in line and "crosses itself" in line, pair.logs_text()
    qs = _plan_to(pair, START_BODY)  # back: it dips below the knees without the ledge
    ledge, wall = chain_clearance(qs)
    assert ledge > RADIUS and wall >= RADIUS, (ledge, wall)
    assert len([s for s in c.snapshot("status")[k:] if "obstacles" in s]) == 1
    # an obstacle over a contact: refused, the ledge stays
    over = Obstacle("bracket", ((L - 0.02, -0.02), (L + 0.02, -0.02), (L, 0.02)))
    k = _publish(pair, obstacles_to_msg((LEDGE, over)))
    line = c.status_after(k, "obstacles refused", 15)
    assert line and "covers the contact of limb2" in line and "'ledge'" in line, line

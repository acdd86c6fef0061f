"""The robot's world in the planner node (issue 18), in process: the walls' parameters,
``~/obstacles`` taken, refused and cleared, the segments not sent cancelled by a change,
the independent geometric re-check refusing a plan, and the world on ``~/markers``.
(Over DDS: test_obstacles_node.py.)
"""

from __future__ import annotations

import threading
from dataclasses import replace

import numpy as np
import pytest
import shapely
from inproc import start_node, stop_node
from nav_msgs.srv import GetPlan
from rclpy.parameter import Parameter
from visualization_msgs.msg import MarkerArray

import fws_planner.ros.services as services_mod
from fws_planner.core.obstacles import Obstacle, shifted
from fws_planner.planning.holds import Hold, HoldSet
from fws_planner.planning.stance import Contact
from fws_planner.ros.harness import ROBOT, START_BODY
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.holds import holds_to_cloud
from msg_adapters.markers import markers_from_msg
from msg_adapters.obstacles import obstacles_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

L = ROBOT.L
#: Below the knees of the margin path from START_BODY to DEMO_GOAL, which dips there.
LEDGE = Obstacle("ledge", ((0.11, -0.07), (0.20, -0.07), (0.20, -0.012), (0.11, -0.012)))
#: Over the right contact (L, 0).
OVER_CONTACT = Obstacle("bracket", ((L - 0.02, -0.02), (L + 0.02, -0.02), (L, 0.02)))


@pytest.fixture
def node(tmp_path):
    n, ctx = start_node(tmp_path / "cache", depth=6)
    n.lines = n.rec.lines
    yield n
    stop_node(n, ctx)


def stance(node, y_right: float = 0.0):
    node.on_stance(contacts_to_msg([Contact("limb1", (0.0, 0.0, 0.0)),
                                    Contact("limb2", (L, y_right, 0.0))]))
    return node.wait_active(timeout=60)


def plan(node):
    req = plan_request_to_msg(PlanRequest(Endpoint("world", *START_BODY),
                                          Endpoint("world", *DEMO_GOAL)))
    return node.srv_plan(req, GetPlan.Response())


def lines_after(node, k: int, needle: str) -> list[str]:
    return [s for s in node.lines[k:] if needle in s]


def test_the_walls_parameters_are_validated_and_a_change_rebuilds(node):
    first = stance(node)
    assert first.model.params.solid_walls and first.model.params.link_radius == 0.0
    for name, value in (("robot.link_radius", -0.01), ("robot.link_radius", float("nan")),
                        ("robot.link_radius", 0.2),  # 2 r >= L: links do not fit the gap
                        ("robot.solid_walls", "no"), ("robot.limbs_share_plane", 1)):
        k = len(node.lines)
        r = node.set_parameters([Parameter(name, value=value)])[0]
        assert not r.successful and r.reason, (name, value)
        refusals = [s for s in node.lines[k:] if "refused" in s]
        assert len(refusals) <= 1, refusals  # rclpy refuses a wrong type before the node
    assert node.settings.robot == ROBOT
    for name, value in (("robot.link_radius", 0.004), ("robot.limbs_share_plane", True),
                        ("robot.solid_walls", False)):
        assert node.set_parameters([Parameter(name, value=value)])[0].successful, name
    active = node.wait_active(timeout=60)
    p = active.model.params
    assert (p.link_radius, p.limbs_share_plane, p.solid_walls) == (0.004, True, False)
    assert active is not first and any("FW cache invalidated" in s for s in node.lines)
    # limbs in one plane: at the mock's start body both knees are at one point
    k = len(node.lines)
    assert len(plan(node).plan.poses) == 0
    assert lines_after(node, k, "start is infeasible: limb_contact binds there")
    assert node.set_parameters([Parameter("robot.limbs_share_plane", value=False)])[0].successful
    assert len(plan(node).plan.poses) >= 2


def test_obstacles_are_taken_into_the_world_and_the_fw_is_built_with_them(node):
    before = stance(node)
    k = len(node.lines)
    node.on_obstacles(obstacles_to_msg((LEDGE,)))
    line = lines_after(node, k, "obstacles: 1 ('ledge')")
    assert line and "in force" in line[0], node.lines[k:]
    assert node.settings.robot.obstacles == (LEDGE,)
    active = node.wait_active(timeout=60)
    assert active is not before and active.model.params.obstacles == (LEDGE,)
    assert active.model.key() != before.model.key()  # a FW of its own in the cache
    resp = plan(node)
    assert len(resp.plan.poses) >= 2
    # the same set again changes nothing
    k = len(node.lines)
    node.on_obstacles(obstacles_to_msg((LEDGE,)))
    assert lines_after(node, k, "unchanged") and node.wait_active() is active
    # an empty set clears them: the FW of the open world again (from the memory cache)
    node.on_obstacles(MarkerArray())
    assert node.settings.robot.obstacles == ()
    again = node.wait_active(timeout=60)
    assert again.hit and again.model.key() == before.model.key()


def test_obstacles_over_a_contact_or_a_hold_are_refused_and_the_held_ones_stay(node):
    stance(node)
    node.on_obstacles(obstacles_to_msg((LEDGE,)))
    held = node.wait_active(timeout=60)
    k = len(node.lines)
    node.on_obstacles(obstacles_to_msg((LEDGE, OVER_CONTACT)))
    refusals = lines_after(node, k, "refused")
    assert len(refusals) == 1, node.lines[k:]
    assert ("obstacle 'bracket' covers the contact of limb2" in refusals[0]
            and "keeping the obstacles held: 1 ('ledge')" in refusals[0]), refusals
    assert node.settings.robot.obstacles == (LEDGE,) and node.wait_active() is held
    # a malformed array: one line, the obstacles held stay
    bad = obstacles_to_msg((LEDGE,))
    bad.markers[1].header.frame_id = "map"
    k = len(node.lines)
    node.on_obstacles(bad)
    assert len(lines_after(node, k, "obstacles refused")) == 1
    assert node.settings.robot.obstacles == (LEDGE,)
    # within link_radius of a contact counts as covering
    near = Obstacle("near", ((0.01, -0.01), (0.03, -0.01), (0.03, 0.01), (0.01, 0.01)))
    node.on_obstacles(obstacles_to_msg((near,)))
    assert node.settings.robot.obstacles == (near,)  # 1 cm off the left contact: taken
    k = len(node.lines)
    r = node.set_parameters([Parameter("robot.link_radius", value=0.015)])[0]
    assert not r.successful and "covers the contact of limb1" in r.reason
    assert node.settings.robot.link_radius == 0.0
    # holds: a cloud with a hold inside an obstacle is refused, and obstacles over a hold
    node.on_obstacles(obstacles_to_msg((LEDGE,)))
    high = Obstacle("shelf", ((-0.02, 0.28), (0.05, 0.28), (0.05, 0.32), (-0.02, 0.32)))
    holds = HoldSet([Hold("left", 0.3, 0.9), Hold("right", 0.3, 0.9)])
    node.on_holds(holds_to_cloud(holds, None, L))
    assert node._holds is not None and len(node._holds) == 2
    k = len(node.lines)
    node.on_obstacles(obstacles_to_msg((LEDGE, high)))
    assert lines_after(node, k, "obstacle 'shelf' covers hold 0 on the left wall")
    node.on_obstacles(MarkerArray())
    node.on_holds(holds_to_cloud(HoldSet([]), None, L))
    node.on_obstacles(obstacles_to_msg((high,)))
    k = len(node.lines)
    node.on_holds(holds_to_cloud(holds, None, L))
    assert lines_after(node, k, "holds refused") and node._holds is None


def test_a_change_of_the_world_cancels_the_segments_not_sent(node, monkeypatch):
    stance(node)
    fired = []
    monkeypatch.setattr(node, "_send_segment", fired.append)
    for setting in (lambda: node.on_obstacles(obstacles_to_msg((LEDGE,))),
                    lambda: node.set_parameters([Parameter("robot.link_radius",
                                                           value=0.002)])):
        timer = threading.Timer(30.0, node._send_segment, args=("later segment",))
        with node._cv:
            node._segment_timers.append(timer)
        timer.start()
        k = len(node.lines)
        setting()
        assert not timer.is_alive() or timer.finished.is_set()
        assert node._segment_timers == [] and not fired
        assert lines_after(node, k, "1 trajectory segment(s) not sent yet cancelled"), \
            node.lines[k:]


def test_the_geometric_recheck_refuses_a_plan_touching_an_obstacle(node, monkeypatch):
    """The re-check sees an obstacle the FW was not built with (as if the planner had
    missed it): the plan touches it, so it is not sent and is reported as a bug."""
    stance(node)
    sent = []
    monkeypatch.setattr(node.pub_trajectory, "publish", sent.append)
    real = services_mod.reference_params

    def with_ledge(world, st, model):
        return replace(real(world, st, model), obstacles=shifted((LEDGE,), st.y_left))
    monkeypatch.setattr(services_mod, "reference_params", with_ledge)
    resp = plan(node)
    assert len(resp.plan.poses) == 0 and not sent
    bugs = [s for s in node.lines if s.startswith("BUG in plan")]
    assert bugs and "geometric re-check" in bugs[0] and "obstacle 'ledge'" in bugs[0], bugs
    monkeypatch.undo()
    monkeypatch.setattr(node.pub_trajectory, "publish", sent.append)
    assert len(plan(node).plan.poses) >= 2 and len(sent) == 1


def test_the_markers_show_the_walls_and_the_obstacles(node, monkeypatch):
    stance(node)
    got = []
    monkeypatch.setattr(node.pub_markers, "publish", got.append)
    node.on_obstacles(obstacles_to_msg((LEDGE,)))
    active = node.wait_active(timeout=60)
    assert active.model.params.obstacles == (LEDGE,)

    def drawn():  # the builder thread publishes them once the FW is served
        return next((sc for sc in map(markers_from_msg, reversed(got)) if sc.obstacles), None)
    for _ in range(1200):
        if drawn() is not None:
            break
        threading.Event().wait(0.05)
    scene = drawn()
    assert scene is not None and [n for n, _ in scene.obstacles] == ["ledge"]
    assert np.allclose(scene.obstacles[0][1], LEDGE.points)
    xs = sorted({float(x) for x in scene.walls[:, 0]})
    assert xs == pytest.approx([0.0, L]) and scene.walls[:, 1].min() < -0.07
    # every plan's path markers come with them
    got.clear()
    assert len(plan(node).plan.poses) >= 2
    scene = markers_from_msg(got[-1])
    assert len(scene.path) >= 2 and [n for n, _ in scene.obstacles] == ["ledge"]
    poly = shapely.Polygon(LEDGE.points)
    assert all(poly.distance(shapely.Point(p)) > 0 for p in scene.path)


def test_a_climb_keeps_clear_of_an_obstacle_its_first_stance_cannot_reach(node, monkeypatch):
    """The bump on the left wall is beyond the first stance's reach (its FW does not have
    it), but the climb passes it: every stance of the climb, and the re-check, must see it
    in its own frame."""
    stance(node)
    bump = Obstacle("bump", ((0.0, 0.42), (0.07, 0.44), (0.07, 0.50), (0.0, 0.52)))
    node.on_obstacles(obstacles_to_msg((bump,)))
    assert node.wait_active(timeout=60).model.params.obstacles == ()  # premise
    got = []
    real = services_mod.climb_path

    def recording(*args, **kwargs):
        got.append(real(*args, **kwargs))
        return got[-1]
    monkeypatch.setattr(services_mod, "climb_path", recording)
    req = plan_request_to_msg(PlanRequest(Endpoint("world", *START_BODY),
                                          Endpoint("world", 0.15, 0.6)))
    resp = node.srv_plan_climb(req, GetPlan.Response())
    assert len(resp.plan.poses) >= 2, node.lines[-3:]
    assert not [s for s in node.lines if s.startswith("BUG")]
    (cp, parts), = got
    poly = shapely.Polygon(bump.points)
    tops = []
    for (first, last), (st, model) in zip(cp.segments(), parts):
        qs = np.array([p.q for p in cp.points[first:last + 1]])
        J1, X2, J3 = (np.stack(v, axis=-1) + [0.0, st.y_left] for v in model.points(qs))
        for j1, x2, j3 in zip(J1, X2, J3):  # in world, by shapely
            chain = shapely.LineString([(0.0, st.y_left), j1, x2, j3, (L, st.y_right)])
            assert poly.distance(chain) > 0, (st, j1, x2, j3)
        tops.append(float(np.max(np.concatenate([J1[:, 1], X2[:, 1], J3[:, 1]]))))
    assert max(tops) > 0.42  # the climb does pass the bump's heights

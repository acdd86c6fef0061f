"""The node in a REP-103 world, over real DDS (loopback, private domain; issue 11, item 2).

``world`` is z up and the climber lives in its x-z plane. The mock climber stands 0.4 m up
the walls and publishes its stance through the adapters; the test talks to the node with
raw messages written field by field (not through the adapters), so a swapped axis in an
adapter cannot hide behind its own inverse:

* a goal (x, 0, z) is planned to, from the mock's joint state; the body path and the
  markers are in the plane y = 0 at (x, z) of the plan's body positions;
* the OccupancyGrid stands upright in x-z: its cell centres, turned by the origin's
  quaternion, lie in y = 0, and each body position of the plan (on the map's sheet) falls
  in a free cell whose centre is within half a cell of it;
* a stance, load, goal or start off the plane is refused with one line on ``~/status``, and
  the node keeps serving.
"""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Vector3, WrenchStamped
from nav_msgs.srv import GetPlan
from sensor_msgs.msg import MultiDOFJointState

from fws_planner.core import margin
from fws_planner.planning.stance import Stance
from fws_planner.ros.client import wait_until_idle
from fws_planner.ros.harness import ROBOT, fw_of, input_publishers, model_of, start_pair
from fws_planner.ros.processes import leftover_processes
from fws_planner.ros.worker import sheet_grids, sheet_of
from msg_adapters.grid import UPRIGHT
from msg_adapters.paths import chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

L = ROBOT.L
Y0 = 0.4  # the mock's contacts, both walls (m up world's z)
STANCE = Stance("limb1", "limb2", Y0, Y0)
START = (0.20, 0.15 + Y0)
GOAL = (0.15, 0.20 + Y0)
PLANNER_PARAMS = {"body_speed": 0.3, "joint_speed": 3.0, "diagnostics_period": 0.5}
MOCK_PARAMS = {"stance.y_left": Y0, "stance.y_right": Y0, "start_body": list(START)}


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    p = start_pair(tmp_path_factory.mktemp("world_frame"), PLANNER_PARAMS, MOCK_PARAMS)
    pubs = input_publishers(p.client)
    p.pub_stance, p.pub_load = pubs["stance"], pubs["load"]
    yield p
    p.stop()
    assert not leftover_processes(p.pids)


def raw_request(goal: tuple[float, float, float], start: tuple[float, float, float] | None = None
                ) -> GetPlan.Request:
    """A GetPlan request to the world point ``goal`` (and from ``start``; None: from the
    current joint state), written field by field."""
    req = GetPlan.Request()
    req.goal.header.frame_id = "world"
    req.goal.pose.position.x, req.goal.pose.position.y, req.goal.pose.position.z = goal
    if start is not None:
        req.start.header.frame_id = "world"
        req.start.pose.position.x, req.start.pose.position.y, req.start.pose.position.z = start
    return req


def raw_stance(points: list[tuple[str, tuple[float, float, float]]]) -> MultiDOFJointState:
    msg = MultiDOFJointState()
    msg.header.frame_id = "world"
    msg.joint_names = [n for n, _ in points]
    for _, (x, y, z) in points:
        msg.transforms.append(Transform(translation=Vector3(x=x, y=y, z=z)))
    return msg


def raw_load(force: tuple[float, float, float], torque=(0.0, 0.0, 0.0)) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = "world"
    msg.wrench.force = Vector3(x=force[0], y=force[1], z=force[2])
    msg.wrench.torque = Vector3(x=torque[0], y=torque[1], z=torque[2])
    return msg


def rotate(quat, v: np.ndarray) -> np.ndarray:
    """Vectors v (..., 3) turned by the unit quaternion (x, y, z, w)."""
    u, w = np.array(quat[:3]), quat[3]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def planned(pair, goal=(GOAL[0], 0.0, GOAL[1])):
    c = pair.client
    if c.snapshot("trajectories"):
        wait_until_idle(c, 30)
    resp = c.plan(raw_request(goal), timeout=30)
    cp = chart_path_from_msg(resp.plan)
    assert len(cp) >= 2, pair.logs_text()
    return cp


def test_the_mock_publishes_its_contacts_in_the_x_z_plane(pair):
    msg = pair.client.wait_for(lambda: pair.client.snapshot("stance"), 10)
    assert msg is not None, pair.logs_text()
    pts = sorted((t.translation.x, t.translation.y, t.translation.z) for t in msg.transforms)
    assert msg.header.frame_id == "world" and list(msg.joint_names) == ["limb1", "limb2"]
    assert pts == [(0.0, 0.0, Y0), (L, 0.0, Y0)]


def test_a_raw_goal_in_x_z_is_planned_to(pair):
    c = pair.client
    cp = planned(pair)
    model = model_of(STANCE)
    qs = np.array([p.q for p in cp.points])
    assert {p.chart for p in cp.points} == {STANCE.chart}
    assert margin.feasible(model, qs).all()
    bodies = model.body_position(qs) + [0.0, Y0]  # planar, in world's x and z
    assert bodies[0] == pytest.approx(START, abs=2e-3)  # from the mock's joint state
    assert bodies[-1] == pytest.approx(GOAL, abs=1e-6)

    def path_is_in():
        bp = c.snapshot("body_path")
        return bp if bp is not None and len(bp.poses) == len(cp) else None
    bp = c.wait_for(path_is_in, 10)
    assert bp is not None and bp.header.frame_id == "world"
    xyz = np.array([[ps.pose.position.x, ps.pose.position.y, ps.pose.position.z]
                    for ps in bp.poses])
    assert np.all(xyz[:, 1] == 0.0)
    assert xyz[:, [0, 2]] == pytest.approx(bodies, abs=1e-9)

    def path_markers():
        for arr in reversed(c.snapshot("markers")):
            for m in arr.markers:
                if m.ns == "path" and len(m.points) == len(cp):
                    return m
        return None
    m = c.wait_for(path_markers, 10)
    assert m is not None and m.header.frame_id == "world"
    pts = np.array([[p.x, p.y, p.z] for p in m.points])
    assert np.all(pts[:, 1] == 0.0) and pts[:, [0, 2]] == pytest.approx(bodies, abs=1e-9)


def test_the_map_stands_upright_where_the_plan_is(pair):
    cp = planned(pair, (0.24, 0.0, 0.13 + Y0))
    grid = pair.client.get_map().map
    info = grid.info
    quat = (info.origin.orientation.x, info.origin.orientation.y, info.origin.orientation.z,
            info.origin.orientation.w)
    origin = np.array([info.origin.position.x, info.origin.position.y, info.origin.position.z])
    assert grid.header.frame_id == "world" and quat == pytest.approx(UPRIGHT)
    res, w, h = info.resolution, info.width, info.height
    data = np.array(grid.data, dtype=np.int8).reshape(h, w)
    want = sheet_grids(fw_of(STANCE), 0.005, y_offset=Y0)["elbow_down"]
    assert np.array_equal(data, want.data)
    # every cell centre, turned and moved into world: on the plane, x and z spanning the
    # disc the left limb reaches from its contact (0, 0, Y0)
    i, j = np.mgrid[0:h, 0:w]
    local = np.stack([(j + 0.5) * res, (i + 0.5) * res, 0.0 * j], axis=-1).reshape(-1, 3)
    centres = rotate(quat, local) + origin
    assert np.abs(centres[:, 1]).max() < 1e-12
    reach = ROBOT.a + ROBOT.b
    assert centres[:, 0].min() == pytest.approx(-reach, abs=res)
    assert centres[:, 2].min() == pytest.approx(Y0 - reach, abs=res)
    assert centres[:, 2].max() == pytest.approx(Y0 + reach, abs=res)
    # the plan's body positions: in a free cell whose centre is within half a cell
    model = model_of(STANCE)
    qs = np.array([p.q for p in cp.points])
    on_sheet = np.array([sheet_of(q) == "elbow_down" for q in qs])
    assert on_sheet.mean() > 0.5, "test premise: the plan is mostly on the map's sheet"
    b = model.body_position(qs[on_sheet]) + [0.0, Y0]
    world = np.stack([b[:, 0], 0.0 * b[:, 0], b[:, 1]], axis=-1)
    near = np.argmin(((world[:, None, :] - centres[None, :, :]) ** 2).sum(-1), axis=1)
    assert np.abs(world - centres[near]).max() <= 0.5 * res + 1e-9
    assert np.all(data.reshape(-1)[near] == 0)


OFF_PLANE = {
    "stance": (lambda p: p.pub_stance.publish(raw_stance([("limb1", (0.0, 0.05, Y0)),
                                                           ("limb2", (L, 0.0, Y0))])),
               "stance refused: contact of limb1 at y=0.05 m is off the climbing plane, "
               "world's x-z plane (plane_tolerance 0.005 m)"),
    "stance_heights_in_y": (lambda p: p.pub_stance.publish(raw_stance([("limb1", (0.0, Y0, 0.0)),
                                                                       ("limb2", (L, Y0, 0.0))])),
                            "contact of limb1 at y=0.4 m is off the climbing plane"),
    "load_force_y": (lambda p: p.pub_load.publish(raw_load((0.0, -ROBOT.W, 0.0))),
                     "load force y = -37.81 N is off the climbing plane, world's x-z plane"),
    "load_torque_z": (lambda p: p.pub_load.publish(raw_load((0.0, 0.0, -ROBOT.W),
                                                            (0.0, 0.0, 1.0))),
                      "load torque about x, z (0, 1) N m is off the climbing plane"),
    "goal": (lambda p: p.client.plan(raw_request((0.15, 0.2, Y0))),
             "goal at y=0.2 m is off the climbing plane, world's x-z plane (plane_tolerance"),
    "start": (lambda p: p.client.plan(raw_request((GOAL[0], 0.0, GOAL[1]),
                                                  (START[0], -0.01, START[1]))),
              "start at y=-0.01 m is off the climbing plane"),
}


@pytest.mark.parametrize("case", sorted(OFF_PLANE))
def test_off_plane_inputs_are_refused_on_status(pair, case):
    send, line = OFF_PLANE[case]
    c = pair.client
    if c.snapshot("trajectories"):
        wait_until_idle(c, 30)
    k = len(c.snapshot("status"))
    send(pair)
    got = c.status_after(k, line, timeout=15)
    assert got, f"no status with {line!r}; got {c.snapshot('status')[k:]}"
    assert "BUG" not in got and "\n" not in got
    assert pair.planner.alive()
    cp = planned(pair)  # still serves, on the mock's stance and load
    assert {p.chart for p in cp.points} == {STANCE.chart}

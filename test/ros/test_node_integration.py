"""The planner node and the mock climber end to end over real DDS (loopback, private domain).

Part 1 runs ``python -m fws_planner.node`` and ``python -m fws_planner.mock_climber`` once
for the module and talks to them from a client node in this process: answers are checked
against the library, every bad input is sent, the mock executes a single-stance plan and
a climb, and both shut down cleanly without leaving processes. The tests of part 1 run in
file order and share the two processes.

The in-process tests (stale builds, waiting requests, the build timeout, re-verification,
parameters, the right limb's pose, the shipped configuration) are test_node_inproc.py.
"""

from __future__ import annotations

import itertools
import os
import signal

import numpy as np
import psutil
import pytest
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from fws_planner.core import margin
from fws_planner.core.angles import wrapped_difference
from fws_planner.core.bodyspace import FREE, body_map
from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import planner
from fws_planner.planning.stance import (
    Stance,
    joint_angles,
    pose_from_joint_angles,
)
from fws_planner.ros.client import joint_error, wait_until_idle
from fws_planner.ros.harness import (
    INF,
    NAN,
    NODE_DEPTH,
    ROBOT,
    START_BODY,
    START_STANCE,
    input_publishers,
    joint_msg,
    load_msg,
    model_of,
    stance_msg,
    stance_of,
    start_pair,
)
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.processes import leftover_processes
from fws_planner.ros.settings import ROBOT_DEFAULTS
from fws_planner.ros.worker import sheet_maps
from msg_adapters.grid import occupancy_from_body_map, occupancy_from_msg
from msg_adapters.paths import (
    Endpoint,
    PlanRequest,
    body_path_from_msg,
    chart_path_from_msg,
    plan_request_to_msg,
)
from msg_adapters.trajectory import trajectory_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]

#: Faster execution than the defaults, so the mock finishes quickly.
PLANNER_PARAMS = {"body_speed": 0.3, "joint_speed": 3.0, "transfer_duration": 0.2,
                  "diagnostics_period": 0.5}
CHART = START_STANCE.chart
L = ROBOT.L
_FWS: dict = {}


def library_fw(stance: Stance, pose: int = 1, depth: int = NODE_DEPTH):
    key = (stance.h, pose, depth)
    if key not in _FWS:
        _FWS[key] = build_force_workspace(model_of(stance, pose), depth=depth)
    return _FWS[key]


# ================================================================= part 1: two processes
@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    logs = tmp_path_factory.mktemp("ros_pair")
    p = start_pair(logs, PLANNER_PARAMS)
    pubs = input_publishers(p.client)
    p.pub_stance, p.pub_load, p.pub_joints = (pubs[k] for k in ("stance", "load", "joint_states"))
    p.set_params = p.client.node.create_client(SetParameters, "/fws_planner/set_parameters")
    yield p
    p.stop()
    assert not leftover_processes(p.pids)


def current_stance(pair) -> Stance:
    return stance_of(pair.client.snapshot("stance"))


def current_q(pair, stance: Stance | None = None) -> tuple[np.ndarray, object]:
    """The mock's configuration (from its joint states) and the model of its stance."""
    stance = stance or current_stance(pair)
    js = pair.client.snapshot("joint_states")
    th = [dict(zip(js.name, js.position))[n] for n in stance.joint_names]
    model = model_of(stance, pose_from_joint_angles(model_of(stance), th) or 1)
    from fws_planner.planning.stance import q_from_joint_angles

    return q_from_joint_angles(model, th, 2e-3), model


def wait_idle(pair, timeout: float = 30.0) -> None:
    """Until the mock has finished the last trajectory it received."""
    c = pair.client
    if c.snapshot("trajectories"):
        wait_until_idle(c, timeout)


def plan_ok(pair, goal=(0.15, 0.20)) -> GetPlan.Response:
    """A plan from the current joint state; asserted non-empty."""
    wait_idle(pair)
    resp = pair.client.plan(PlanRequest(None, Endpoint("world", *goal)), timeout=30)
    assert len(resp.plan.poses) >= 2, pair.logs_text()
    return resp


def test_force_workspace_matches_library(pair):
    c = pair.client
    resp = c.get_map()
    got = occupancy_from_msg(resp.map)
    fw = library_fw(START_STANCE)
    bm = sheet_maps(fw, 0.005, y_offset=START_STANCE.y_left)["elbow_down"]
    want = occupancy_from_body_map(bm)
    assert resp.map.header.frame_id == "world"
    assert got.data.shape == want.data.shape
    assert np.array_equal(got.data, want.data)
    assert got.origin == pytest.approx(want.origin)
    assert set(np.unique(got.data).tolist()) == {-1, 0, 100}
    latched = occupancy_from_msg(c.snapshot("force_workspace"))
    assert np.array_equal(latched.data, want.data)
    # every cell the map calls feasible is feasible by the library at its centre, or a
    # feasible leaf reaches into it (worker.sheet_maps); the centres' own raster agrees
    centres = body_map(fw, 0.005, "down", y_offset=START_STANCE.y_left)
    free = centres.category == FREE
    assert np.all(got.data[free] == 0) and margin.feasible(fw.model, centres.q[free]).all()


def test_plan_to_a_body_goal_matches_library(pair):
    c = pair.client
    wait_idle(pair)
    q_now, model = current_q(pair)
    n_traj = len(c.snapshot("trajectories"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *DEMO_GOAL)))
    cp = chart_path_from_msg(resp.plan)
    assert len(cp) >= 2, pair.logs_text()
    assert {p.chart for p in cp.points} == {CHART} and not cp.transfers()
    for ps in resp.plan.poses:
        o = ps.pose.orientation
        assert (o.x, o.y, o.z, o.w) == (0.0, 0.0, 0.0, 1.0) and ps.pose.position.z == 0.0
    t = np.array([p.t for p in cp.points])
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    qs = np.array([p.q for p in cp.points])
    assert np.all((qs >= -np.pi) & (qs < np.pi))
    assert margin.feasible(model, qs).all()
    assert planner.verify_path(model, np.unwrap(qs, axis=0), 64) > 0
    assert np.max(np.abs(wrapped_difference(qs[0], q_now))) < 2e-3  # from the mock's joint state
    assert model.body_position(qs[-1]) == pytest.approx(DEMO_GOAL, abs=1e-6)

    assert c.wait_for(lambda: len(c.snapshot("trajectories")) > n_traj, 10)
    seg = trajectory_from_msg(c.snapshot("trajectories")[-1])
    assert seg.chart == CHART and seg.joint_names == START_STANCE.joint_names
    assert seg.start == 0.0 and np.all(np.diff(seg.times) > 0)
    assert np.max(np.abs(wrapped_difference(seg.positions, joint_angles(model, qs)))) < 1e-9
    # positions and velocities, no effort (trajectory_effort false: test_trajectories.py)
    assert np.isnan(seg.efforts).all() and seg.velocities is not None
    assert not seg.velocities[0].any() and not seg.velocities[-1].any()
    assert seg.times == pytest.approx(t)

    def body_path_matches():
        bp = c.snapshot("body_path")
        return bp is not None and len(bp.poses) == len(cp)
    assert c.wait_for(body_path_matches, 10)
    xy, tt = body_path_from_msg(c.snapshot("body_path"))
    assert xy == pytest.approx(model.body_position(qs), abs=1e-9)
    assert tt == pytest.approx(t)
    scene = c.snapshot("markers")
    assert scene and any(m.ns == "path" and len(m.points) == len(cp)
                         for arr in scene for m in arr.markers)


def test_mock_reaches_the_goal(pair):
    c = pair.client
    resp = plan_ok(pair, START_BODY)  # back to the start
    cp = chart_path_from_msg(resp.plan)
    assert c.wait_for(lambda: joint_error(c) < 1e-3, cp.duration + 15, 0.05), pair.logs_text()
    q, model = current_q(pair)
    assert np.max(np.abs(wrapped_difference(q, cp.points[-1].q))) < 1e-3
    assert model.body_position(q) == pytest.approx(START_BODY, abs=1e-3)


def test_every_dds_socket_is_on_loopback(pair):
    """After plans and a trajectory have gone over DDS: every UDP socket of the planner, the
    mock and this test's client is bound to 127.0.0.1, and none of them maps a Fast DDS
    shared-memory segment (the profile's only transport is UDP on loopback)."""
    for pid in sorted(pair.pids | {os.getpid()}):
        proc = psutil.Process(pid)
        socks = proc.net_connections(kind="udp")
        assert socks, f"process {pid} has no UDP socket: is DDS running in it?"
        assert {s.laddr.ip for s in socks} == {"127.0.0.1"}, (pid, socks)
        shm = [m.path for m in proc.memory_maps() if "/dev/shm/fastrtps" in m.path]
        assert not shm, (pid, shm)


def test_plan_between_chart_frames(pair):
    wait_idle(pair)
    q_now, model = current_q(pair)
    goal = planner.resolve_body(library_fw(START_STANCE), (0.24, 0.13))
    req = PlanRequest(Endpoint(CHART, *q_now), Endpoint(CHART, *goal))
    cp = chart_path_from_msg(pair.client.plan(req).plan)
    assert len(cp) >= 2
    assert cp.points[0].q == pytest.approx(tuple(q_now), abs=1e-9)
    assert np.max(np.abs(wrapped_difference(cp.points[-1].q, goal))) < 1e-9
    assert margin.feasible(model, np.array([p.q for p in cp.points])).all()


def test_goal_tolerance_and_its_reason(pair):
    c = pair.client
    fw = library_fw(START_STANCE)
    inside_obstacle = (0.05, 0.04)
    q = planner.resolve_body(fw, inside_obstacle)
    assert not margin.feasible(fw.model, q), "test premise: the goal lies in obstacle A"
    wait_idle(pair)
    k = len(c.snapshot("status"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *inside_obstacle)))
    assert len(resp.plan.poses) == 0
    assert c.status_after(k, "goal_infeasible")
    k = len(c.snapshot("status"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *inside_obstacle), tolerance=0.06))
    cp = chart_path_from_msg(resp.plan)
    assert len(cp) >= 2
    end = fw.model.body_position(np.array(cp.points[-1].q))
    assert 0 < np.hypot(*(end - np.array(inside_obstacle))) <= 0.06 + 1e-9
    assert margin.feasible(fw.model, np.array(cp.points[-1].q))
    assert c.status_after(k, "goal adjusted")


def _pub(attr, msg, repeat=False):
    """Publish ``msg``; with ``repeat``, again every 0.2 s until the node says something
    (a bad joint state competes with the mock's own stream, whose newest samples win)."""
    def send(pair):
        pub = getattr(pair, attr)
        pub.publish(msg)
        if repeat:
            c = pair.client
            k = len(c.snapshot("status"))
            for _ in range(50):
                if c.wait_for(lambda: len(c.snapshot("status")) > k, 0.2):
                    break
                pub.publish(msg)
    return send


def _plan(goal_frame, x, y, climb=False, tolerance=0.0):
    def send(pair):
        req = plan_request_to_msg(PlanRequest(None, Endpoint("world", 0.15, 0.2)))
        req.goal.header.frame_id = goal_frame
        p = req.goal.pose.position  # a body position in world is (x, 0, z)
        p.x, p.y, p.z = (x, 0.0, y) if goal_frame == "world" else (x, y, 0.0)
        req.tolerance = tolerance
        resp = pair.client.plan(req, climb=climb)
        assert len(resp.plan.poses) == 0  # the failure answer is an empty plan
    return send


LIMB_NAMES = list(START_STANCE.joint_names)
BAD_INPUTS = {
    "stance_one_contact": (_pub("pub_stance", stance_msg([("limb1", (0, 0, 0))])),
                           "at least two contacts"),
    "stance_unknown_limb": (_pub("pub_stance", stance_msg([("limb9", (0, 0, 0)),
                                                           ("limb2", (L, 0, 0))])),
                            "unknown limb 'limb9'"),
    "stance_off_the_walls": (_pub("pub_stance", stance_msg([("limb1", (0.1, 0, 0)),
                                                            ("limb2", (L, 0, 0))])),
                             "on neither wall"),
    "stance_one_wall": (_pub("pub_stance", stance_msg([("limb1", (0, 0, 0)),
                                                       ("limb2", (0, 0.1, 0))])),
                        "all contacts are on the left wall"),
    "stance_nan": (_pub("pub_stance", stance_msg([("limb1", (0, NAN, 0)),
                                                  ("limb2", (L, 0, 0))])), "non-finite"),
    "stance_inf": (_pub("pub_stance", stance_msg([("limb1", (0, 0, 0)),
                                                  ("limb2", (INF, 0, 0))])), "non-finite"),
    "stance_mismatched_arrays": (_pub("pub_stance", stance_msg(
        [("limb1", (0, 0, 0)), ("limb2", (L, 0, 0))], n_transforms=1)), "contact points"),
    "stance_foreign_frame": (_pub("pub_stance", stance_msg(
        [("limb1", (0, 0, 0)), ("limb2", (L, 0, 0))], frame="map")), "frame 'map'"),
    "load_nan": (_pub("pub_load", load_msg(NAN, -37.81)), "non-finite"),
    "load_inf": (_pub("pub_load", load_msg(0.0, -37.81, INF)), "non-finite"),
    "load_foreign_frame": (_pub("pub_load", load_msg(0.0, -37.81, frame="base")),
                           "frame 'base'"),
    "load_everything_infeasible": (_pub("pub_load", load_msg(0.0, -1e5)),
                                   "makes every configuration"),
    "joint_states_nan": (_pub("pub_joints", joint_msg(LIMB_NAMES, [NAN, 0.0, 0.0]), True),
                         "non-finite"),
    "joint_states_inf": (_pub("pub_joints", joint_msg(LIMB_NAMES, [0.0, INF, 0.0]), True),
                         "non-finite"),
    "joint_states_mismatched": (_pub("pub_joints", joint_msg(LIMB_NAMES, [0.0, 0.1]), True),
                                "positions"),
    "goal_unknown_frame": (_plan("map", 0.15, 0.2), "unknown frame 'map'"),
    "goal_empty_frame": (_plan("", 0.15, 0.2), "unknown frame ''"),
    "goal_nan": (_plan("world", NAN, 0.2), "non-finite"),
    "goal_inf": (_plan("world", 0.15, INF), "non-finite"),
    "goal_out_of_reach": (_plan("world", 0.15, 0.9), "out of reach"),
    "goal_chart_of_unknown_limbs": (_plan("stance/limb9-limb2", 0.1, 1.0), "unknown limbs"),
    "goal_chart_of_another_stance": (_plan("stance/limb2-limb1", 0.1, 1.0),
                                     "current stance is"),
    "negative_tolerance": (_plan("world", 0.15, 0.2, tolerance=-1.0), "tolerance"),
    "climb_goal_in_a_chart": (_plan(CHART, 0.1, 1.0, climb=True), "needs a goal in 'world'"),
    "climb_goal_below": (_plan("world", 0.15, -0.1, climb=True), "goes up"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUTS))
def test_bad_input_is_refused_and_the_node_keeps_serving(pair, case):
    send, expected = BAD_INPUTS[case]
    c = pair.client
    wait_idle(pair)
    k = len(c.snapshot("status"))
    send(pair)
    line = c.status_after(k, expected, timeout=15)
    assert line, f"no status containing {expected!r}; got {c.snapshot('status')[k:]}"
    assert "BUG" not in line
    assert pair.planner.alive()
    if case == "load_everything_infeasible":  # the last good load is back, its FW served
        assert c.status_after(k, "FW ready", timeout=15)
    plan_ok(pair)  # still serves, with the last good state


def _set(pair, name, value):
    msg = ParameterMsg(name=name, value=Parameter(name, value=value).get_parameter_value())
    req = SetParameters.Request(parameters=[msg])
    return pair.client.call(pair.set_params, req, 20).results[0]


def test_parameters_are_validated_and_robot_changes_invalidate_the_cache(pair):
    c = pair.client
    for name, value, why in (("robot.W", -1.0, "W"), ("weight", "fastest", "weight"),
                             ("robot.tau_min", [9.0, 9.0, 9.0], "tau_min"),
                             ("depth", 99, "")):
        r = _set(pair, name, value)
        assert not r.successful and why in r.reason, (name, r.reason)
    before = occupancy_from_msg(c.get_map().map).data
    k = len(c.snapshot("status"))
    assert _set(pair, "robot.tau_max", [7.0, 7.0, 7.0]).successful
    assert c.status_after(k, "FW cache invalidated")
    assert c.status_after(k, "FW ready")
    stronger = occupancy_from_msg(c.get_map().map).data
    assert (stronger == 0).sum() > (before == 0).sum()  # more torque, more feasible body space
    k = len(c.snapshot("status"))
    assert _set(pair, "robot.tau_max", ROBOT_DEFAULTS["tau_max"]).successful
    assert c.status_after(k, "FW ready")
    assert np.array_equal(occupancy_from_msg(c.get_map().map).data, before)
    plan_ok(pair)


def test_diagnostics_report_cache_builds_and_failures(pair):
    c = pair.client

    def has_values():
        d = c.snapshot("diagnostics")
        if d is None or not d.status:
            return None
        values = {kv.key: kv.value for kv in d.status[0].values}
        return values if values.get("last_failure") else None
    values = c.wait_for(has_values, 10)
    assert values, c.snapshot("diagnostics")
    for key in ("cache_hits", "cache_misses", "builds", "last_build_seconds", "stale_dropped",
                "fw_cache.disk_hits", "plans_served", "plans_refused", "inputs_refused"):
        assert key in values
    assert int(values["plans_served"]) > 0 and int(values["inputs_refused"]) > 0
    assert values["bugs"] == "0"


def test_plan_climb_is_executed_by_the_mock(pair):
    c = pair.client
    plan_ok(pair, START_BODY)
    wait_idle(pair)
    q0, _model = current_q(pair)
    n_traj = len(c.snapshot("trajectories"))
    n_stances = len(c.snapshot("stances"))
    goal = (0.15, 0.30)
    resp = c.plan(PlanRequest(None, Endpoint("world", *goal)), timeout=90, climb=True)
    cp = chart_path_from_msg(resp.plan)
    assert len(cp.transfers()) >= 1, pair.logs_text()
    charts = cp.charts
    assert charts[0] == CHART
    for a, b in itertools.pairwise(charts):  # one limb stays at each transfer
        assert len(set(parse(a)) & set(parse(b))) == 1
    assert np.max(np.abs(wrapped_difference(cp.points[0].q, q0))) < 2e-3
    # the mock executes it: one trajectory per stance, a published stance per transfer
    assert c.wait_for(lambda: len(c.snapshot("trajectories")) >= n_traj + len(charts), 10)
    segs = [trajectory_from_msg(m) for m in c.snapshot("trajectories")[n_traj:]]
    assert [s.chart for s in segs] == charts
    assert segs[0].start == 0.0 and all(b.start > a.start for a, b in itertools.pairwise(segs[1:]))
    assert c.wait_for(lambda: joint_error(c) < 1e-3 and current_stance(pair).chart == charts[-1],
                      cp.duration + 30, 0.05), pair.logs_text()
    stances = [START_STANCE]
    for m in c.snapshot("stances")[n_stances:]:
        s = stance_of(m)
        if not s.same_as(stances[-1], 1e-9):
            stances.append(s)
    assert [s.chart for s in stances] == charts
    # every segment feasible in its own stance (pose read from its joint angles)
    models = []
    for (first, last), seg, st in zip(cp.segments(), segs, stances):
        pose = pose_from_joint_angles(model_of(st), seg.positions[0])
        model = model_of(st, pose)
        models.append(model)
        qs = np.array([p.q for p in cp.points[first:last + 1]])
        assert margin.feasible(model, qs).all()
        assert planner.verify_path(model, np.unwrap(qs, axis=0), 32) > 0
        assert np.max(np.abs(wrapped_difference(seg.positions, joint_angles(model, qs)))) < 1e-9
    # each transfer: the same body position written in both charts
    for k, i in enumerate(cp.transfers()):
        a = stances[k].to_world(models[k].body_position(np.array(cp.points[i].q)))
        b = stances[k + 1].to_world(models[k + 1].body_position(np.array(cp.points[i + 1].q)))
        assert a == pytest.approx(b, abs=1e-6)
    end = stances[-1].to_world(models[-1].body_position(np.array(cp.points[-1].q)))
    assert end == pytest.approx(goal, abs=1e-6)
    # the node follows the mock into the new stance and serves its FW
    assert c.wait_for(lambda: any(f"FW ready for {charts[-1]}" in s
                                  for s in c.snapshot("status")), 20)


def parse(chart):
    from fws_planner.planning.stance import parse_chart

    return parse_chart(chart)


def test_both_shut_down_cleanly(pair):
    code, seconds = pair.planner.interrupt(signal.SIGINT)
    assert code == 0, pair.logs_text()
    assert seconds < 5.0  # a hang check; the measured time is in benchmarks/bench_node.py
    code, seconds = pair.mock.interrupt(signal.SIGTERM)
    assert code == 0, pair.logs_text()
    assert seconds < 5.0
    assert not leftover_processes(pair.pids)

"""Message storm (issue 7, item 3): 1000 malformed and valid messages over real DDS.

The planner and the mock climber run as ``python -m`` processes (test/ros_support.py:
private domain, loopback profile); a client in this process publishes, in a random order
and within 10 s, malformed and valid messages on all three inputs of the node (``stance``,
``load``, ``joint_states``) and fires ~~/plan and ~/get_force_workspace calls among them
without waiting. The mock goes on publishing its own stance, load and joint states
throughout, so the node's state flips between the storm's valid messages and the robot's.

Afterwards: every service call made during the storm was answered; the node is back on
the mock's stance and answers a plan request exactly as before the storm (same poses) and
one from the mock's joint state, which the mock executes; nothing was a bug; and the
node's resident memory grew by less than :data:`RSS_GROWTH_MB` over the storm (after a
warm-up storm that has already built every FW the storm's valid stances need).
"""

from __future__ import annotations

import math
import os
import random
import threading
import time

import numpy as np
import psutil
import pytest
from geometry_msgs.msg import WrenchStamped
from nav_msgs.srv import GetMap, GetPlan
from ros_support import (
    INF,
    NAN,
    ROBOT,
    START_BODY,
    START_STANCE,
    joint_msg,
    leftover_processes,
    load_msg,
    model_of,
    stance_msg,
    start_pair,
    stop_pair,
)
from sensor_msgs.msg import JointState, MultiDOFJointState

from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import planner
from fws_planner.planning.stance import Stance, q_from_joint_angles, reading_of
from fws_planner.ros.node_demo import DEMO_GOAL, joint_error
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.diagnostics import diagnostics_from_msg
from msg_adapters.grid import occupancy_from_msg
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(300)]

#: Messages in the storm, and the time they are spread over (s; the issue asks <= 10 s).
STORM, STORM_SECONDS = 1000, 6.0
#: Largest growth of the node's resident memory over the storm (MB).
RSS_GROWTH_MB = 30.0
#: The node's memory budget of issue 4 (MB).
RSS_BUDGET_MB = 300.0
L = ROBOT.L
CHART = START_STANCE.chart
#: Valid stances the storm switches the node to (other charts and heights than the mock's).
VARIANTS = [Stance("limb3", "limb2", 0.0, 0.03), Stance("limb1", "limb3", 0.1, 0.05)]
JUNK = ["", "\x00", "limb1\x00", "é" * 300, "limb 1", "LIMB1", "stance/limb1-limb2", "x" * 2000]


def fw_of(stance: Stance):
    return build_force_workspace(model_of(stance), depth=6)


def storm_items(rng: random.Random, n: int) -> list[tuple[str, object, bool]]:
    """``n`` (input, message or request, valid) in a random order; about half malformed."""
    fw = fw_of(START_STANCE)
    good_joints = [joint_state_to_msg(reading_of(START_STANCE, fw.model,
                                                 planner.resolve_body(fw, b)))
                   for b in (START_BODY, DEMO_GOAL, (0.22, 0.16))]
    j = list(START_STANCE.joint_names)

    def r():  # a number from the fuzz tests' menagerie
        return rng.choice([NAN, INF, -INF, 1e300, -1e300, 0.0, rng.uniform(-1, 1)])

    bad_stances = [
        lambda: stance_msg([("limb1", (0, 0, 0))]),
        lambda: stance_msg([]),
        lambda: stance_msg([(rng.choice(JUNK), (0, 0, 0)), ("limb2", (L, 0, 0))]),
        lambda: stance_msg([("limb1", (rng.uniform(0.02, 0.28), 0, 0)), ("limb2", (L, 0, 0))]),
        lambda: stance_msg([("limb1", (0, 0, 0)), ("limb2", (0, 0.1, 0))]),
        lambda: stance_msg([("limb1", (0, rng.choice([NAN, INF, -INF]), 0)),
                            ("limb2", (L, 0, 0))]),
        lambda: stance_msg([("limb1", (0, 0, 0)), ("limb2", (L, 0, 0))], n_transforms=1),
        lambda: stance_msg([("limb1", (0, 0, 0)), ("limb2", (L, 0, 0))],
                           frame=rng.choice(["map", "\x00", "é" * 50])),
        lambda: stance_msg([("limb1", (0, 1e300, 0)), ("limb2", (L, 1e300, 0))]),
        lambda: stance_msg([("limb1", (0, 0, 0)), ("limb2", (L, rng.uniform(0.6, 1e4), 0))]),
        lambda: stance_msg([("limb1", (0, 0, 0.5)), ("limb2", (L, 0, 0))]),
        lambda: stance_msg([(f"limb{k}", (0, 0, 0)) for k in range(2000)]),
    ]
    bad_loads = [
        lambda: load_msg(r(), NAN), lambda: load_msg(0.0, -ROBOT.W, INF),
        lambda: load_msg(0.0, -ROBOT.W, frame=rng.choice(["base", "\x00", "World"])),
        lambda: load_msg(0.0, -1e300),  # well-formed: refused once its FW shows it
    ]
    bad_joints = [
        lambda: joint_msg(j, [NAN, 0.0, 0.0]), lambda: joint_msg(j, [0.0, -INF, 0.0]),
        lambda: joint_msg(j, [0.0, 0.1]), lambda: joint_msg(j + j[:1], [0.1, 0.2, 0.3, 0.4]),
        lambda: joint_msg([rng.choice(JUNK)], [r()]), lambda: joint_msg([], []),
        lambda: joint_msg([f"j{k}" for k in range(3000)], [0.0] * 3000),
        lambda: joint_msg(j, [1e300, r(), 0.0]),  # well-formed, no loop closure: kept, and
    ]                                             # a plan from it is refused
    bad_requests = [
        lambda: _request("world", NAN, 0.2), lambda: _request(rng.choice(JUNK), 0.15, 0.2),
        lambda: _request("world", 0.15, 0.2, tolerance=-1.0),
        lambda: _request("stance/limb9-limb2", 0.1, 1.0),
    ]
    bad_climbs = [lambda: _request("world", 0.15, 1e300), lambda: _request("map", 0.15, 0.4),
                  lambda: _request("world", 0.15, -1.0)]
    good = [
        *(("stance", lambda s=s: contacts_to_msg(list(s.contacts(L)))) for s in VARIANTS),
        ("stance", lambda: contacts_to_msg(list(START_STANCE.contacts(L)))),
        ("load", lambda: load_msg(0.0, -ROBOT.W)), ("load", lambda: load_msg(0.0, -20.0)),
        *(("joint_states", lambda m=m: m) for m in good_joints),
        ("plan", lambda: _request("world", *DEMO_GOAL, start=START_BODY)),
        ("map", GetMap.Request),
    ]
    bad = ([("stance", f) for f in bad_stances] + [("load", f) for f in bad_loads]
           + [("joint_states", f) for f in bad_joints] + [("plan", f) for f in bad_requests]
           + [("climb", f) for f in bad_climbs])
    items = []
    for _ in range(n):
        valid = rng.random() < 0.45
        topic, make = rng.choice(good if valid else bad)
        items.append((topic, make(), valid))
    return items


def _request(frame, x, y, tolerance=0.0, start=None) -> GetPlan.Request:
    req = plan_request_to_msg(PlanRequest(None if start is None else Endpoint("world", *start),
                                          Endpoint("world", 0.15, 0.2), 0.0))
    req.goal.header.frame_id = frame
    req.goal.pose.position.x, req.goal.pose.position.y = x, y
    req.tolerance = tolerance
    return req


class Calls:
    """Service calls fired during the storm, and which of them came back."""

    def __init__(self) -> None:
        self.futures = []
        self.lock = threading.Lock()
        self.answered = 0

    def fire(self, client, request) -> None:
        fut = client.call_async(request)
        fut.add_done_callback(self._done)
        self.futures.append(fut)

    def _done(self, _fut) -> None:
        with self.lock:
            self.answered += 1


def storm(pair, items, seconds: float) -> tuple[float, Calls]:
    """Publish / call ``items`` spread evenly over ``seconds``; the time it took."""
    c = pair.client
    calls = Calls()
    t0 = time.monotonic()
    for k, (topic, msg, _valid) in enumerate(items):
        if topic in ("plan", "climb"):
            calls.fire(c.climb_client if topic == "climb" else c.plan_client, msg)
        elif topic == "map":
            calls.fire(c.map_client, msg)
        else:
            pair.pubs[topic].publish(msg)
        lag = t0 + seconds * (k + 1) / len(items) - time.monotonic()
        if lag > 0:
            time.sleep(lag)
    return time.monotonic() - t0, calls


def rss_mb(pair) -> float:
    proc = psutil.Process(pair.planner.pid)
    return sum(p.memory_info().rss for p in [proc, *proc.children(recursive=True)]) / 2**20


def diagnostics(pair) -> dict[str, str]:
    d = pair.client.snapshot("diagnostics")
    return dict(diagnostics_from_msg(d)[0].values) if d is not None and d.status else {}


def settle(pair, reference_map, timeout: float = 60.0) -> bool:
    """Until the node serves the mock's stance again (its map equals the reference) and
    builds nothing."""
    c = pair.client

    def back():
        try:
            got = occupancy_from_msg(c.get_map(timeout=30).map)
        except TimeoutError:
            return False
        same = got.data.shape == reference_map.data.shape and np.array_equal(
            got.data, reference_map.data) and got.origin == reference_map.origin
        return same and diagnostics(pair).get("building") == "False"
    return bool(c.wait_for(back, timeout, 0.3))


def plan_between(pair, start, goal) -> np.ndarray:
    resp = pair.client.plan(PlanRequest(Endpoint("world", *start), Endpoint("world", *goal)))
    cp = chart_path_from_msg(resp.plan)
    assert cp.points and {p.chart for p in cp.points} == {CHART}, pair.logs_text()
    return np.array([p.q for p in cp.points])


@pytest.fixture
def pair(tmp_path):
    p = start_pair(tmp_path, {"diagnostics_period": 0.5, "body_speed": 0.3, "joint_speed": 3.0})
    try:
        n = p.client.node
        p.pubs = {"stance": n.create_publisher(MultiDOFJointState, "/stance", 10),
                  "load": n.create_publisher(WrenchStamped, "/load", 10),
                  "joint_states": n.create_publisher(JointState, "/joint_states", 10)}
        yield p
    finally:
        stop_pair(p)
        assert not leftover_processes(p.pids)


def test_storm_of_1000_messages_leaves_a_node_that_plans_correctly(pair):
    c = pair.client
    seed = int(os.environ.get("FWS_STORM_SEED", random.SystemRandom().randrange(2**32)))
    rng = random.Random(seed)
    print(f"storm seed {seed} (FWS_STORM_SEED={seed} replays it)")
    reference_map = occupancy_from_msg(c.get_map().map)
    before = plan_between(pair, START_BODY, DEMO_GOAL)
    time.sleep(1.0)  # the client's publishers discovered

    # warm-up: every FW the storm's valid stances need, every lazy buffer
    _dt, warm = storm(pair, storm_items(rng, 200), 1.5)
    assert c.wait_for(lambda: warm.answered == len(warm.futures), 120), pair.logs_text()
    assert settle(pair, reference_map), pair.logs_text()
    rss0 = rss_mb(pair)
    k = len(c.snapshot("status"))

    items = storm_items(rng, STORM)
    seconds, calls = storm(pair, items, STORM_SECONDS)
    print(f"storm: {len(items)} messages ({sum(not v for *_, v in items)} malformed, "
          f"{len(calls.futures)} service calls) in {seconds:.2f} s")
    # every call made during the storm is answered
    assert c.wait_for(lambda: calls.answered == len(calls.futures), 120), (
        f"{calls.answered} of {len(calls.futures)} calls answered\n{pair.logs_text()}")
    assert pair.planner.alive(), pair.logs_text()
    # the node is back on the robot's stance and plans as before
    assert settle(pair, reference_map), pair.logs_text()
    after = plan_between(pair, START_BODY, DEMO_GOAL)
    assert after.shape == before.shape and np.max(np.abs(after - before)) < 1e-12
    rss1 = rss_mb(pair)
    print(f"node RSS {rss0:.1f} MB before the storm, {rss1:.1f} MB after "
          f"(growth {rss1 - rss0:+.1f} MB, bound {RSS_GROWTH_MB} MB)")
    assert rss1 - rss0 < RSS_GROWTH_MB and rss1 < RSS_BUDGET_MB

    # what the node said: refusals, never a bug; the counters agree
    lines = c.snapshot("status")[k:]
    assert lines and not [s for s in lines if "BUG" in s]
    assert any(" refused" in s for s in lines)
    d = c.wait_for(lambda: diagnostics(pair) or None, 5)
    assert d["bugs"] == "0" and int(d["inputs_refused"]) > 0 and int(d["plans_refused"]) > 0

    # ... and it still serves the robot: a plan from the mock's joint state, executed
    c.wait_for(lambda: joint_error(c) < 1e-3, 30, 0.05)
    js = c.snapshot("joint_states")
    th = [dict(zip(js.name, js.position))[n] for n in START_STANCE.joint_names]
    q_now = q_from_joint_angles(model_of(START_STANCE), th, 2e-3)
    n_traj = len(c.snapshot("trajectories"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *START_BODY)))
    cp = chart_path_from_msg(resp.plan)
    assert len(cp) >= 1, pair.logs_text()
    d0 = (np.array(cp.points[0].q) - q_now + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(d0)) < 2e-3
    assert c.wait_for(lambda: len(c.snapshot("trajectories")) > n_traj, 10)
    assert c.wait_for(lambda: joint_error(c) < 1e-3, cp.duration + 15, 0.05), pair.logs_text()

"""Load (issue 7, item 5): 10 clients x 20 ~/plan calls at once on a cached FW, over DDS.

The planner runs alone as a ``python -m`` process (private domain, loopback); the test's
client node (one DDS participant, as few as the loopback profile wants) holds ten GetPlan
clients, each driven by its own thread through 20 calls, all ten released together. Every
request is a different (start, goal) pair of joint coordinates in the stance's chart, so
an answer given to the wrong request would show. Checked: every call answered, and each
answer is its own request's plan - it starts at that request's start, ends at that
request's goal, and equals, pose by pose, the library's plan for that pair on the same FW.

Latency is printed here, not asserted; benchmarks/bench_load.py measures it (p95) with the
same requests and harness (:func:`make_requests`, :func:`hammer`).
"""

from __future__ import annotations

import contextlib
import threading
import time

import numpy as np
import pytest
from nav_msgs.srv import GetMap, GetPlan
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from ros_support import joint_msg, leftover_processes, model_of, ros_arguments, wrapped
from sensor_msgs.msg import JointState, MultiDOFJointState

from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import graph, planner
from fws_planner.planning.stance import Stance
from fws_planner.ros.node import MAX_WAITING, NODE_DEFAULTS
from fws_planner.ros.node_demo import PlannerClient, ros_env, start_process
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.diagnostics import diagnostics_from_msg
from msg_adapters.grid import occupancy_from_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

CLIENTS, CALLS = 10, 20
STANCE = Stance("limb1", "limb2", 0.0, 0.0)
START_BODY = (0.20, 0.15)


# ----------------------------------------------------------------- shared with the benchmark
def make_requests(fw, n: int, seed: int = 7) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``n`` distinct (start q, goal q, the library's plan qs) in ``fw``'s chart: feasible
    leaf centres of the component holding the mock's start, pairs the library can plan."""
    comp = graph.components(fw)
    home = comp[fw.locate(planner.resolve_body(fw, START_BODY)[None])[0]]
    cells = fw.centres[(fw.label == FEASIBLE) & (comp == home)]
    rng = np.random.default_rng(seed)
    out = []
    kw = {"weight": NODE_DEFAULTS["weight"][0], "alpha": NODE_DEFAULTS["alpha"][0],
          "spacing": NODE_DEFAULTS["spacing"][0]}
    while len(out) < n:
        a, b = rng.choice(len(cells), 2, replace=False)
        try:
            want = planner.plan(fw, cells[a], cells[b], **kw)
        except Exception:  # a pair the planner refuses is no use here
            continue
        out.append((cells[a], cells[b], np.array([w.q for w in want.waypoints])))
    return out


def request_of(start, goal, chart: str = STANCE.chart) -> GetPlan.Request:
    return plan_request_to_msg(PlanRequest(Endpoint(chart, *start), Endpoint(chart, *goal)))


def hammer(node: Node, service: str, batches: list[list[GetPlan.Request]],
           timeout: float = 60.0) -> list[list[tuple[GetPlan.Response | None, float]]]:
    """One GetPlan client and thread per batch, released together; each thread calls its
    batch in order. (response or None after ``timeout`` s, round trip s) per request. The
    node's executor must be spinning elsewhere (PlannerClient's thread)."""
    clients = [node.create_client(GetPlan, service) for _ in batches]
    try:
        for c in clients:
            if not c.wait_for_service(timeout_sec=30):
                raise RuntimeError(f"{service} not available")
        gate = threading.Barrier(len(batches))
        results: list[list] = [[] for _ in batches]

        def run(i: int) -> None:
            gate.wait()
            for req in batches[i]:
                done = threading.Event()
                t0 = time.perf_counter()
                fut = clients[i].call_async(req)
                fut.add_done_callback(lambda _f, e=done: e.set())
                ok = done.wait(timeout)
                results[i].append((fut.result() if ok else None, time.perf_counter() - t0))
                if not ok:
                    clients[i].remove_pending_request(fut)
        threads = [threading.Thread(target=run, args=(i,)) for i in range(len(batches))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        return results
    finally:
        for c in clients:
            node.destroy_client(c)


def percentile(values, p: float) -> float:
    v = np.sort(np.asarray(values, dtype=float))
    return float(v[min(len(v) - 1, int(np.ceil(p / 100 * len(v))) - 1)])


# ----------------------------------------------------------------- the test
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(300)]


@contextlib.contextmanager
def running_planner(logs, params=None):
    """The planner alone as a process, and a client; both stopped, nothing left behind."""
    proc = start_process("fws_planner.node", ros_arguments(
        {"cache.directory": str(logs / "cache"), **(params or {})}), ros_env(),
        logs / "planner.log", "planner")
    client = PlannerClient(name="fws_load_client")
    try:
        assert client.wait_for_services(90), proc.log()[-3000:]
        yield proc, client
    finally:
        client.close()
        proc.stop(5.0)
        assert not leftover_processes({proc.pid})


def serve_stance(proc, client, stance: Stance = STANCE):
    """Publish ``stance`` (latched) and wait for its FW; the publisher."""
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = client.node.create_publisher(MultiDOFJointState, "/stance", latched)
    assert client.wait_for(lambda: pub.get_subscription_count() > 0 and any(  # status heard
        s.topic_name == "/fws_planner/status" and s.get_publisher_count() > 0
        for s in client.node.subscriptions), 30)
    k = len(client.snapshot("status"))
    pub.publish(contacts_to_msg(list(stance.contacts(0.304))))
    assert client.status_after(k, f"FW ready for {stance.chart}", 60), proc.log()[-3000:]
    return pub


@pytest.fixture
def planner_alone(tmp_path):
    with running_planner(tmp_path) as pc:
        yield pc


def test_ten_clients_twenty_calls_each_every_answer_its_own(planner_alone):
    proc, client = planner_alone
    serve_stance(proc, client)

    cases = make_requests(build_force_workspace(model_of(STANCE), depth=6), CLIENTS * CALLS)
    assert len({(tuple(s), tuple(g)) for s, g, _ in cases}) == len(cases)  # all different
    batches = [[request_of(s, g) for s, g, _ in cases[i * CALLS:(i + 1) * CALLS]]
               for i in range(CLIENTS)]
    t0 = time.perf_counter()
    results = hammer(client.node, "/fws_planner/plan", batches)
    wall = time.perf_counter() - t0

    assert proc.alive(), proc.log()[-3000:]
    answered = sum(r is not None for batch in results for r, _ in batch)
    assert answered == CLIENTS * CALLS, proc.log()[-3000:]
    for i, batch in enumerate(results):
        for j, (resp, _dt) in enumerate(batch):
            start, goal, want = cases[i * CALLS + j]
            cp = chart_path_from_msg(resp.plan)
            assert cp.points and {p.chart for p in cp.points} == {STANCE.chart}, (i, j)
            got = np.array([p.q for p in cp.points])
            assert np.max(np.abs(wrapped(got[0] - start))) < 1e-9, (i, j)  # its own start
            assert np.max(np.abs(wrapped(got[-1] - goal))) < 1e-9, (i, j)  # its own goal
            assert got.shape == want.shape and np.max(np.abs(wrapped(got - want))) < 1e-9

    def served():  # the node counted them all, from its concurrent service threads
        d = client.snapshot("diagnostics")
        values = dict(diagnostics_from_msg(d)[0].values) if d is not None and d.status else {}
        return values if values.get("plans_served") == str(CLIENTS * CALLS) else None
    values = client.wait_for(served, 10)
    assert values and values["bugs"] == "0" and values["plans_refused"] == "0", \
        client.snapshot("diagnostics")
    rt = [dt for batch in results for _, dt in batch]
    print(f"{CLIENTS} clients x {CALLS} calls: {wall:.2f} s, {len(rt) / wall:.0f} calls/s, "
          f"round trip median {1e3 * np.median(rt):.1f} ms, p95 {1e3 * percentile(rt, 95):.1f} "
          f"ms, max {1e3 * max(rt):.1f} ms")



def test_a_burst_of_requests_during_a_build_is_answered_in_full(tmp_path):
    """60 calls fired during a deep build: each is answered - the new FW's map, or at once
    an empty one with '(busy)' once MAX_WAITING requests wait - and inputs are still heard
    while they wait (a bad joint state is refused before the FW is ready). Before the node
    bounded its waiting requests, they held every executor thread: the inputs starved, and
    the requests beyond DDS's 10-deep queue were never answered."""
    with running_planner(tmp_path, {"depth": 12}) as (proc, client):
        pub = serve_stance(proc, client)
        pub_js = client.node.create_publisher(JointState, "/joint_states", 10)
        assert client.wait_for(lambda: pub_js.get_subscription_count() > 0, 30)
        k = len(client.snapshot("status"))
        pub.publish(contacts_to_msg(list(Stance("limb1", "limb2", 0.0, 0.02).contacts(0.304))))
        assert client.status_after(k, "building FW", 30)
        done, futures = [], []
        for _ in range(60):
            f = client.map_client.call_async(GetMap.Request())
            f.add_done_callback(done.append)
            futures.append(f)
        pub_js.publish(joint_msg(["not_a_joint"], [0.0]))
        assert client.wait_for(lambda: len(done) == len(futures), 90), (
            f"{len(done)} of {len(futures)} answered\n{proc.log()[-3000:]}")
        assert client.status_after(k, "FW ready", 30)  # said after the waiters are woken
        lines = client.snapshot("status")[k:]
        ready = next(i for i, s in enumerate(lines) if "FW ready" in s)
        heard = [i for i, s in enumerate(lines) if "joint_states refused" in s]
        assert heard and heard[0] < ready, lines  # the input was heard during the build
        maps = [occupancy_from_msg(f.result().map) for f in futures]
        served = [m for m in maps if m.data.size]
        busy = [s for s in lines if "get_force_workspace refused (busy)" in s]
        assert len(served) + len(busy) == len(futures), lines
        assert MAX_WAITING - 2 <= len(served) < len(futures)
        assert all(m.origin == served[0].origin and np.array_equal(m.data, served[0].data)
                   for m in served)

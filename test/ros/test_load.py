"""Load (issue 7, item 5): 10 clients x 20 ~/plan calls at once on a cached FW, over DDS.

The planner runs alone as a ``python -m`` process (private domain, loopback); the test's
client node (one DDS participant, as few as the loopback profile wants) holds ten GetPlan
clients, each driven by its own thread through 20 calls, all ten released together. Every
request is a different (start, goal) pair of joint coordinates in the stance's chart, so
an answer given to the wrong request would show. Checked: every call answered, and each
answer is its own request's plan - it starts at that request's start, ends at that
request's goal, and equals, pose by pose, the library's plan for that pair on the same FW.

Latency is printed here, not asserted; benchmarks/bench_load.py measures it (p95) with the
same requests and harness (:func:`fws_planner.ros.harness.make_requests`,
:func:`~fws_planner.ros.harness.hammer`).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from gated_node import start_gated
from nav_msgs.srv import GetMap

from fws_planner.core.angles import wrapped_difference
from fws_planner.planning.stance import Stance
from fws_planner.ros.harness import (
    CALLS,
    CLIENTS,
    START_STANCE,
    fw_of,
    hammer,
    joint_msg,
    make_requests,
    percentile,
    plan_qs,
    request_of,
    serve_stance,
    start_alone,
)
from fws_planner.ros.node import MAX_WAITING
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.grid import occupancy_from_msg
from msg_adapters.paths import chart_path_from_msg

STANCE = START_STANCE
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(300)]


@pytest.fixture
def planner_alone(tmp_path, launched):
    """The planner alone as a process, and a client; both stopped, nothing left behind."""
    return launched(start_alone, tmp_path, client_name="fws_load_client")


def test_ten_clients_twenty_calls_each_every_answer_its_own(planner_alone):
    pair = planner_alone
    proc, client = pair.planner, pair.client
    assert serve_stance(pair, STANCE), proc.log()[-3000:]

    cases = make_requests(fw_of(STANCE), CLIENTS * CALLS)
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
            got = plan_qs(resp)
            assert np.max(np.abs(wrapped_difference(got[0], start))) < 1e-9, (i, j)  # its start
            assert np.max(np.abs(wrapped_difference(got[-1], goal))) < 1e-9, (i, j)  # its goal
            assert got.shape == want.shape and np.max(np.abs(wrapped_difference(got, want))) < 1e-9

    def served():  # the node counted them all, from its concurrent service threads
        values = client.diagnostic_values()
        return values if values.get("plans_served") == str(CLIENTS * CALLS) else None
    values = client.wait_for(served, 10)
    assert values and values["bugs"] == "0" and values["plans_refused"] == "0", \
        client.snapshot("diagnostics")
    rt = [dt for batch in results for _, dt in batch]
    print(f"{CLIENTS} clients x {CALLS} calls: {wall:.2f} s, {len(rt) / wall:.0f} calls/s, "
          f"round trip median {1e3 * np.median(rt):.1f} ms, p95 {1e3 * percentile(rt, 95):.1f} "
          f"ms, max {1e3 * max(rt):.1f} ms")


def test_a_burst_of_requests_during_a_build_is_answered_in_full(tmp_path, launched):
    """60 calls fired during a build: each is answered - the new FW's map, or at once an
    empty one with '(busy)' once MAX_WAITING requests wait - and inputs are still heard
    while they wait (a bad joint state is refused before the FW is ready). Before the node
    bounded its waiting requests, they held every executor thread: the inputs starved, and
    the requests beyond DDS's 10-deep queue were never answered.

    The node is gated_node.py: the build is held at a gate until every call has reached
    the node and the joint state was refused, so "during a build" does not depend on how
    long a build takes (it was a depth-12 build)."""
    pair = launched(start_gated, tmp_path, "before", {"build_timeout": 120.0},
                    client_name="fws_load_client")
    proc, client, gate = pair.planner, pair.client, pair.gate
    gate.open(1)  # the first stance's FW at once
    assert serve_stance(pair, STANCE), proc.log()[-3000:]
    first = occupancy_from_msg(client.get_map().map)
    pub = pair.stance_publisher()
    pub_js = client.publisher("joint_states")
    assert client.wait_for(lambda: pub_js.get_subscription_count() > 0, 30)
    k = len(client.snapshot("status"))
    other = Stance("limb1", "limb2", 0.0, 0.02)
    pub.publish(contacts_to_msg(list(other.contacts(0.304))))
    assert gate.held(2) == other.chart, proc.log()[-3000:]  # its build under way, held
    done, futures, w0 = [], [], gate.waiting()
    for _ in range(60):
        f = client.map_client.call_async(GetMap.Request())
        f.add_done_callback(done.append)
        futures.append(f)
    assert gate.wait_waiting(w0 + len(futures)), (
        f"{gate.waiting() - w0} of {len(futures)} calls reached the node\n{proc.log()[-3000:]}")
    pub_js.publish(joint_msg(["not_a_joint"], [0.0]))
    assert client.status_after(k, "joint_states refused", 30), proc.log()[-3000:]
    gate.open(2)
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
    # every call was at the node while the build was held: exactly MAX_WAITING waited
    assert len(served) == MAX_WAITING, (len(served), lines)
    assert all(m.origin == served[0].origin and np.array_equal(m.data, served[0].data)
               for m in served)
    want = occupancy_from_msg(client.get_map().map)  # the new stance's, as served later
    assert served[0].origin == want.origin and np.array_equal(served[0].data, want.data)
    assert not (first.origin == want.origin and np.array_equal(first.data, want.data))

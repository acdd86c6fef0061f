"""Message storm (issue 7, item 3): 1000 malformed and valid messages over real DDS.

The planner and the mock climber run as ``python -m`` processes
(:func:`fws_planner.ros.harness.start_pair`: private domain, loopback profile); a client in
this process publishes, in a random order and within 10 s, malformed and valid messages on
all three inputs of the node (``stance``, ``load``, ``joint_states``) and fires ~/plan and
~/get_force_workspace calls among them without waiting (the storm of
:mod:`fws_planner.ros.harness`). The mock goes on publishing its own stance, load and joint states
throughout, so the node's state flips between the storm's valid messages and the robot's.

Afterwards: every service call made during the storm was answered; the node is back on
the mock's stance and answers a plan request exactly as before the storm (same poses) and
one from the mock's joint state, which the mock executes; nothing was a bug; and the
node's resident memory grew by less than :data:`RSS_GROWTH_MB` over the storm (after a
warm-up storm of the same size, which builds every FW the storm's valid stances need),
staying under :data:`RSS_BUDGET_MB`. On a loaded machine the allocator's high-water mark
can take a storm or two more: up to :data:`MEASURED_STORMS` storms are measured, and one
of them must grow the node by less than the bound (a leak grows it by every one).
"""

from __future__ import annotations

import os
import random

import numpy as np
import pytest

from fws_planner.core.angles import wrapped_difference
from fws_planner.planning.stance import q_from_joint_angles
from fws_planner.ros.client import joint_error, wait_until_idle
from fws_planner.ros.harness import (
    RSS_BUDGET_MB,
    RSS_GROWTH_MB,
    START_BODY,
    START_STANCE,
    STORM,
    STORM_PLANNER_PARAMS,
    STORM_SECONDS,
    input_publishers,
    model_of,
    rss_mb,
    settle,
    start_pair,
    storm,
    storm_items,
)
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.grid import occupancy_from_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(300)]

CHART = START_STANCE.chart
#: Storms measured at most, after the warm-up, for one that grows the node by less than
#: RSS_GROWTH_MB (one suffices on an idle machine).
MEASURED_STORMS = 3


def plan_between(pair, start, goal) -> np.ndarray:
    resp = pair.client.plan(PlanRequest(Endpoint("world", *start), Endpoint("world", *goal)))
    cp = chart_path_from_msg(resp.plan)
    assert cp.points and {p.chart for p in cp.points} == {CHART}, pair.logs_text()
    return np.array([p.q for p in cp.points])


@pytest.fixture
def pair(tmp_path, launched):
    p = launched(start_pair, tmp_path, STORM_PLANNER_PARAMS)
    p.pubs = input_publishers(p.client)
    return p


def test_storm_of_1000_messages_leaves_a_node_that_plans_correctly(pair):
    c = pair.client
    seed = int(os.environ.get("FWS_STORM_SEED", random.SystemRandom().randrange(2**32)))
    rng = random.Random(seed)
    print(f"storm seed {seed} (FWS_STORM_SEED={seed} replays it)")
    reference_map = occupancy_from_msg(c.get_map().map)
    before = plan_between(pair, START_BODY, DEMO_GOAL)
    # the client's publishers reach the node (discovery), not a fixed sleep
    assert c.wait_for(lambda: all(p.get_subscription_count() > 0 for p in pair.pubs.values()),
                      30), pair.logs_text()

    # warm-up: every FW the storm's valid stances need, every lazy buffer
    _dt, warm = storm(c, pair.pubs, storm_items(rng, STORM), STORM_SECONDS)
    assert c.wait_for(lambda: warm.answered == len(warm.futures), 120), pair.logs_text()
    assert settle(c, reference_map), pair.logs_text()
    k = len(c.snapshot("status"))
    # a leak grows the node by every storm; the allocator's high-water mark, which a loaded
    # machine reaches only after a storm or two more, does not: up to MEASURED_STORMS
    # storms, until one grows the node by less than the bound
    for n in range(1, MEASURED_STORMS + 1):
        rss0 = rss_mb(pair.planner.pid)
        items = storm_items(rng, STORM)
        seconds, calls = storm(c, pair.pubs, items, STORM_SECONDS)
        print(f"storm {n}: {len(items)} messages ({sum(not v for *_, v in items)} malformed, "
              f"{len(calls.futures)} service calls) in {seconds:.2f} s")
        # every call made during the storm is answered
        assert c.wait_for(lambda calls=calls: calls.answered == len(calls.futures), 120), (
            f"{calls.answered} of {len(calls.futures)} calls answered\n{pair.logs_text()}")
        assert pair.planner.alive(), pair.logs_text()
        # the node is back on the robot's stance and plans as before
        assert settle(c, reference_map), pair.logs_text()
        after = plan_between(pair, START_BODY, DEMO_GOAL)
        assert after.shape == before.shape and np.max(np.abs(after - before)) < 1e-12
        rss1 = rss_mb(pair.planner.pid)
        print(f"node RSS {rss0:.1f} MB before storm {n}, {rss1:.1f} MB after "
              f"(growth {rss1 - rss0:+.1f} MB, bound {RSS_GROWTH_MB} MB)")
        assert rss1 < RSS_BUDGET_MB
        if rss1 - rss0 < RSS_GROWTH_MB:
            break
    assert rss1 - rss0 < RSS_GROWTH_MB, f"the node grew by every one of {n} storms"

    # what the node said: refusals, never a bug; the counters agree
    lines = c.snapshot("status")[k:]
    assert lines and not [s for s in lines if "BUG" in s]
    assert any(" refused" in s for s in lines)
    d = c.wait_for(lambda: c.diagnostic_values() or None, 5)
    assert d["bugs"] == "0" and int(d["inputs_refused"]) > 0 and int(d["plans_refused"]) > 0

    # ... and it still serves the robot: a plan from the mock's joint state, executed
    wait_until_idle(c, 30)  # the mock at rest, the node with its joint state
    js = c.snapshot("joint_states")
    th = [dict(zip(js.name, js.position))[n] for n in START_STANCE.joint_names]
    q_now = q_from_joint_angles(model_of(START_STANCE), th, 2e-3)
    n_traj = len(c.snapshot("trajectories"))
    resp = c.plan(PlanRequest(None, Endpoint("world", *START_BODY)))
    cp = chart_path_from_msg(resp.plan)
    assert len(cp) >= 1, pair.logs_text()
    d0 = wrapped_difference(cp.points[0].q, q_now)
    assert np.max(np.abs(d0)) < 2e-3
    assert c.wait_for(lambda: len(c.snapshot("trajectories")) > n_traj, 10)
    assert c.wait_for(lambda: joint_error(c) < 1e-3, cp.duration + 15, 0.05), pair.logs_text()

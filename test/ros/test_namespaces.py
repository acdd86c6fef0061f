"""Namespaced pairs and shutting several processes down at once (issue 11, items 6 and 8).

Two planner + mock pairs run on one domain, moved as a whole by ``-r __ns:=/robot1`` and
``/robot2``. Each plans and its own mock executes the plan; the other pair's robot does
not move; each planner's /diagnostics status carries its full name. Then SIGINT goes to
all four processes at once, and every one exits 0 (rclpy's "context is not valid" used
to escape the spin about once in 20); that is repeated over fresh processes.
"""

from __future__ import annotations

import signal
import subprocess

import numpy as np
import pytest

from fws_planner.ros.client import wait_until_idle
from fws_planner.ros.harness import START_BODY, start_pair
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.processes import private_domain
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(600)]

NAMESPACES = ("/robot1", "/robot2")
#: Longest a process is given to exit after SIGINT (s): a bound on a hang.
HANG = 20.0
#: Rounds of "SIGINT to every process at once" over fresh processes.
ROUNDS = 3


def _pairs(tmp_path, launched, domain):
    pairs = []
    for ns in NAMESPACES:
        logs = tmp_path / ns.strip("/")
        logs.mkdir(parents=True, exist_ok=True)
        pairs.append(launched(start_pair, logs, domain=domain, namespace=ns,
                              client_name=f"client_{ns.strip('/')}"))
    return pairs


def _joints(pair) -> np.ndarray:
    js = pair.client.snapshot("joint_states")
    return np.array(js.position, dtype=float)


def _interrupt_all(pairs) -> dict[str, int | None]:
    procs = [p for pair in pairs for p in (pair.planner, pair.mock)]
    for pair in pairs:
        pair.client.close()
    for p in procs:  # all at once, then wait (one SIGINT each, no second one)
        p.send(signal.SIGINT)
    codes = {}
    for pair in pairs:
        for p in (pair.planner, pair.mock):
            try:
                codes[f"{pair.client.namespace}:{p.name}"] = p.popen.wait(HANG)
            except subprocess.TimeoutExpired:
                codes[f"{pair.client.namespace}:{p.name}"] = None
                p.stop()
    return codes


def test_two_namespaced_pairs_plan_and_execute_independently(tmp_path, launched):
    domain = private_domain()
    pairs = _pairs(tmp_path, launched, domain)
    for pair, ns in zip(pairs, NAMESPACES):
        c = pair.client
        assert c.planner == f"{ns}/fws_planner"
        d = c.wait_for(lambda c=c: c.snapshot("diagnostics"), 10)
        assert d and d.status[0].name == f"{ns}/fws_planner: force workspace"
        assert d.status[0].hardware_id == f"{ns}/fws_planner"
    first, second = pairs
    still = _joints(second)  # start_pair waited for both mocks' joint states
    n = len(first.client.snapshot("trajectories"))
    resp = first.client.plan(PlanRequest(None, Endpoint("world", *DEMO_GOAL)))
    cp = chart_path_from_msg(resp.plan)
    assert len(cp) > 1, first.logs_text()
    assert first.client.wait_for(lambda: len(first.client.snapshot("trajectories")) > n, 10)
    assert wait_until_idle(first.client, 60), first.logs_text()  # robot1's mock executed it
    assert not second.client.snapshot("trajectories")  # robot2 got no trajectory
    assert np.max(np.abs(_joints(second) - still)) < 1e-9  # and did not move
    # the second pair plans and executes its own, back to the start
    resp = second.client.plan(PlanRequest(None, Endpoint("world", *DEMO_GOAL)))
    assert len(chart_path_from_msg(resp.plan)) > 1, second.logs_text()
    assert second.client.wait_for(lambda: second.client.snapshot("trajectories"), 10)
    assert wait_until_idle(second.client, 60), second.logs_text()
    resp = first.client.plan(PlanRequest(None, Endpoint("world", *START_BODY)))
    assert len(chart_path_from_msg(resp.plan)) > 1, first.logs_text()
    codes = _interrupt_all(pairs)
    assert set(codes.values()) == {0}, (codes, [p.logs_text() for p in pairs])


def test_sigint_to_several_processes_at_once_exits_0(tmp_path, launched):
    for k in range(ROUNDS):
        pairs = _pairs(tmp_path / f"round{k}", launched, private_domain())
        codes = _interrupt_all(pairs)
        assert set(codes.values()) == {0}, (k, codes, [p.logs_text() for p in pairs])
        for pair in pairs:
            assert "Traceback" not in pair.planner.log() + pair.mock.log(), pair.logs_text()

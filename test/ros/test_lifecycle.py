"""The planner as a managed node (issue 11, items 5 and 8), over DDS.

With ``autostart`` false the node waits, unconfigured, for a lifecycle manager; a client
drives it through every transition of the standard state machine on ``~/change_state``
and reads ``~/get_state``: configure (outputs and services, no serving), activate (inputs,
a FW, plans), deactivate (requests answered empty with the reason), cleanup (back to
unconfigured, and a second configure + activate serves again), shutdown (finalized). A
transition the current state does not offer is refused and the node lives on. With
``autostart`` true (the default) the node is active by itself. Startup parameters that a
descriptor refuses get the one-line refusal and exit 2 of a bad robot parameter, and
read-only parameters refuse a change.
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from fws_planner.ros.harness import START_BODY, launch, start_pair
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.processes import private_domain, ros_env
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]


def _plan(c):
    resp = c.plan(PlanRequest(Endpoint("world", *START_BODY), Endpoint("world", *DEMO_GOAL)))
    return chart_path_from_msg(resp.plan)


def _serves(pair) -> None:
    c = pair.client
    assert c.wait_for(lambda: c.diagnostic_values().get("lifecycle_state") == "active"
                      and c.diagnostic_values().get("building") == "False", 60), pair.logs_text()
    assert len(_plan(c)) > 1, pair.logs_text()


def _refused_inactive(pair) -> None:
    c = pair.client
    k = len(c.snapshot("status"))
    assert len(_plan(c)) == 0
    line = c.status_after(k, "refused (inactive)")
    assert line and "not active" in line, pair.logs_text()


def test_a_lifecycle_manager_drives_every_transition(tmp_path, launched):
    pair = launched(launch, tmp_path, {"autostart": "false"})
    c = pair.client
    assert c.lifecycle_state() == "unconfigured", pair.logs_text()
    # a transition the state does not offer: refused, the node lives on
    assert not c.change_state("activate")
    assert c.lifecycle_state() == "unconfigured" and pair.planner.alive()

    assert c.change_state("configure"), pair.logs_text()
    assert c.lifecycle_state() == "inactive"
    assert c.wait_for_services(30)
    _refused_inactive(pair)  # services answer, but nothing is served yet

    assert c.change_state("activate"), pair.logs_text()
    assert c.lifecycle_state() == "active"
    _serves(pair)

    assert c.change_state("deactivate")
    assert c.lifecycle_state() == "inactive"
    _refused_inactive(pair)

    assert c.change_state("cleanup")
    assert c.lifecycle_state() == "unconfigured"
    assert c.wait_for(lambda: c.diagnostic_values().get("lifecycle_state") != "inactive", 5)

    # configure and activate again: the node serves as before
    assert c.change_state("configure") and c.change_state("activate"), pair.logs_text()
    _serves(pair)

    assert c.change_state("shutdown")
    assert c.lifecycle_state() == "finalized"
    assert not c.change_state("activate")  # nothing leaves finalized
    assert pair.planner.alive()
    assert pair.stop()["planner"] == 0, pair.logs_text()
    assert "BUG" not in pair.log()


def test_autostart_makes_the_node_active_and_read_only_parameters_refuse(tmp_path, launched):
    pair = launched(start_pair, tmp_path)
    c = pair.client
    assert c.lifecycle_state() == "active"
    _serves(pair)
    setter = c.node.create_client(SetParameters, f"{c.planner}/set_parameters")
    assert setter.wait_for_service(timeout_sec=30)
    for name, value in (("limbs", ["a", "b", "c"]), ("autostart", False)):
        msg = ParameterMsg(name=name, value=Parameter(name, value=value).get_parameter_value())
        r = c.call(setter, SetParameters.Request(parameters=[msg]), 20).results[0]
        assert not r.successful and "read-only" in r.reason, (name, r.reason)
    _serves(pair)


@pytest.mark.parametrize("arg, line", [
    ("depth:=99", "fws_planner: error: parameter depth=99 refused: must be an integer in 0..12"),
    ("alpha:=fast", "fws_planner: error: parameter alpha='fast' refused: must be a float"),
    ("robot.W:=-1.0", "fws_planner: error: parameter W=-1.0 refused: must be positive"),
])
def test_a_refused_startup_parameter_is_one_line_and_exit_2(tmp_path, arg, line):
    env = ros_env(private_domain())
    p = subprocess.run([sys.executable, "-m", "fws_planner.node", "--ros-args", "-p", arg,
                        "-p", f"cache.directory:={tmp_path}"], env=env, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2, p.stdout + p.stderr
    assert p.stderr.strip().splitlines() == [p.stderr.strip()], p.stderr
    assert p.stderr.strip().startswith(line), p.stderr
    assert "Traceback" not in p.stdout + p.stderr

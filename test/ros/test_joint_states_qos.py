"""``joint_states`` from reliable and from best-effort publishers alike (issue 11, item 8).

Robots publish joint states with the sensor-data QoS (best effort) as often as with the
default (reliable); a reliable subscription would match only the latter. The planner runs
alone; a client plays the robot: it publishes a stance, then a configuration of it on a
best-effort publisher, and a plan "from the current joint_states" must start there; then
another configuration on a reliable publisher, and the next plan starts at that one.
"""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from fws_planner.core.angles import wrapped_difference
from fws_planner.core.robot import FEASIBLE
from fws_planner.planning.stance import reading_of
from fws_planner.ros import runtime
from fws_planner.ros.harness import START_STANCE, fw_of, model_of, serve_stance, start_alone
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg

pytestmark = [pytest.mark.ros, pytest.mark.timeout(300)]


def _feasible_qs(n: int) -> np.ndarray:
    """Centres of ``n`` feasible leaves of the start stance's FW, drawn at random (rad)."""
    fw = fw_of(START_STANCE)
    centres = fw.centres[fw.label == FEASIBLE]
    return centres[np.random.default_rng(3).choice(len(centres), n, replace=False)]


def test_joint_states_from_best_effort_and_reliable_publishers_are_taken(tmp_path, launched):
    pair = launched(start_alone, tmp_path)
    c = pair.client
    assert serve_stance(pair, START_STANCE), pair.logs_text()
    model = model_of(START_STANCE)
    best_effort = c.node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
    reliable = c.node.create_publisher(JointState, "/joint_states", runtime.reliable())
    for pub, q in zip((best_effort, reliable), _feasible_qs(2)):
        msg = joint_state_to_msg(reading_of(START_STANCE, model, q))
        assert c.wait_for(lambda pub=pub: pub.get_subscription_count() > 0, 30)

        def starts_at_q(q=q, pub=pub, msg=msg):
            pub.publish(msg)  # again until the node has it (best effort may drop one)
            resp = c.plan(PlanRequest(None, Endpoint("world", *DEMO_GOAL)), timeout=30)
            cp = chart_path_from_msg(resp.plan)
            return bool(cp.points) and np.max(np.abs(wrapped_difference(cp.points[0].q, q))) < 2e-3
        assert c.wait_for(starts_at_q, 30, 0.2), (pub.qos_profile, pair.logs_text())

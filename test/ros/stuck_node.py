"""``python stuck_node.py [ros args]``: the planner node whose planner never returns, with a
plan request stuck in it on a non-daemon thread (as the executor's service threads are);
prints ``STUCK`` once the request is inside the planner. test_node_shutdown.py sends
SIGINT then and expects a prompt exit."""

from __future__ import annotations

import sys
import threading
import types

import fws_planner.ros.node as node_mod
import fws_planner.ros.services as services_mod
from fws_planner.planning import planner
from fws_planner.planning.stance import Contact
from fws_planner.ros.harness import ROBOT, START_BODY
from fws_planner.ros.node_demo import DEMO_GOAL
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, plan_request_to_msg


def stuck(*args, **kwargs):
    """A plan that takes for ever (until the process ends)."""
    print("STUCK", flush=True)
    threading.Event().wait()


class StuckNode(node_mod.PlannerNode):
    """The node, and a request sent to it once it is made."""

    def start(self):
        super().start()  # configured and active: the request is served
        threading.Thread(target=self._request, name="stuck-request").start()

    def _request(self):
        from nav_msgs.srv import GetPlan

        self.on_stance(contacts_to_msg([Contact("limb1", (0.0, 0.0, 0.0)),
                                        Contact("limb2", (ROBOT.L, 0.0, 0.0))]))
        req = plan_request_to_msg(PlanRequest(Endpoint("world", *START_BODY),
                                              Endpoint("world", *DEMO_GOAL)))
        self.srv_plan(req, GetPlan.Response())


def main() -> int:
    """Patch the planner and the node class, then run the node (only when run as a script:
    pytest's doctest collection imports this file, and must not start a node)."""
    fake = types.SimpleNamespace(**{k: getattr(planner, k) for k in dir(planner)
                                    if not k.startswith("__")})
    fake.plan = stuck
    services_mod.planner = fake
    node_mod.PlannerNode = StuckNode
    return node_mod.main(sys.argv)


if __name__ == "__main__":
    sys.exit(main())

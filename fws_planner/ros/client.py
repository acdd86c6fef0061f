"""A client of the planner node in this process: it calls the node's services, records what
the node and the robot publish, and can play the robot (publish its inputs).

:class:`PlannerClient` runs its own rclpy context and executor thread, so it works beside
anything else in the process (a test's in-process node, another client). It is the client
of the demo (:mod:`fws_planner.ros.node_demo`), of the tests and of the benchmarks
(:mod:`fws_planner.ros.harness`).
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import OccupancyGrid
from nav_msgs.msg import Path as PathMsg
from nav_msgs.srv import GetMap, GetPlan
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState, MultiDOFJointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fws_planner.core.angles import wrap_angle
from fws_planner.ros import runtime
from msg_adapters.diagnostics import diagnostics_from_msg
from msg_adapters.paths import PlanRequest, plan_request_to_msg

#: Namespace of the planner's own topics and services.
PLANNER = "/fws_planner"
#: How long a message between the processes is given to arrive (s): a trajectory to reach
#: the mock, or the mock's joint states to reach the planner.
SETTLE = 0.25
#: The planner's inputs (published by the robot, or by a client playing it) and their types.
INPUTS = {"stance": MultiDOFJointState, "load": WrenchStamped, "joint_states": JointState}


@dataclass
class Received:
    """What a :class:`PlannerClient` has seen on the planner's and the mock's topics."""

    status: list[str] = field(default_factory=list)
    joint_states: JointState | None = None
    joint_states_count: int = 0
    stance: MultiDOFJointState | None = None
    stances: list[MultiDOFJointState] = field(default_factory=list)
    force_workspace: OccupancyGrid | None = None
    trajectories: list[JointTrajectory] = field(default_factory=list)
    body_path: PathMsg | None = None
    markers: list[MarkerArray] = field(default_factory=list)
    diagnostics: DiagnosticArray | None = None


class PlannerClient:
    """A client node in its own context and executor thread, for the demo and the tests.

    Parameters
    ----------
    domain_id : int, optional
        Its ROS_DOMAIN_ID (the environment's if None).
    name : str
        The client node's name.
    planner : str
        The planner's fully qualified name (its topics and services are under it).
    namespace : str
        The namespace of the planner and robot pair (``/robot1``): the planner is then
        ``namespace + planner`` and the robot's topics (``stance``, ``joint_states``, ...)
        are under ``namespace``; '' for the root.
    """

    def __init__(self, domain_id: int | None = None, name: str = "fws_client",
                 planner: str = PLANNER, namespace: str = "") -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = Node(name, context=self.context)
        ns = namespace.rstrip("/")
        if ns and not ns.startswith("/"):
            ns = f"/{ns}"
        self.namespace = ns
        planner = f"{ns}{planner}"
        self.planner = planner
        self.seen = Received()
        self._lock = threading.Lock()
        n = self.node
        last = runtime.latched()  # a late subscriber still gets the last message
        deep = runtime.service_queue()  # a burst of answers is not dropped
        self.plan_client = n.create_client(GetPlan, f"{planner}/plan", qos_profile=deep)
        self.climb_client = n.create_client(GetPlan, f"{planner}/plan_climb", qos_profile=deep)
        self.map_client = n.create_client(GetMap, f"{planner}/get_force_workspace",
                                          qos_profile=deep)
        n.create_subscription(String, f"{planner}/status", self._on_status, QoSProfile(depth=100))
        n.create_subscription(JointState, f"{ns}/joint_states", self._keep("joint_states"), 10)
        n.create_subscription(MultiDOFJointState, f"{ns}/stance", self._on_stance, last)
        n.create_subscription(OccupancyGrid, f"{planner}/force_workspace",
                              self._keep("force_workspace"), last)
        n.create_subscription(JointTrajectory, f"{planner}/joint_trajectory",
                              self._append("trajectories"), 10)
        n.create_subscription(PathMsg, f"{planner}/body_path", self._keep("body_path"), last)
        n.create_subscription(MarkerArray, f"{planner}/markers", self._append("markers"), last)
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.change_state_client = n.create_client(ChangeState, f"{planner}/change_state")
        self.get_state_client = n.create_client(GetState, f"{planner}/get_state")
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(n)
        self._thread = threading.Thread(target=self._spin, name="client-spin", daemon=True)
        self._thread.start()

    # subscriptions
    def _spin(self) -> None:
        with contextlib.suppress(Exception):
            self.executor.spin()

    def _on_status(self, msg: String) -> None:
        with self._lock:
            self.seen.status.append(msg.data)

    def _on_stance(self, msg: MultiDOFJointState) -> None:
        with self._lock:
            self.seen.stance = msg
            self.seen.stances.append(msg)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        # /diagnostics is shared by every node: keep this planner's (named by its full name)
        if any(st.name.startswith(f"{self.planner}:") for st in msg.status):
            with self._lock:
                self.seen.diagnostics = msg

    def _keep(self, attr: str) -> Callable[[Any], None]:
        def cb(msg) -> None:
            with self._lock:
                setattr(self.seen, attr, msg)
                if attr == "joint_states":
                    self.seen.joint_states_count += 1
        return cb

    def _append(self, attr: str) -> Callable[[Any], None]:
        def cb(msg) -> None:
            with self._lock:
                getattr(self.seen, attr).append(msg)
        return cb

    def snapshot(self, attr: str) -> Any:
        """The latest message of ``attr`` (a field of :class:`Received`), or a copy of the
        list of them."""
        with self._lock:
            v = getattr(self.seen, attr)
            return list(v) if isinstance(v, list) else v

    def diagnostic_values(self) -> dict[str, str]:
        """The key-value pairs of the planner's latest /diagnostics status ({} before one)."""
        d = self.snapshot("diagnostics")
        return dict(diagnostics_from_msg(d)[0].values) if d is not None and d.status else {}

    # playing the robot
    def publisher(self, topic: str, latched: bool = False) -> Publisher:
        """A publisher of the planner's input ``topic`` (a key of :data:`INPUTS`), reliable
        and 10 deep, or latched (the last message kept for late subscribers)."""
        return self.node.create_publisher(INPUTS[topic], f"{self.namespace}/{topic}",
                                          runtime.latched() if latched else 10)

    def hears_status(self) -> bool:
        """The client's ~/status subscription is matched (else the first lines are lost)."""
        return any(sub.topic_name == f"{self.planner}/status" and sub.get_publisher_count() > 0
                   for sub in self.node.subscriptions)

    def matched(self, pub: Publisher) -> bool:
        """``pub`` reaches a subscriber and ~/status is heard: what it causes will be seen."""
        return pub.get_subscription_count() > 0 and self.hears_status()

    # waiting and calling
    def wait_for(self, predicate: Callable[[], Any], timeout: float, period: float = 0.02,
                 ) -> Any:
        """Poll ``predicate`` until it is truthy (returns its value) or ``timeout`` s pass."""
        deadline = time.monotonic() + timeout
        while True:
            v = predicate()
            if v or time.monotonic() > deadline:
                return v
            time.sleep(period)

    def wait_for_services(self, timeout: float = 30.0) -> bool:
        """Wait up to ``timeout`` s for the planner's three services; whether they came."""
        deadline = time.monotonic() + timeout
        for c in (self.plan_client, self.climb_client, self.map_client):
            if not c.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
                return False
        return True

    def call(self, client: Any, request: Any, timeout: float = 30.0) -> Any:
        """Call a service and wait for its answer (TimeoutError if none in ``timeout`` s)."""
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        if not done.wait(timeout):
            client.remove_pending_request(future)
            raise TimeoutError(f"no answer from {client.srv_name} in {timeout:g} s")
        return future.result()

    def plan(self, request: PlanRequest | GetPlan.Request, timeout: float = 30.0,
             climb: bool = False) -> GetPlan.Response:
        """Call ``~/plan`` (or ``~/plan_climb``) and wait for the answer."""
        req = plan_request_to_msg(request) if isinstance(request, PlanRequest) else request
        return self.call(self.climb_client if climb else self.plan_client, req, timeout)

    def get_map(self, timeout: float = 30.0) -> GetMap.Response:
        """Call ``~/get_force_workspace`` and wait for the answer."""
        return self.call(self.map_client, GetMap.Request(), timeout)

    def change_state(self, label: str, timeout: float = 30.0) -> bool:
        """Ask the planner's lifecycle for the transition ``label`` (``configure``,
        ``activate``, ``deactivate``, ``cleanup``, ``shutdown``); whether it succeeded."""
        if not self.change_state_client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{self.change_state_client.srv_name} not available")
        req = ChangeState.Request()
        req.transition.label = label
        return bool(self.call(self.change_state_client, req, timeout).success)

    def lifecycle_state(self, timeout: float = 30.0) -> str:
        """The label of the planner's lifecycle state (``unconfigured``, ``inactive``,
        ``active``, ``finalized``)."""
        if not self.get_state_client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{self.get_state_client.srv_name} not available")
        return str(self.call(self.get_state_client, GetState.Request(), timeout)
                   .current_state.label)

    def status_after(self, start: int, needle: str, timeout: float = 10.0) -> str | None:
        """The first status line after index ``start`` containing ``needle``."""
        def find():
            for line in self.snapshot("status")[start:]:
                if needle in line:
                    return line
            return None
        return self.wait_for(find, timeout)

    def close(self) -> None:
        """Stop the executor and the node, shut the context down (idempotent)."""
        with contextlib.suppress(Exception):
            self.executor.shutdown(timeout_sec=1.0)
        with contextlib.suppress(Exception):
            self.node.destroy_node()
        with contextlib.suppress(Exception):
            rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=2.0)

    def __enter__(self) -> PlannerClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def joint_error(client: PlannerClient) -> float:
    """Largest difference (rad) between the mock's joint angles and the last point of the
    last trajectory received (inf until both exist and name the same joints)."""
    trajs, js = client.snapshot("trajectories"), client.snapshot("joint_states")
    if not trajs or js is None or not trajs[-1].points:
        return math.inf
    last = trajs[-1]
    target = dict(zip(last.joint_names, last.points[-1].positions))
    have = dict(zip(js.name, js.position))
    if not all(n in have for n in target):
        return math.inf
    d = np.array([have[n] - v for n, v in target.items()])
    if not np.all(np.isfinite(d)):  # somebody else's bad joint state
        return math.inf
    return float(np.max(np.abs(wrap_angle(d))))


def wait_until_idle(client: PlannerClient, timeout: float) -> bool:
    """Until the mock has executed the last trajectory the client received (``timeout`` s at
    most), and the planner has its joint state at rest too; whether it got there.

    Two races are waited out: a trajectory the client has already seen may not have
    reached the mock yet (which then jumps to its start), and the planner's latest joint
    state may be a message (up to joint_speed / rate) behind the client's.
    """
    time.sleep(SETTLE)
    ok = client.wait_for(lambda: joint_error(client) < 1e-3, timeout, 0.05)
    time.sleep(SETTLE)
    return bool(ok)

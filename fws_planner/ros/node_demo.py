"""Run the planner node with the mock climber for one plan (``make demo`` calls :func:`demo`).

Both run as separate processes (``python -m fws_planner.node`` and ``python -m
fws_planner.ros.mock_climber``), each in its own process group, on a random private
ROS_DOMAIN_ID with DDS kept on loopback (config/fastdds_loopback.xml). A client node in
this process calls ``~/plan`` once, prints a summary of the answer, watches the mock
reach the goal, and shuts both down.

The process and client helpers here are also what the integration tests use
(test/ros_support.py).

Example (not run as a doctest: it starts processes)::

    from fws_planner.ros.node_demo import demo
    print("\\n".join(demo("out")))
"""

from __future__ import annotations

import contextlib
import math
import os
import random
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import OccupancyGrid
from nav_msgs.msg import Path as PathMsg
from nav_msgs.srv import GetMap, GetPlan
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, MultiDOFJointState
from std_msgs.msg import String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fws_planner.core.params import config_dir
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

#: The demo's goal: a body position in world (m), reachable from the mock's start.
DEMO_GOAL = (0.15, 0.20)
#: Namespace of the planner's own topics and services.
PLANNER = "/fws_planner"


# ----------------------------------------------------------------- processes
def loopback_profile() -> str:
    """The project's Fast DDS profile that keeps every socket on 127.0.0.1."""
    return str(config_dir() / "fastdds_loopback.xml")


def ros_env(domain_id: int | None = None, base: dict[str, str] | None = None) -> dict[str, str]:
    """An environment for ROS processes: loopback profile, ``domain_id`` if given."""
    env = dict(os.environ if base is None else base)
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", loopback_profile())
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    if domain_id is not None:
        env["ROS_DOMAIN_ID"] = str(int(domain_id))
    env.setdefault("PYTHONUNBUFFERED", "1")
    # msg_adapters sits beside fws_planner: make sure a child finds both (a source tree, or
    # an editable install made before msg_adapters existed)
    import msg_adapters

    root = str(Path(msg_adapters.__file__).resolve().parents[1])
    paths = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    if root not in paths:
        env["PYTHONPATH"] = os.pathsep.join([root, *paths])
    return env


@dataclass
class RosProcess:
    """A ``python -m`` process started in its own session (process group)."""

    name: str
    popen: subprocess.Popen
    log_path: Path | None = None

    @property
    def pid(self) -> int:
        return self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def send(self, sig: int) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.popen.pid, sig)

    def stop(self, timeout: float = 5.0, sig: int = signal.SIGINT) -> int | None:
        """Send ``sig`` to the group, wait up to ``timeout`` s, then SIGKILL the group.

        Returns the exit status of the first stop (None if it had to be killed)."""
        if self.popen.poll() is not None:
            self._reap_group()
            return self.popen.returncode
        self.send(sig)
        try:
            code = self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            code = None
            self.send(signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.popen.wait(5.0)
        self._reap_group()
        return code

    def _reap_group(self) -> None:
        # anything left in the group (there should be nothing) goes too
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.popen.pid, signal.SIGKILL)

    def log(self) -> str:
        if self.log_path is None or not self.log_path.is_file():
            return ""
        return self.log_path.read_text(errors="replace")


def start_process(module: str, args: Sequence[str] = (), env: dict[str, str] | None = None,
                  log_path: Path | None = None, name: str | None = None) -> RosProcess:
    """``python -m module args`` in a new session, output to ``log_path``."""
    out = open(log_path, "w") if log_path is not None else subprocess.DEVNULL
    try:
        p = subprocess.Popen([sys.executable, "-m", module, *args], env=env, stdout=out,
                             stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             start_new_session=True)
    finally:
        if log_path is not None:
            out.close()
    return RosProcess(name or module, p, log_path)


# ----------------------------------------------------------------- client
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
    """A client node in its own context and executor thread, for the demo and the tests."""

    def __init__(self, domain_id: int | None = None, name: str = "fws_client",
                 planner: str = PLANNER) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = Node(name, context=self.context)
        self.planner = planner
        self.seen = Received()
        self._lock = threading.Lock()
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        n = self.node
        self.plan_client = n.create_client(GetPlan, f"{planner}/plan")
        self.climb_client = n.create_client(GetPlan, f"{planner}/plan_climb")
        self.map_client = n.create_client(GetMap, f"{planner}/get_force_workspace")
        n.create_subscription(String, f"{planner}/status", self._on_status, QoSProfile(depth=100))
        n.create_subscription(JointState, "/joint_states", self._keep("joint_states"), 10)
        n.create_subscription(MultiDOFJointState, "/stance", self._on_stance, latched)
        n.create_subscription(OccupancyGrid, f"{planner}/force_workspace",
                              self._keep("force_workspace"), latched)
        n.create_subscription(JointTrajectory, f"{planner}/joint_trajectory",
                              self._append("trajectories"), 10)
        n.create_subscription(PathMsg, f"{planner}/body_path", self._keep("body_path"), latched)
        n.create_subscription(MarkerArray, f"{planner}/markers", self._append("markers"),
                              latched)
        n.create_subscription(DiagnosticArray, "/diagnostics", self._keep("diagnostics"), 10)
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

    def _on_stance(self, msg) -> None:
        with self._lock:
            self.seen.stance = msg
            self.seen.stances.append(msg)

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

    def snapshot(self, attr: str):
        with self._lock:
            v = getattr(self.seen, attr)
            return list(v) if isinstance(v, list) else v

    # waiting and calling
    def wait_for(self, predicate: Callable[[], Any], timeout: float, period: float = 0.02):
        """Poll ``predicate`` until it is truthy (returns its value) or ``timeout`` s pass."""
        deadline = time.monotonic() + timeout
        while True:
            v = predicate()
            if v or time.monotonic() > deadline:
                return v
            time.sleep(period)

    def wait_for_services(self, timeout: float = 30.0) -> bool:
        deadline = time.monotonic() + timeout
        for c in (self.plan_client, self.climb_client, self.map_client):
            if not c.wait_for_service(timeout_sec=max(0.0, deadline - time.monotonic())):
                return False
        return True

    def call(self, client, request, timeout: float = 30.0):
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
        req = plan_request_to_msg(request) if isinstance(request, PlanRequest) else request
        return self.call(self.climb_client if climb else self.plan_client, req, timeout)

    def get_map(self, timeout: float = 30.0) -> GetMap.Response:
        return self.call(self.map_client, GetMap.Request(), timeout)

    def status_after(self, start: int, needle: str, timeout: float = 10.0) -> str | None:
        """The first status line after index ``start`` containing ``needle``."""
        def find():
            for line in self.snapshot("status")[start:]:
                if needle in line:
                    return line
            return None
        return self.wait_for(find, timeout)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.executor.shutdown(timeout_sec=1.0)
        with contextlib.suppress(Exception):
            self.node.destroy_node()
        with contextlib.suppress(Exception):
            rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=2.0)

    def __enter__(self) -> PlannerClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# ----------------------------------------------------------------- the demo
def summarise_plan(resp: GetPlan.Response) -> list[str]:
    """Human lines about a GetPlan answer."""
    cp = chart_path_from_msg(resp.plan)
    if not cp.points:
        return ["plan: empty answer (refused; the reason is on ~/status)"]
    first, last = cp.points[0], cp.points[-1]
    lines = [f"plan: {len(cp)} poses in {' -> '.join(cp.charts)}, {len(cp.transfers())} "
             f"transfers, {cp.duration:.2f} s of motion",
             f"  first pose q = ({first.q[0]:+.4f}, {first.q[1]:+.4f}) rad at t = {first.t:.2f} s",
             f"  last pose  q = ({last.q[0]:+.4f}, {last.q[1]:+.4f}) rad at t = {last.t:.2f} s"]
    return lines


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
    return float(np.max(np.abs((d + np.pi) % (2 * np.pi) - np.pi)))


def demo(out_dir: str | Path, goal: tuple[float, float] = DEMO_GOAL,
         timeout: float = 60.0) -> list[str]:
    """Start node + mock on a private domain, call ``~/plan`` once, shut both down.

    Returns the lines to print. Logs of both processes go to ``out_dir``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    domain = random.SystemRandom().randint(101, 200)
    env = ros_env(domain)
    os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", env["FASTRTPS_DEFAULT_PROFILES_FILE"])
    lines = [f"ROS demo: planner node + mock climber on ROS_DOMAIN_ID={domain}, DDS on loopback"]
    t0 = time.monotonic()
    node = start_process("fws_planner.node",
                         ["--ros-args", "-p", f"cache.directory:={out / 'fws_cache'}"],
                         env, out / "node.log", "planner")
    mock = start_process("fws_planner.mock_climber", [], env, out / "mock.log", "mock")
    procs = [node, mock]
    try:
        with PlannerClient(domain, name="fws_demo_client") as client:
            if not client.wait_for_services(timeout):
                raise RuntimeError("the planner's services did not appear")
            client.wait_for(lambda: client.snapshot("joint_states"), timeout)
            lines.append(f"  services up after {time.monotonic() - t0:.1f} s")
            t1 = time.monotonic()
            resp = client.plan(PlanRequest(None, Endpoint("world", *goal)), timeout)
            lines.append(f"~/plan from the current joint_states to body ({goal[0]:g}, "
                         f"{goal[1]:g}) m in world answered in {time.monotonic() - t1:.3f} s")
            lines += summarise_plan(resp)
            cp = chart_path_from_msg(resp.plan)
            for s in client.snapshot("status")[-3:]:
                lines.append(f"  status: {s}")
            if cp.points:
                t2 = time.monotonic()
                reached = client.wait_for(lambda: joint_error(client) < 1e-3,
                                          cp.duration + 10.0, 0.05)
                lines.append(f"mock climber {'reached' if reached else 'did NOT reach'} the goal "
                             f"({time.monotonic() - t2:.1f} s, joint error "
                             f"{joint_error(client):.2e} rad)")
    finally:
        codes = [p.stop(5.0) for p in procs]
        lines.append(f"shut down: planner exit {codes[0]}, mock exit {codes[1]}; logs in {out}")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    lines = demo(args[0] if args else "out")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""A client-side load and storm harness for the planner node, shared by the tests and the
benchmarks (test/ros/*, benchmarks/bench_load.py, benchmarks/bench_node.py). No pytest:
every check returns what it found, and the caller asserts or reports it.

* Processes: :func:`start_pair` (the planner and the mock climber, as ``python -m``
  processes, and a :class:`~fws_planner.ros.client.PlannerClient` in this process) and
  :func:`start_alone` (the planner alone; the client plays the robot), both as a
  :class:`Pair` that :meth:`Pair.stop` (or a ``with`` block) stops.
* Messages: well-formed or malformed inputs of the node (:func:`stance_msg`,
  :func:`load_msg`, :func:`joint_msg`) and what came back (:func:`stance_of`).
* Load: many distinct requests with the library's answer (:func:`make_requests`), fired
  from many clients at once (:func:`hammer`), each answer checked against its own request
  (:func:`answers_request`).
* Storm: a random mix of malformed and valid messages and service calls
  (:func:`storm_items`) published within a few seconds (:func:`storm`, on
  :func:`input_publishers`), then waiting until the node serves the robot's stance again
  (:func:`settle`), and its memory (:func:`rss_mb`).

The robot is the shipped one (:data:`ROBOT`), the mock's start stance and body position
:data:`START_STANCE`, :data:`START_BODY`; the demo's goal
:data:`~fws_planner.ros.node_demo.DEMO_GOAL` is reachable from there.
"""

from __future__ import annotations

import math
import random
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import psutil
from geometry_msgs.msg import Transform, Vector3, WrenchStamped
from nav_msgs.srv import GetMap, GetPlan
from rclpy.node import Node
from sensor_msgs.msg import JointState, MultiDOFJointState

from fws_planner.core.angles import wrapped_difference
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.robot import FEASIBLE
from fws_planner.core.tree import build_force_workspace
from fws_planner.planning import graph, planner
from fws_planner.planning.stance import Stance, reading_of
from fws_planner.ros import runtime
from fws_planner.ros.client import INPUTS, PlannerClient
from fws_planner.ros.mock_climber import MOCK_DEFAULTS
from fws_planner.ros.node_demo import DEMO_GOAL
from fws_planner.ros.processes import RosProcess, ros_arguments, ros_env, start_process
from fws_planner.ros.settings import NODE_DEFAULTS, ROBOT_DEFAULTS, robot_params
from msg_adapters.contacts import contacts_from_msg, contacts_to_msg
from msg_adapters.grid import OccupancyData, occupancy_from_msg
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.paths import Endpoint, PlanRequest, chart_path_from_msg, plan_request_to_msg

#: The robot of config/fws_planner.yaml (the tests check it equals the built-in defaults).
ROBOT = robot_params(ROBOT_DEFAULTS)
#: The mock's start stance and body position in world (m), from its defaults.
START_STANCE = Stance(MOCK_DEFAULTS["stance.left_limb"][0], MOCK_DEFAULTS["stance.right_limb"][0],
                      MOCK_DEFAULTS["stance.y_left"][0], MOCK_DEFAULTS["stance.y_right"][0])
START_BODY = tuple(MOCK_DEFAULTS["start_body"][0])
NAN, INF = math.nan, math.inf
L = ROBOT.L
#: The node's default tree depth (the library FWs tests compare the node's with).
NODE_DEPTH = int(NODE_DEFAULTS["depth"][0])


def model_of(stance: Stance, pose: int = 1) -> PlanarClimber:
    """The shipped robot's model of ``stance`` with the right limb in ``pose``."""
    return PlanarClimber(stance.params_for(ROBOT), pose=pose)


def fw_of(stance: Stance, pose: int = 1, depth: int = NODE_DEPTH) -> Any:
    """The library's FW of ``stance`` (the node's default depth)."""
    return build_force_workspace(model_of(stance, pose), depth=depth)


# ----------------------------------------------------------------- processes
@dataclass
class Pair:
    """A running planner (and the mock climber, unless ``mock`` is None) and a client.

    Attributes
    ----------
    planner, mock : RosProcess
        The processes (``mock`` None for the planner alone).
    client : PlannerClient
        The client in this process.
    logs : Path
        Directory of the processes' logs.
    cache : Path
        The planner's cache directory.
    pids : set of int
        Every process started (and session: see
        :func:`~fws_planner.ros.processes.leftover_processes`).
    """

    planner: RosProcess
    mock: RosProcess | None
    client: PlannerClient
    logs: Path
    cache: Path
    pids: set[int] = field(default_factory=set)
    _stance_pub: Any = None

    def log(self) -> str:
        """The planner's log so far."""
        return self.planner.log()

    def logs_text(self) -> str:
        """The end of both logs, for a failure message."""
        mock = self.mock.log()[-2000:] if self.mock is not None else "(none)"
        return f"--- planner log ---\n{self.planner.log()[-4000:]}\n--- mock log ---\n{mock}"

    def stance_publisher(self) -> Any:
        """The client's latched publisher of ``stance`` (made on first use)."""
        if self._stance_pub is None:
            self._stance_pub = self.client.publisher("stance", latched=True)
        return self._stance_pub

    def publish_stance(self, stance: Stance) -> int:
        """Publish ``stance`` (latched); the index of the status lines that follow."""
        k = len(self.client.snapshot("status"))
        self.stance_publisher().publish(contacts_to_msg(list(stance.contacts(L))))
        return k

    def stop(self) -> dict[str, int | None]:
        """Stop the client and every process (idempotent); exit statuses by name."""
        self.client.close()
        codes = {"planner": self.planner.stop(5.0)}
        if self.mock is not None:
            codes["mock"] = self.mock.stop(5.0)
        return codes

    def __enter__(self) -> Pair:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def launch(logs: Path, planner_params: dict[str, object] | None = None,
           mock_params: dict[str, object] | None = None, mock: bool = True,
           domain: int | None = None, client_name: str = "fws_test_client",
           namespace: str = "") -> Pair:
    """Start the planner (cache under ``logs``/cache unless given), the mock if ``mock``,
    and a client, on ``domain`` (the environment's if None), both nodes in ``namespace``
    (``-r __ns:=``; '' for the root); nothing is waited for."""
    env = ros_env(domain)
    params = {"cache.directory": str(logs / "cache"), **(planner_params or {})}
    remap = ["--ros-args", "-r", f"__ns:={namespace}"] if namespace else []
    planner_ = start_process("fws_planner.node", [*ros_arguments(params), *remap], env,
                             logs / "planner.log", "planner")
    mock_ = (start_process("fws_planner.mock_climber",
                           [*ros_arguments(mock_params or {}), *remap], env,
                           logs / "mock.log", "mock") if mock else None)
    client = PlannerClient(domain, name=client_name, namespace=namespace)
    pids = {planner_.pid} | ({mock_.pid} if mock_ is not None else set())
    return Pair(planner_, mock_, client, logs, Path(str(params["cache.directory"])), pids)


def _ready(pair: Pair, ok: bool, what: str) -> Pair:
    """``pair`` if ``ok``, else everything stopped and RuntimeError with the logs."""
    if not ok:
        pair.stop()
        raise RuntimeError(f"{what} did not come up\n{pair.logs_text()}")
    return pair


def start_pair(logs: Path, planner_params: dict[str, object] | None = None,
               mock_params: dict[str, object] | None = None, timeout: float = 90.0,
               domain: int | None = None, client_name: str = "fws_test_client",
               namespace: str = "") -> Pair:
    """Start the planner, the mock climber (both in ``namespace``) and a client; wait until
    the planner serves a FW and the mock's joint states arrive. RuntimeError (with the
    logs) otherwise."""
    pair = launch(logs, planner_params, mock_params, True, domain, client_name, namespace)
    c = pair.client
    ok = (c.wait_for_services(timeout) and c.wait_for(lambda: c.snapshot("force_workspace"),
                                                      timeout)
          and c.wait_for(lambda: c.snapshot("joint_states"), timeout))
    return _ready(pair, ok, "planner + mock")


def start_alone(logs: Path, params: dict[str, object] | None = None, timeout: float = 90.0,
                domain: int | None = None, client_name: str = "fws_test_client") -> Pair:
    """Start the planner alone and a client that plays the robot; wait until the services
    are up, the client's stance publisher reaches the planner and ~/status is heard.
    RuntimeError (with the log) otherwise."""
    pair = launch(logs, params, None, False, domain, client_name)
    c = pair.client
    pub = pair.stance_publisher()
    ok = c.wait_for_services(timeout) and c.wait_for(lambda: c.matched(pub), 30)
    return _ready(pair, ok, "the planner")


def serve_stance(pair: Pair, stance: Stance = START_STANCE, timeout: float = 60.0,
                 ) -> str | None:
    """Publish ``stance`` and wait for its FW: the ``FW ready`` status line, or None."""
    k = pair.publish_stance(stance)
    return pair.client.status_after(k, f"FW ready for {stance.chart}", timeout)


# ----------------------------------------------------------------- messages
def stance_msg(points: list[tuple[str, tuple[float, float, float]]], frame: str = "world",
               n_transforms: int | None = None) -> MultiDOFJointState:
    """A stance message of (limb, contact point (m)), possibly malformed (``n_transforms``
    other than the number of names). Each point is planar, (x, height, off the plane) as
    the library's :class:`~fws_planner.planning.stance.Contact` has it; the message
    carries it in REP-103 ``world``, (x, off the plane, height)."""
    msg = MultiDOFJointState()
    msg.header.frame_id = frame
    msg.joint_names = [n for n, _ in points]
    pts = [p for _, p in points][: n_transforms if n_transforms is not None else None]
    for p in pts:
        tr = Transform()
        tr.translation = Vector3(x=float(p[0]), y=float(p[2]), z=float(p[1]))
        msg.transforms.append(tr)
    return msg


def load_msg(fx: float, fy: float, mz: float = 0.0, frame: str = "world") -> WrenchStamped:
    """A load message: the planar force (N) and moment (N m) on the body, in REP-103
    ``world``: force (fx, 0, fy), torque (0, -mz, 0)."""
    msg = WrenchStamped()
    msg.header.frame_id = frame
    msg.wrench.force = Vector3(x=float(fx), y=0.0, z=float(fy))
    msg.wrench.torque = Vector3(x=0.0, y=0.0 - float(mz), z=0.0)
    return msg


def joint_msg(names: list[str], positions: list[float]) -> JointState:
    """A joint state message (positions in rad), possibly malformed."""
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in positions]
    return msg


def stance_of(msg: MultiDOFJointState) -> Stance:
    """The stance a two-contact stance message describes (left contact first by x)."""
    c = sorted(contacts_from_msg(msg), key=lambda c: c.point[0])
    return Stance(c[0].limb, c[-1].limb, c[0].point[1], c[-1].point[1])


# ----------------------------------------------------------------- load
#: Clients at once, and calls each, of the load test and benchmark.
CLIENTS, CALLS = 10, 20


def make_requests(fw: Any, n: int, seed: int = 7) -> list[tuple[np.ndarray, np.ndarray,
                                                                np.ndarray]]:
    """``n`` distinct (start q, goal q, the library's plan qs) in ``fw``'s chart (rad):
    feasible leaf centres of the component holding the mock's start, pairs the library
    can plan (with the node's default weight, alpha and spacing)."""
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


def request_of(start: np.ndarray, goal: np.ndarray, chart: str = START_STANCE.chart,
               ) -> GetPlan.Request:
    """A ~/plan request from ``start`` to ``goal``, both in ``chart`` (rad)."""
    return plan_request_to_msg(PlanRequest(Endpoint(chart, *start), Endpoint(chart, *goal)))


def hammer(node: Node, service: str, batches: list[list[GetPlan.Request]],
           timeout: float = 60.0) -> list[list[tuple[GetPlan.Response | None, float]]]:
    """One GetPlan client and thread per batch, released together; each thread calls its
    batch in order. (response or None after ``timeout`` s, round trip s) per request. The
    node's executor must be spinning elsewhere (PlannerClient's thread)."""
    clients = [node.create_client(GetPlan, service, qos_profile=runtime.service_queue())
               for _ in batches]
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


def plan_qs(resp: GetPlan.Response) -> np.ndarray:
    """The joint coordinates (rad) of an answer's poses, shape (n, 2) (n = 0 if empty)."""
    cp = chart_path_from_msg(resp.plan)
    return np.array([p.q for p in cp.points], dtype=float).reshape(-1, 2)


def answers_request(resp: GetPlan.Response | None, start: np.ndarray, goal: np.ndarray,
                    tol: float = 1e-9) -> bool:
    """Whether ``resp`` is a plan from ``start`` to ``goal`` (rad, to ``tol``)."""
    if resp is None:
        return False
    got = plan_qs(resp)
    if not len(got):
        return False
    d = wrapped_difference(np.stack([got[0], got[-1]]), np.stack([start, goal]))
    return bool(np.max(np.abs(d)) < tol)


def percentile(values: Any, p: float) -> float:
    """The ``p``-th percentile (nearest rank) of ``values``."""
    v = np.sort(np.asarray(values, dtype=float))
    return float(v[min(len(v) - 1, max(0, int(np.ceil(p / 100 * len(v))) - 1))])


# ----------------------------------------------------------------- storm
#: Messages in the storm, and the time they are spread over (s; the issue asks <= 10 s).
STORM, STORM_SECONDS = 1000, 6.0
#: Largest growth of the node's resident memory over the storm (MB).
RSS_GROWTH_MB = 30.0
#: The node's memory budget of issue 4 (MB).
RSS_BUDGET_MB = 300.0
#: The planner's parameters during a storm (fast execution, frequent diagnostics).
STORM_PLANNER_PARAMS = {"diagnostics_period": 0.5, "body_speed": 0.3, "joint_speed": 3.0}
#: Valid stances the storm switches the node to (other charts and heights than the mock's).
VARIANTS = [Stance("limb3", "limb2", 0.0, 0.03), Stance("limb1", "limb3", 0.1, 0.05)]
JUNK = ["", "\x00", "limb1\x00", "é" * 300, "limb 1", "LIMB1", "stance/limb1-limb2", "x" * 2000]


def storm_items(rng: random.Random, n: int) -> list[tuple[str, Any, bool]]:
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
        lambda: load_msg(0.0, -1e300),  # well-formed: beyond the robot model, refused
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


def _request(frame: str, x: float, y: float, tolerance: float = 0.0,
             start: tuple[float, float] | None = None) -> GetPlan.Request:
    """A ~/plan request to a goal in ``frame``, possibly malformed: (x, y) a planar body
    position in ``world`` (sent as world (x, 0, y)), joint coordinates in a chart."""
    req = plan_request_to_msg(PlanRequest(None if start is None else Endpoint("world", *start),
                                          Endpoint("world", 0.15, 0.2), 0.0))
    req.goal.header.frame_id = frame
    req.goal.pose.position.x, req.goal.pose.position.y, req.goal.pose.position.z = (
        (x, 0.0, y) if frame == "world" else (x, y, 0.0))
    req.tolerance = tolerance
    return req


class Calls:
    """Service calls fired during the storm, and how many of them came back."""

    def __init__(self) -> None:
        self.futures: list[Any] = []
        self.lock = threading.Lock()
        self.answered = 0

    def fire(self, client: Any, request: Any) -> None:
        """Call ``client`` with ``request`` without waiting."""
        fut = client.call_async(request)
        fut.add_done_callback(self._done)
        self.futures.append(fut)

    def _done(self, _fut: Any) -> None:
        with self.lock:
            self.answered += 1


def input_publishers(client: PlannerClient) -> dict[str, Any]:
    """A reliable, 10-deep publisher of each of the planner's inputs, by input name."""
    return {topic: client.publisher(topic) for topic in INPUTS}


def storm(client: PlannerClient, pubs: dict[str, Any], items: list[tuple[str, Any, bool]],
          seconds: float) -> tuple[float, Calls]:
    """Publish (on ``pubs``, by input) or call (``client``'s service clients) ``items``,
    spread evenly over ``seconds``; the time it took (s) and the calls made."""
    calls = Calls()
    t0 = time.monotonic()
    for k, (topic, msg, _valid) in enumerate(items):
        if topic in ("plan", "climb"):
            calls.fire(client.climb_client if topic == "climb" else client.plan_client, msg)
        elif topic == "map":
            calls.fire(client.map_client, msg)
        else:
            pubs[topic].publish(msg)
        lag = t0 + seconds * (k + 1) / len(items) - time.monotonic()
        if lag > 0:
            time.sleep(lag)
    return time.monotonic() - t0, calls


def rss_mb(pid: int) -> float:
    """Resident memory (MB) of process ``pid`` and its children."""
    proc = psutil.Process(pid)
    return sum(p.memory_info().rss for p in [proc, *proc.children(recursive=True)]) / 2**20


def settle(client: PlannerClient, reference_map: OccupancyData, timeout: float = 60.0) -> bool:
    """Until the node serves the mock's stance again (its map equals ``reference_map``)
    and builds nothing; whether it did within ``timeout`` s."""

    def back() -> bool:
        try:
            got = occupancy_from_msg(client.get_map(timeout=30).map)
        except TimeoutError:
            return False
        same = got.data.shape == reference_map.data.shape and np.array_equal(
            got.data, reference_map.data) and got.origin == reference_map.origin
        return same and client.diagnostic_values().get("building") == "False"
    return bool(client.wait_for(back, timeout, 0.3))

"""The ROS 2 planner node ``fws_planner`` (``python -m fws_planner.node``, ``fws_planner_node``).

Inputs (relative names, remappable): ``stance`` (sensor_msgs/MultiDOFJointState),
``load`` (geometry_msgs/WrenchStamped), ``joint_states`` (sensor_msgs/JointState).
Services: ``~/plan`` and ``~/plan_climb`` (nav_msgs/srv/GetPlan), ``~/get_force_workspace``
(nav_msgs/srv/GetMap). Outputs: ``~/joint_trajectory``, ``~/force_workspace`` (transient
local), ``~/body_path``, ``~/markers``, ``/diagnostics``, ``~/status``. docs/ros.md
has the full table with every parameter.

How it works. A stance or load message that changes the stance or the load starts a
background FW build (a daemon thread; the services and subscriptions run in their own
callback groups on a multi-threaded executor, so they keep answering). Every build carries
a generation number; a build finished after a newer stance or load arrived is dropped,
never served. A plan request waits for the FW of the current generation up to
``build_timeout``. FWs come from :class:`fws_planner.planning.cache.FwCache` (LRU in memory, and on
disk under ``cache.directory``). Every plan is re-verified with
:func:`fws_planner.planning.planner.verify_path` before it leaves; one that fails is not sent and
is logged as a bug.

Bad input never escapes a callback: every callback catches everything, logs one line,
publishes it on ``~/status``, answers an empty plan where a plan was asked, and keeps the
last good stance, load and joint state.
"""

from __future__ import annotations

import contextlib
import functools
import math
import sys
import threading
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path as FsPath
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetMap, GetPlan
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, MultiDOFJointState
from std_msgs.msg import Header, String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fws_planner.core.angles import wrap_angle, wrapped_difference
from fws_planner.core.bodyspace import FREE, OBSTACLE, UNRESOLVED, body_map
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams, config_dir
from fws_planner.core.tree import MAX_DEPTH
from fws_planner.exceptions import FwsError, InputError, ParameterError, PlanningError
from fws_planner.planning import planner
from fws_planner.planning.cache import FwCache
from fws_planner.planning.chart_path import (
    ChartPath,
    Segment,
    TimeLaw,
    assemble,
    trajectory_segments,
    transfer_gaps,
)
from fws_planner.planning.stance import (
    Q_NAMES,
    WORLD,
    JointReading,
    Stance,
    chain,
    derive_stance,
    joint_angles,
    parse_chart,
    pose_from_joint_angles,
    q_from_reading,
)
from msg_adapters.contacts import contacts_from_msg
from msg_adapters.diagnostics import ERROR, OK, WARN, Diagnostic, diagnostics_to_msg
from msg_adapters.grid import OccupancyData, occupancy_from_body_map, occupancy_to_msg
from msg_adapters.joints import joint_state_from_msg
from msg_adapters.load import load_from_msg
from msg_adapters.markers import MarkerScene, markers_to_msg
from msg_adapters.paths import (
    Endpoint,
    PlanRequest,
    body_path_to_msg,
    chart_path_to_msg,
    plan_request_from_msg,
)
from msg_adapters.status import status_to_msg
from msg_adapters.trajectory import trajectory_to_msg

NODE_NAME = "fws_planner"
#: Smallest cell of the ~/markers raster (m).
MARKER_CELL = 0.01
#: Threads of the node's executor, and how many of them requests may hold while they wait
#: for a build or a first joint state (the rest keep inputs and timers running).
EXECUTOR_THREADS = 12
MAX_WAITING = EXECUTOR_THREADS - 2
#: Depth of each service's request queue.
SERVICE_QUEUE = 1000
#: Largest |height| of a contact in world (m) the node accepts.
MAX_HEIGHT = 1e6
#: The shipped parameter file (``fws_planner: ros__parameters:`` and the mock's section).
CONFIG_FILE = "fws_planner.yaml"

_T1 = ClimberParams.from_name("table1")
_FULL = (-math.pi, -math.pi, -math.pi), (math.pi, math.pi, math.pi)

#: Robot parameters (``robot.<key>``), shared with the mock climber; h comes from the stance.
ROBOT_DEFAULTS: dict[str, Any] = {
    "W": _T1.W, "a": _T1.a, "b": _T1.b, "L": _T1.L,
    "mu_left": _T1.mu_left, "mu_right": _T1.mu_right,
    "tau_max": list(_T1.tau_max), "tau_min": list(_T1.tau_min),
    "joint_min": list(_FULL[0]), "joint_max": list(_FULL[1]),
}
ROBOT_DOC = {
    "W": "body weight (N); the default load is (0, -W)",
    "a": "length of each limb's link at the wall (m)",
    "b": "length of each limb's link at the body (m)",
    "L": "wall separation (m): walls at x = 0 and x = L in world",
    "mu_left": "friction coefficient of the left wall (-)",
    "mu_right": "friction coefficient of the right wall (-)",
    "tau_max": "upper torque limits of joints 1, 2, 3 (N m)",
    "tau_min": "lower torque limits of joints 1, 2, 3 (N m)",
    "joint_min": "lower joint limits of joints 1, 2, 3 (rad, relative angles; -pi = none)",
    "joint_max": "upper joint limits of joints 1, 2, 3 (rad, relative angles; pi = none)",
}

#: Other parameters: name -> (default, description).
NODE_DEFAULTS: dict[str, tuple[Any, str]] = {
    "limbs": (["limb1", "limb2", "limb3"], "names of the robot's limbs (stance joint_names)"),
    "pose": (1, "pose P of the right limb (1 elbow-down, 2 elbow-up) assumed for a new "
                "stance until joint_states show it"),
    "left_elbow": ("down", "branch of the left limb for body-position goals: down or up"),
    "depth": (6, "finest level of the FW's 2^n-tree"),
    "test": ("default", "force cell test: default (rigorous) or paper"),
    "weight": ("margin", "edge weight of the search: distance or margin"),
    "alpha": (5.0, "exponent of the margin weight (-)"),
    "spacing": (planner.DEFAULT_SPACING, "largest joint-space step between waypoints (rad)"),
    "wall_tolerance": (0.005, "largest distance of a contact from its wall or the plane (m)"),
    "loop_tolerance": (0.002, "largest loop-closure error of joint_states angles (m)"),
    "build_timeout": (10.0, "how long a request waits for the FW being built (s)"),
    "map_resolution": (0.005, "cell size of ~/force_workspace and ~/get_force_workspace (m)"),
    "verify_samples": (32, "samples per segment when a plan is re-verified before sending"),
    "body_speed": (0.05, "largest body speed of a trajectory (m/s)"),
    "joint_speed": (0.5, "largest speed of a joint coordinate in a trajectory (rad/s)"),
    "transfer_duration": (1.0, "time to place a limb at a stance transfer (s)"),
    "diagnostics_period": (1.0, "period of /diagnostics (s)"),
    "cache.capacity": (16, "FWs kept in memory (LRU)"),
    "cache.directory": ("~/.cache/fws_planner", "directory of the disk cache ('' = none)"),
    "climb.depth": (0, "tree depth of the FWs of a climb (0 = depth)"),
    "climb.foothold_spacing": (0.05, "distance between candidate foothold heights (m)"),
    "climb.resolution": (0.01, "body-space raster of the transfer regions (m)"),
    "climb.min_margin": (0.5, "min(d*)/W a transfer needs for a higher foothold to win (-)"),
    "climb.max_rise": (5.0, "largest body rise of one ~/plan_climb request (m); a goal higher "
                            "above the body is refused"),
}

_INT_RANGES = {"pose": (1, 2), "depth": (0, MAX_DEPTH), "verify_samples": (1, 1000),
               "cache.capacity": (1, 1024), "climb.depth": (0, MAX_DEPTH)}
_POSITIVE = ("build_timeout", "map_resolution", "body_speed", "joint_speed", "spacing",
             "wall_tolerance", "loop_tolerance", "diagnostics_period",
             "climb.foothold_spacing", "climb.resolution", "climb.max_rise")
_CHOICES = {"left_elbow": ("down", "up"), "test": ("default", "paper"),
            "weight": planner.WEIGHTS}


# ----------------------------------------------------------------- settings
@dataclass(frozen=True)
class Settings:
    """A validated snapshot of the node's parameters."""

    robot: ClimberParams
    limbs: tuple[str, ...]
    pose: int
    left_elbow: str
    depth: int
    test: str
    weight: str
    alpha: float
    spacing: float
    wall_tolerance: float
    loop_tolerance: float
    build_timeout: float
    map_resolution: float
    verify_samples: int
    law: TimeLaw
    diagnostics_period: float
    cache_capacity: int
    cache_directory: str
    climb_depth: int
    climb_foothold_spacing: float
    climb_resolution: float
    climb_min_margin: float
    climb_max_rise: float

    @property
    def fw_key(self) -> tuple:
        """What a FW depends on besides stance and load."""
        return (self.robot.key(), self.pose, self.depth, self.test)


def robot_params(values: Mapping[str, Any]) -> ClimberParams:
    """ClimberParams (h = 0) from ``robot.*`` values; full joint ranges mean none."""
    data = {k: values[k] for k in ("W", "a", "b", "L", "mu_left", "mu_right")}
    data["tau_max"] = tuple(values["tau_max"])
    data["tau_min"] = tuple(values["tau_min"])
    jmin, jmax = tuple(values["joint_min"]), tuple(values["joint_max"])
    for key, v in (("tau_max", data["tau_max"]), ("tau_min", data["tau_min"]),
                   ("joint_min", jmin), ("joint_max", jmax)):
        if len(v) not in (1, 3):
            raise ParameterError(f"robot.{key}", list(v), "give one or three numbers")
    full = all(lo <= -math.pi + 1e-9 for lo in jmin) and all(hi >= math.pi - 1e-9 for hi in jmax)
    if not full:
        data["joint_min"], data["joint_max"] = jmin, jmax
    return ClimberParams(**data)


def settings_from(values: Mapping[str, Any]) -> Settings:
    """Validate a full mapping of parameter values (names as declared); ParameterError."""
    robot = robot_params({k: values[f"robot.{k}"] for k in ROBOT_DEFAULTS})
    for name, (lo, hi) in _INT_RANGES.items():
        if not lo <= int(values[name]) <= hi:
            raise ParameterError(name, values[name], f"must be an integer in {lo}..{hi}")
    for name in _POSITIVE:
        v = float(values[name])
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(name, v, "must be a positive finite number")
    if not math.isfinite(float(values["climb.min_margin"])):
        raise ParameterError("climb.min_margin", values["climb.min_margin"], "must be finite")
    for name in ("alpha", "transfer_duration"):
        v = float(values[name])
        if not (math.isfinite(v) and v >= 0):
            raise ParameterError(name, v, "must be a finite number >= 0")
    for name, choices in _CHOICES.items():
        if values[name] not in choices:
            raise ParameterError(name, values[name], f"choose one of {tuple(choices)}")
    limbs = tuple(str(v) for v in values["limbs"])
    if len(limbs) < 2 or len(set(limbs)) != len(limbs) or any(
            not n or "-" in n or "/" in n for n in limbs):
        raise ParameterError("limbs", list(limbs), "need at least two distinct names "
                             "without '-' or '/'")
    law = TimeLaw(float(values["body_speed"]), float(values["joint_speed"]),
                  float(values["transfer_duration"]))
    return Settings(
        robot=robot, limbs=limbs, pose=int(values["pose"]), left_elbow=values["left_elbow"],
        depth=int(values["depth"]), test=values["test"], weight=values["weight"],
        alpha=float(values["alpha"]), spacing=float(values["spacing"]),
        wall_tolerance=float(values["wall_tolerance"]),
        loop_tolerance=float(values["loop_tolerance"]),
        build_timeout=float(values["build_timeout"]),
        map_resolution=float(values["map_resolution"]),
        verify_samples=int(values["verify_samples"]), law=law,
        diagnostics_period=float(values["diagnostics_period"]),
        cache_capacity=int(values["cache.capacity"]),
        cache_directory=str(values["cache.directory"]),
        climb_depth=int(values["climb.depth"]),
        climb_foothold_spacing=float(values["climb.foothold_spacing"]),
        climb_resolution=float(values["climb.resolution"]),
        climb_min_margin=float(values["climb.min_margin"]),
        climb_max_rise=float(values["climb.max_rise"]),
    )


def default_values() -> dict[str, Any]:
    """Every parameter's built-in default (before config/fws_planner.yaml)."""
    out = {f"robot.{k}": v for k, v in ROBOT_DEFAULTS.items()}
    out.update({k: v for k, (v, _doc) in NODE_DEFAULTS.items()})
    return out


def parameter_table() -> list[tuple[str, str, str]]:
    """(name, default, meaning) of every parameter, for the docs."""
    rows = [(f"robot.{k}", repr(v), ROBOT_DOC[k]) for k, v in ROBOT_DEFAULTS.items()]
    rows += [(k, repr(v), doc) for k, (v, doc) in NODE_DEFAULTS.items()]
    return rows


def normalise_load(load: tuple[float, float, float] | None, W: float):
    """None when ``load`` is the weight (0, -W, 0): the same FW, the same cache key."""
    if load is None:
        return None
    if abs(load[0]) < 1e-9 and abs(load[1] + W) < 1e-9 and abs(load[2]) < 1e-9:
        return None
    return tuple(float(v) for v in load)


# ----------------------------------------------------------------- build jobs
@dataclass(frozen=True)
class Job:
    """One FW to build: the stance, the load (None = weight), the right limb's pose and the
    settings."""

    generation: int
    stance: Stance
    load: tuple[float, float, float] | None
    pose: int
    settings: Settings

    def params(self) -> ClimberParams:
        p = self.stance.params_for(self.settings.robot)
        return replace(p, load=self.load) if self.load is not None else p

    def model(self) -> PlanarClimber:
        return PlanarClimber(self.params(), pose=self.pose)


@dataclass(frozen=True)
class Active:
    """The FW being served: its job, the FW, and its body-space raster."""

    job: Job
    fw: Any
    hit: bool
    seconds: float
    grid: OccupancyData
    scene_cells: dict
    scene_cell_size: float

    @property
    def stance(self) -> Stance:
        return self.job.stance

    @property
    def model(self) -> PlanarClimber:
        return self.fw.model

    @property
    def feasible(self) -> int:
        return int(self.fw.stats.count.get("feasible", 0))


def make_cache(capacity: int, directory: str):
    """An :class:`~.cache.FwCache` (thread-safe; no disk part when ``directory`` is
    empty)."""
    d = FsPath(directory).expanduser() if directory else None
    return FwCache(capacity, d)


def stats_dict(stats) -> dict[str, Any]:
    """Cache statistics as a flat dict, whatever shape FwCache gives them."""
    if stats is None:
        return {}
    if isinstance(stats, Mapping):
        return dict(stats)
    if hasattr(stats, "to_dict"):
        return dict(stats.to_dict())
    if hasattr(stats, "__dataclass_fields__"):
        return {k: getattr(stats, k) for k in stats.__dataclass_fields__}
    return {"stats": str(stats)}


class Builder:
    """A daemon thread building the newest submitted job (older pending jobs are skipped)."""

    def __init__(self, work: Callable[[Job], None]) -> None:
        self._work = work
        self._cv = threading.Condition()
        self._job: Job | None = None
        self._stop = False
        self.busy = False
        self._thread = threading.Thread(target=self._run, name="fw-builder", daemon=True)
        self._thread.start()

    def submit(self, job: Job) -> None:
        with self._cv:
            self._job = job
            self._cv.notify()

    def stop(self, timeout: float = 0.5) -> None:
        """Stop after the current job (waiting for it up to ``timeout`` s)."""
        with self._cv:
            self._stop = True
            self._cv.notify()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _run(self) -> None:
        while True:
            with self._cv:
                while self._job is None and not self._stop:
                    self._cv.wait()
                if self._stop:
                    return
                job, self._job = self._job, None
                self.busy = True
            try:
                self._work(job)
            except Exception:  # the work reports its own errors; the thread must live on
                pass
            finally:
                self.busy = False


# ----------------------------------------------------------------- the node
def guarded(what: str):
    """Wrap a callback so that no exception escapes: FwsError -> refusal, else -> bug."""

    def deco(fn):
        @functools.wraps(fn)
        def wrapper(self, *args, **kwargs):
            try:
                return fn(self, *args, **kwargs)
            except FwsError as exc:
                self.refuse(what, exc)
            except Exception as exc:
                self.bug(what, exc)
            return None

        return wrapper

    return deco


class PlannerNode(Node):
    """The ``fws_planner`` node."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._declare()
        self.settings = settings_from(self._values())
        self._cache = make_cache(self.settings.cache_capacity, self.settings.cache_directory)
        self._cv = threading.Condition()
        self._stance: Stance | None = None
        self._load: tuple[float, float, float] | None = None
        self._good_load: tuple[float, float, float] | None = None
        self._joint: JointReading | None = None
        self._pose = self.settings.pose
        self._climb_poses: dict[tuple, int] = {}
        self._generation = 0
        self._active: Active | None = None
        self._build_error: tuple[int, str] | None = None
        self._closing = False
        self._waiting = 0  # requests waiting in wait_active / _current_q (under _cv)
        self.counters = {"builds": 0, "cache_hits": 0, "cache_misses": 0, "stale_dropped": 0,
                         "plans_served": 0, "plans_refused": 0, "inputs_refused": 0,
                         "bugs": 0}
        self.last_build_seconds = math.nan
        self.last_failure = ""
        self._builder = Builder(self._build)

        self._group_inputs = MutuallyExclusiveCallbackGroup()
        self._group_services = ReentrantCallbackGroup()
        self._group_timers = MutuallyExclusiveCallbackGroup()
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_status = self.create_publisher(String, "~/status", QoSProfile(depth=100))
        self.pub_trajectory = self.create_publisher(JointTrajectory, "~/joint_trajectory",
                                                    reliable)
        self.pub_map = self.create_publisher(OccupancyGrid, "~/force_workspace", latched)
        self.pub_body_path = self.create_publisher(Path, "~/body_path", latched)
        # a late subscriber gets the FW's cells and the latest plan on top of them
        self.pub_markers = self.create_publisher(
            MarkerArray, "~/markers", QoSProfile(depth=4, reliability=ReliabilityPolicy.RELIABLE,
                                                 durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics", reliable)
        self.create_subscription(MultiDOFJointState, "stance", self.on_stance, reliable,
                                 callback_group=self._group_inputs)
        self.create_subscription(WrenchStamped, "load", self.on_load, reliable,
                                 callback_group=self._group_inputs)
        self.create_subscription(JointState, "joint_states", self.on_joint_states, reliable,
                                 callback_group=self._group_inputs)
        # a deep request queue: DDS drops, unanswered, what a full queue cannot hold
        requests = QoSProfile(depth=SERVICE_QUEUE, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)
        self.create_service(GetPlan, "~/plan", self.srv_plan, qos_profile=requests,
                            callback_group=self._group_services)
        self.create_service(GetPlan, "~/plan_climb", self.srv_plan_climb, qos_profile=requests,
                            callback_group=self._group_services)
        self.create_service(GetMap, "~/get_force_workspace", self.srv_get_map,
                            qos_profile=requests, callback_group=self._group_services)
        self._diag_timer = self.create_timer(self.settings.diagnostics_period,
                                             self.publish_diagnostics,
                                             callback_group=self._group_timers)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.say("info", f"fws_planner ready: waiting for a stance on "
                         f"{self.resolve_topic_name('stance')}")

    # ------------------------------------------------------------- parameters
    def _declare(self) -> None:
        shipped = config_defaults(NODE_NAME)
        for key, default in ROBOT_DEFAULTS.items():
            name = f"robot.{key}"
            self.declare_parameter(name, typed_like(shipped.get(name, default), default),
                                   ParameterDescriptor(description=ROBOT_DOC[key]))
        for name, (default, doc) in NODE_DEFAULTS.items():
            d = ParameterDescriptor(description=doc)
            if name in _INT_RANGES:
                lo, hi = _INT_RANGES[name]
                d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
            elif name in _POSITIVE:
                d.floating_point_range = [FloatingPointRange(from_value=1e-9, to_value=1e9)]
            if name in _CHOICES:
                d.additional_constraints = f"one of {list(_CHOICES[name])}"
            self.declare_parameter(name, typed_like(shipped.get(name, default), default), d)

    def _values(self, changed: Sequence[Parameter] = ()) -> dict[str, Any]:
        values = {name: self.get_parameter(name).value for name in default_values()}
        for p in changed:
            if p.name in values:
                values[p.name] = p.value
        return values

    def _validate_parameters(self, params: list[Parameter]) -> SetParametersResult:
        try:
            settings_from(self._values(params))
        except Exception as exc:  # ParameterError, or anything else a value can cause
            self.say("warn", f"parameter change refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: list[Parameter]) -> None:
        try:
            old = self.settings
            new = settings_from(self._values())
            self.settings = new
            names = ", ".join(p.name for p in params)
            if (new.cache_capacity, new.cache_directory) != (old.cache_capacity,
                                                             old.cache_directory):
                self._cache = make_cache(new.cache_capacity, new.cache_directory)
            if new.robot.key() != old.robot.key():
                self._cache.invalidate()
                self.say("info", f"robot parameters changed ({names}): FW cache invalidated")
            if new.fw_key != old.fw_key or new.map_resolution != old.map_resolution:
                with self._cv:
                    self._request_build_locked(f"parameters changed ({names})")
            if new.diagnostics_period != old.diagnostics_period:
                self._diag_timer.cancel()
                self._diag_timer = self.create_timer(new.diagnostics_period,
                                                     self.publish_diagnostics,
                                                     callback_group=self._group_timers)
        except Exception as exc:
            self.bug("parameters", exc)

    # ------------------------------------------------------------- reporting
    def say(self, level: str, line: str) -> None:
        """One line to the log and to ~/status."""
        try:
            log = self.get_logger()
            # rclpy fixes a call site's severity at its first call: one call site per level
            if level == "error":
                log.error(line)
            elif level == "warn":
                log.warning(line)
            else:
                log.info(line)
            self.pub_status.publish(status_to_msg(line))
        except Exception:  # publishing after shutdown: nothing left to tell
            pass

    def refuse(self, what: str, exc: BaseException) -> None:
        reason = getattr(exc, "reason", None)
        tag = f" ({reason})" if reason else ""
        line = f"{what} refused{tag}: {exc}"
        self.last_failure = line
        key = "plans_refused" if what.startswith("plan") else "inputs_refused"
        self.counters[key] += 1
        self.say("warn", line)

    def bug(self, what: str, exc: BaseException) -> None:
        self.counters["bugs"] += 1
        self.last_failure = f"{what}: internal error {type(exc).__name__}: {exc}"
        try:
            self.get_logger().error("".join(traceback.format_exception(exc)).rstrip())
        except Exception:
            pass
        self.say("error", f"BUG in {what}: {type(exc).__name__}: {exc} (input refused, "
                          "node keeps its last good state)")

    # ------------------------------------------------------------- inputs
    @guarded("stance")
    def on_stance(self, msg: MultiDOFJointState) -> None:
        s = self.settings
        contacts = contacts_from_msg(msg)
        with self._cv:
            previous = self._stance
        stance = derive_stance(contacts, s.limbs, s.robot.L, s.wall_tolerance, previous)
        check_stance_geometry(stance, s.robot)
        with self._cv:
            if stance.same_as(self._stance):
                return
            self._stance = stance
            self._pose = self._climb_poses.get(_stance_key(stance), self.settings.pose)
            self._request_build_locked(
                f"stance {stance.chart} ({stance.left} at y={stance.y_left:.4f} m, "
                f"{stance.right} at y={stance.y_right:.4f} m, h={stance.h:.4f} m)")

    @guarded("load")
    def on_load(self, msg: WrenchStamped) -> None:
        load = normalise_load(load_from_msg(msg), self.settings.robot.W)
        with self._cv:
            if _same_load(load, self._load):
                return
            self._load = load
            if self._stance is None:  # checked by the first stance's FW
                self.say("info", f"load {_load_text(load, self.settings.robot.W)} noted; "
                                 "waiting for a stance")
                return
            self._request_build_locked(f"load {_load_text(load, self.settings.robot.W)}")

    @guarded("joint_states")
    def on_joint_states(self, msg: JointState) -> None:
        reading = joint_state_from_msg(msg)
        check_joint_names(reading, self.settings.limbs)
        with self._cv:
            self._joint = reading
            self._cv.notify_all()
            stance = self._stance
        if stance is None or not all(n in reading.names for n in stance.joint_names):
            return
        # the right limb's pose is a fact the joints show: a FW of the other pose is wrong
        model = PlanarClimber(stance.params_for(self.settings.robot), pose=self._pose)
        th = [reading.value(n) for n in stance.joint_names]
        pose = pose_from_joint_angles(model, th, self.settings.loop_tolerance)
        with self._cv:
            if pose is not None and pose != self._pose and stance is self._stance:
                self._pose = pose
                self._request_build_locked(f"joint_states show the right limb of "
                                           f"{stance.chart} in pose P={pose}")

    # ------------------------------------------------------------- building
    def _request_build_locked(self, why: str) -> None:
        if self._stance is None:
            return
        self._generation += 1
        self._active = None
        job = Job(self._generation, self._stance, self._load, self._pose, self.settings)
        self.say("info", f"{why}: building FW (P={job.pose}, depth {job.settings.depth})")
        self._builder.submit(job)

    def _build(self, job: Job) -> None:
        try:
            t0 = time.perf_counter()
            fw, hit = self._cache.get_or_build(job.model(), job.settings.depth,
                                               job.settings.test)
            _prewarm(fw)
            bm = body_map(fw, job.settings.map_resolution, job.settings.left_elbow,
                          y_offset=job.stance.y_left)
            grid = occupancy_from_body_map(bm)
            k = max(1, math.ceil(MARKER_CELL / bm.resolution))  # RViz needs no finer cells
            centres = np.stack(np.meshgrid(bm.x[::k], bm.y[::k]), axis=-1)
            cat = bm.category[::k, ::k]
            cells = {c: centres[cat == c] for c in (FREE, OBSTACLE, UNRESOLVED)}
            active = Active(job, fw, bool(hit), time.perf_counter() - t0, grid, cells,
                            k * bm.resolution)
        except Exception as exc:
            with self._cv:
                if job.generation == self._generation:
                    self._build_error = (job.generation, f"{type(exc).__name__}: {exc}")
                    self._cv.notify_all()
            if isinstance(exc, FwsError):
                self.refuse(f"FW build for {job.stance.chart}", exc)
            else:
                self.bug(f"FW build for {job.stance.chart}", exc)
            return
        self._deliver(active)

    def _deliver(self, active: Active) -> None:
        job = active.job
        W = job.settings.robot.W
        with self._cv:
            self.counters["builds"] += 1
            self.counters["cache_hits" if active.hit else "cache_misses"] += 1
            self.last_build_seconds = active.seconds
            bad_load = active.feasible == 0 and not _same_load(job.load, self._good_load)
            if job.generation != self._generation or self._closing:
                self.counters["stale_dropped"] += 1
                self.say("info", f"stale FW build for {job.stance.chart} dropped (a newer "
                                 "stance, load or parameter arrived)")
                if bad_load:  # superseded, but say what it showed
                    self.counters["inputs_refused"] += 1
                    self.last_failure = (f"load {_load_text(job.load, W)} makes every "
                                         f"configuration of {job.stance.chart} infeasible")
                    self.say("warn", f"load refused: {self.last_failure} (already superseded)")
                return
            if bad_load:
                self._load = self._good_load
                self.counters["inputs_refused"] += 1
                self.last_failure = (f"load {_load_text(job.load, W)} makes every "
                                     f"configuration of {job.stance.chart} infeasible")
                self.say("warn", f"load refused: {self.last_failure}; keeping load "
                                 f"{_load_text(self._good_load, W)}")
                self._request_build_locked("restoring the last good load")
                return
            if active.feasible > 0:
                self._good_load = job.load
            self._active = active
            self._build_error = None
            self._cv.notify_all()
        c = active.fw.stats.count
        note = "" if active.feasible else " (no feasible configuration in this stance)"
        self.say("info", f"FW ready for {job.stance.chart}: {c.get('feasible', 0)} feasible, "
                         f"{c.get('infeasible', 0)} infeasible, {c.get('mixed', 0)} mixed cells, "
                         f"{'cache hit' if active.hit else 'built'} in {active.seconds:.3f} s"
                         f"{note}")
        self.publish(self.pub_map, lambda: occupancy_to_msg(active.grid, self._header()))
        self.publish_diagnostics()
        self.publish(self.pub_markers,
                     lambda: markers_to_msg(self._scene(active, cells=True), self._header()))

    def publish(self, pub, make: Callable[[], Any]) -> None:
        """Publish ``make()`` unless the node is closing (builder thread, shutdown)."""
        if self._closing:
            return
        try:
            pub.publish(make())
        except Exception as exc:
            if not self._closing:
                self.bug(f"publishing on {pub.topic_name}", exc)

    def wait_active(self, timeout: float | None = None) -> Active:
        """The FW of the current stance and load, waiting for a build up to ``timeout``."""
        timeout = self.settings.build_timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        with self._cv, self._waiter("the FW being built") as wait:
            while True:
                if self._closing:
                    raise PlanningError("the node is shutting down", "shutdown")
                if self._active is not None and self._active.job.generation == self._generation:
                    return self._active
                if self._build_error is not None and self._build_error[0] == self._generation:
                    raise PlanningError(f"the FW build failed: {self._build_error[1]}",
                                        "build_failed")
                left = deadline - time.monotonic()
                if left <= 0:
                    if self._stance is None:
                        raise PlanningError(
                            f"no stance received on {self.resolve_topic_name('stance')} "
                            f"within {timeout:g} s", "no_stance")
                    raise PlanningError(f"the FW for {self._stance.chart} is still being built "
                                        f"after {timeout:g} s", "build_timeout")
                wait(left)

    def _current_q(self, active: Active, deadline: float) -> np.ndarray:
        with self._cv, self._waiter("the first joint state") as wait:
            while self._joint is None:
                left = deadline - time.monotonic()
                if left <= 0 or self._closing:
                    raise InputError(f"no joint_states received on "
                                     f"{self.resolve_topic_name('joint_states')}: give a start")
                wait(left)
            reading = self._joint
        return q_from_reading(reading, active.stance, active.model,
                              self.settings.loop_tolerance)

    @contextlib.contextmanager
    def _waiter(self, what: str):
        """A ``wait(seconds)`` on the node's condition (held by the caller) for a request
        that has to wait. Each waiting request holds an executor thread, so at most
        :data:`MAX_WAITING` wait at once (the inputs and the timers keep a thread, and no
        request queues behind blocked threads); one more is refused at once as busy."""
        counted = False

        def wait(seconds: float) -> None:
            nonlocal counted
            if not counted:
                if self._waiting >= MAX_WAITING:
                    raise PlanningError(f"{self._waiting} requests are already waiting for "
                                        f"{what}; try again", "busy")
                self._waiting += 1
                counted = True
            self._cv.wait(seconds)
        try:
            yield wait
        finally:
            if counted:
                self._waiting -= 1

    # ------------------------------------------------------------- planning
    def _endpoint_q(self, active: Active, e: Endpoint, what: str) -> np.ndarray:
        st = active.stance
        if e.is_world:
            return planner.resolve_body(active.fw, (e.x, e.y), self.settings.left_elbow,
                                        y_offset=st.y_left)
        limbs = e.chart
        unknown = [n for n in limbs if n not in self.settings.limbs]
        if unknown:
            raise InputError(f"{what} frame {e.frame!r} names unknown limbs {unknown}; known "
                             f"limbs: {list(self.settings.limbs)}")
        if e.frame != st.chart:
            raise InputError(f"{what} is in chart {e.frame!r} but the current stance is "
                             f"{st.chart!r}")
        return np.array([e.x, e.y], dtype=float)

    def plan_in_stance(self, request: PlanRequest) -> ChartPath:
        """The plan of one request inside the current stance (raises FwsError)."""
        t0 = time.monotonic()
        active = self.wait_active()
        s = self.settings
        deadline = t0 + s.build_timeout
        start = (self._current_q(active, deadline) if request.start is None
                 else self._endpoint_q(active, request.start, "start"))
        goal = self._endpoint_q(active, request.goal, "goal")
        path = planner.plan(active.fw, start, goal, weight=s.weight, alpha=s.alpha,
                            spacing=s.spacing, tolerance=float(request.tolerance),
                            y_offset=active.stance.y_left)
        qs = np.array([w.q for w in path.waypoints], dtype=float)
        self._verify(active.model, qs, active.stance.chart)
        seg = segment_of(active.stance, active.model, path.waypoints)
        cp = assemble([seg], s.law)
        if path.goal_adjusted:
            off = path.stats.get("goal_offset_body", math.nan)
            self.say("info", f"goal adjusted to the nearest feasible one, {off:.4f} m away")
        return cp

    def _verify(self, model, qs: np.ndarray, chart: str) -> float:
        d = planner.verify_path(model, qs, self.settings.verify_samples)
        if not d > 0:
            raise _VerificationError(f"plan in {chart} failed re-verification (min d* "
                                     f"{d:.4g} N <= 0 on a sampled segment); not sent")
        return d

    def plan_climb(self, request: PlanRequest) -> ChartPath:
        """A multi-stance plan to a body goal above the current stance (raises FwsError)."""
        active = self.wait_active()
        deadline = time.monotonic() + self.settings.build_timeout
        if not request.goal.is_world:
            raise InputError(f"plan_climb needs a goal in {WORLD!r} (a body position), got "
                             f"{request.goal.frame!r}")
        start = (self._current_q(active, deadline) if request.start is None
                 else self._endpoint_q(active, request.start, "start"))
        cp, parts = climb_path(active, start, request.goal, request.tolerance, self.settings,
                               self._cache)
        for (first, last), (stance, model) in zip(cp.segments(), parts):
            qs = np.array([p.q for p in cp.points[first:last + 1]], dtype=float)
            self._verify(model, _unwrap(qs), stance.chart)
        for k, i in enumerate(cp.transfers()):  # both sides of each transfer, afresh
            for side, (_st, model) in ((cp.points[i], parts[k]), (cp.points[i + 1], parts[k + 1])):
                self._verify(model, np.array([side.q]), side.chart)
        gaps = transfer_gaps(cp)
        if gaps and max(gaps) > 1e-6:
            raise _VerificationError(f"climb transfers are inconsistent (body jumps "
                                     f"{max(gaps):.3g} m)")
        with self._cv:
            for stance, model in parts:
                self._climb_poses[_stance_key(stance)] = model.pose
            while len(self._climb_poses) > 256:  # bounded: the oldest go first
                self._climb_poses.pop(next(iter(self._climb_poses)))
        return cp

    def _serve(self, what: str, fn: Callable[[PlanRequest], ChartPath], req, resp):
        resp.plan = Path()
        resp.plan.header = self._header()
        try:
            request = plan_request_from_msg(req)
            cp = fn(request)
            resp.plan = chart_path_to_msg(cp, self._header())
            self._publish_plan(cp)
            self.counters["plans_served"] += 1
            self.say("info", f"{what}: {len(cp)} waypoints in {' -> '.join(cp.charts)}, body "
                             f"travel {cp.length_body:.3f} m, min d* {cp.min_d_star:.3g} N, "
                             f"{len(cp.transfers())} transfers, {cp.duration:.2f} s")
        except _VerificationError as exc:
            self.counters["plans_refused"] += 1
            self.bug(what, exc)
            resp.plan = Path()
            resp.plan.header = self._header()
        except FwsError as exc:
            self.refuse(what, exc)
        except Exception as exc:
            self.counters["plans_refused"] += 1
            self.bug(what, exc)
            resp.plan = Path()
            resp.plan.header = self._header()
        return resp

    def srv_plan(self, req: GetPlan.Request, resp: GetPlan.Response) -> GetPlan.Response:
        return self._serve("plan", self.plan_in_stance, req, resp)

    def srv_plan_climb(self, req: GetPlan.Request, resp: GetPlan.Response) -> GetPlan.Response:
        return self._serve("plan_climb", self.plan_climb, req, resp)

    def srv_get_map(self, req: GetMap.Request, resp: GetMap.Response) -> GetMap.Response:
        try:
            active = self.wait_active()
            resp.map = occupancy_to_msg(active.grid, self._header())
        except FwsError as exc:
            self.refuse("get_force_workspace", exc)
        except Exception as exc:
            self.bug("get_force_workspace", exc)
        return resp

    def _publish_plan(self, cp: ChartPath) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        for k, seg in enumerate(trajectory_segments(cp)):
            self.pub_trajectory.publish(trajectory_to_msg(seg, 0.0 if k == 0 else now + seg.start))
        self.pub_body_path.publish(body_path_to_msg(cp, self._header()))
        with self._cv:
            active = self._active
        if active is not None:
            bodies = np.array([p.body for p in cp.points], dtype=float)
            transfers = np.array([cp.points[i].body for i in cp.transfers()],
                                 dtype=float).reshape(-1, 2)
            scene = self._scene(active, path=bodies, transfers=transfers)
            self.pub_markers.publish(markers_to_msg(scene, self._header(), clear=False))

    def _scene(self, active: Active, path=None, transfers=None, cells=False) -> MarkerScene:
        robot = np.zeros((0, 2))
        with self._cv:
            reading = self._joint
        if reading is not None:
            try:
                q = q_from_reading(reading, active.stance, active.model,
                                   self.settings.loop_tolerance)
                robot = chain(active.model, active.stance, q).polyline()
            except FwsError:
                pass
        return MarkerScene(cells=active.scene_cells if cells else {},
                           cell_size=active.scene_cell_size,
                           path=np.zeros((0, 2)) if path is None else path,
                           transfers=np.zeros((0, 2)) if transfers is None else transfers,
                           robot=robot)

    # ------------------------------------------------------------- diagnostics
    def diagnostics(self) -> list[Diagnostic]:
        with self._cv:
            active, stance, gen = self._active, self._stance, self._generation
            building = self._builder.busy or (stance is not None and (
                active is None or active.job.generation != gen))
        values = {k: str(v) for k, v in self.counters.items()}
        values.update({f"fw_cache.{k}": str(v)
                       for k, v in stats_dict(self._cache.stats).items()})
        values["last_build_seconds"] = f"{self.last_build_seconds:.4f}"
        values["stance"] = stance.chart if stance else ""
        values["generation"] = str(gen)
        values["building"] = str(building)
        values["last_failure"] = self.last_failure
        if active is not None:
            values["feasible_cells"] = str(active.feasible)
        level = OK if active is not None else WARN
        if self.last_failure and self.counters["bugs"]:
            level = ERROR
        message = ("building" if building else "ready" if active else "waiting for a stance")
        return [Diagnostic(f"{NODE_NAME}: force workspace", level, message, values,
                           hardware_id=self.get_fully_qualified_name())]

    @guarded("diagnostics")
    def publish_diagnostics(self) -> None:
        self.publish(self.pub_diagnostics,
                     lambda: diagnostics_to_msg(self.diagnostics(), self._header()))

    def _header(self) -> Header:
        h = Header()
        h.stamp = self.get_clock().now().to_msg()
        h.frame_id = WORLD
        return h

    def close(self) -> None:
        """Stop the builder and release waiting requests (before destroy_node)."""
        with self._cv:
            self._closing = True
            self._cv.notify_all()
        self._builder.stop()


class _VerificationError(Exception):
    """A plan that fails its own re-verification: never sent, logged as a bug."""


def check_stance_geometry(stance: Stance, robot: ClimberParams) -> None:
    """InputError for a stance the robot cannot be in: a contact height beyond
    :data:`MAX_HEIGHT` (double precision would blur the millimetres the planner works in),
    or contacts farther apart than the pair spans, 2(a + b)."""
    for limb, y in ((stance.left, stance.y_left), (stance.right, stance.y_right)):
        if abs(y) > MAX_HEIGHT:
            raise InputError(f"contact of {limb} at y={y:.4g} m is more than {MAX_HEIGHT:g} m "
                             f"from the origin of {WORLD!r}")
    gap, span = math.hypot(robot.L, stance.h), 2.0 * (robot.a + robot.b)
    if gap > span:
        raise InputError(f"contacts of {stance.left} (y={stance.y_left:.4g} m) and {stance.right} "
                         f"(y={stance.y_right:.4g} m) are {gap:.4g} m apart; the pair spans at "
                         f"most 2(a + b) = {span:.4g} m")


def robot_joint_names(limbs: Sequence[str]) -> frozenset[str]:
    """Every joint name a joint state of this robot can carry: each limb's knee, the body
    joint of each ordered pair, and the chart coordinates q1, q2."""
    names = {f"{n}_knee" for n in limbs} | set(Q_NAMES)
    names |= {f"{a}_{b}_body" for a in limbs for b in limbs if a != b}
    return frozenset(names)


def check_joint_names(reading: JointReading, limbs: Sequence[str]) -> None:
    """InputError for a joint state that cannot describe this robot: it names none of the
    robot's joints, or gives q1, q2 in a frame that is not a chart of its limbs. (Other
    joints beside the robot's, e.g. a gripper's, are ignored.)"""
    known = robot_joint_names(limbs)
    if not any(n in known for n in reading.names):
        shown = list(reading.names[:6]) + (["..."] if len(reading.names) > 6 else [])
        raise InputError(f"joint state names no joint of the robot: got {shown}; its joints are "
                         f"<limb>_knee, <left>_<right>_body or q1, q2 (limbs {list(limbs)})")
    if all(n in reading.names for n in Q_NAMES):
        chart = parse_chart(reading.frame)
        if chart is None or any(n not in limbs for n in chart):
            raise InputError(f"joint state gives q1, q2 in frame {reading.frame!r}, not a stance "
                             f"chart 'stance/<left>-<right>' of the limbs {list(limbs)}")


def _stance_key(s: Stance) -> tuple:
    return (s.left, s.right, round(s.y_left, 4), round(s.y_right, 4))


def _same_load(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return all(abs(x - y) <= 1e-9 * max(1.0, abs(x), abs(y)) for x, y in zip(a, b))


def _load_text(load, W: float) -> str:
    if load is None:
        return f"(0, {-W:g} N, 0) (the weight)"
    return f"(Fx {load[0]:g} N, Fy {load[1]:g} N, Mz {load[2]:g} N m)"


def _prewarm(fw) -> None:
    """Build the FW's lazy parts now, in the builder thread, before any request can touch
    them: the point locator (ForceWorkspace.locate fills it on first use, unguarded, so
    concurrent first calls could see it half-built) and the search graph."""
    fw.locate(fw.centres[:1])
    try:
        from fws_planner.planning import graph

        graph.search_graph(fw)
        graph.components(fw)
    except Exception:  # planning builds them itself if this fails
        pass


def _unwrap(qs: np.ndarray) -> np.ndarray:
    return np.unwrap(np.asarray(qs, dtype=float), axis=0)


def segment_of(stance: Stance, model, waypoints) -> Segment:
    """A chart segment of planner waypoints: q wrapped into the chart, joint angles added."""
    qs = np.array([w.q for w in waypoints], dtype=float)
    wrapped = wrap_angle(qs)
    th = joint_angles(model, wrapped)
    samples = [replace(w, q=tuple(wrapped[i]), joint_angles=tuple(th[i]))
               for i, w in enumerate(waypoints)]
    return Segment(stance.chart, samples, stance.joint_names)


def climb_path(active: Active, start_q, goal: Endpoint, tolerance: float, settings: Settings,
               cache) -> tuple[ChartPath, list[tuple[Stance, PlanarClimber]]]:
    """The plan of a climb from ``start_q`` in the active stance to the body ``goal`` (world):
    :func:`~fws_planner.planning.gait.plan_climb` from the current body position with the
    current pair and the first other limb of ``settings.limbs`` (its heights shifted by the
    current left contact's), then a last leg to the goal in the final stance."""
    from fws_planner.planning import gait

    st, model = active.stance, active.model
    start_q = np.asarray(start_q, dtype=float)
    body0 = st.to_world(model.body_position(start_q))
    climb = float(goal.y - body0[1])
    if climb <= 0:
        raise InputError(f"plan_climb goes up: the goal y = {goal.y:g} m is not above the body "
                         f"(y = {body0[1]:.4f} m); use ~/plan")
    if climb > settings.climb_max_rise:  # the gait would climb (and grow) for ever
        raise InputError(f"plan_climb goal y = {goal.y:g} m is {climb:.4g} m above the body; one "
                         f"request climbs at most climb.max_rise = {settings.climb_max_rise:g} m")
    others = [n for n in settings.limbs if n not in (st.left, st.right)]
    if not others:
        raise InputError(f"a climb needs a third limb; limbs are {list(settings.limbs)}")
    g = gait.plan_climb(
        active.job.params(), climb, depth=settings.climb_depth or settings.depth,
        spacing=settings.spacing, foothold_spacing=settings.climb_foothold_spacing,
        cache=cache, start_body=(float(body0[0]), float(body0[1] - st.y_left)),
        weight=settings.weight, alpha=settings.alpha, pose=model.pose,
        resolution=settings.climb_resolution, min_margin=settings.climb_min_margin,
        limbs=(st.left, st.right, others[0]))
    segments, parts = [], []
    for k, (seg, gst) in enumerate(zip(g.segments, g.stances)):
        stance = Stance(gst.left, gst.right, gst.y_left + st.y_left, gst.y_right + st.y_left)
        fw = g.fws[seg.stance]
        waypoints = list(seg.path.waypoints)
        shifted = [replace(w, body=(w.body[0], w.body[1] + st.y_left)) for w in waypoints]
        if k == 0 and _angle_gap(waypoints[0].q, start_q) > 1e-6:  # the gait chose its start
            head = planner.plan(fw, start_q, waypoints[0].q, weight=settings.weight,
                                alpha=settings.alpha, spacing=settings.spacing,
                                y_offset=stance.y_left)
            shifted = list(head.waypoints[:-1]) + shifted
        if k == len(g.segments) - 1:
            gq = planner.resolve_body(fw, (goal.x, goal.y), settings.left_elbow,
                                      y_offset=stance.y_left)
            tail = planner.plan(fw, waypoints[-1].q, gq, weight=settings.weight,
                                alpha=settings.alpha, spacing=settings.spacing,
                                tolerance=float(tolerance), y_offset=stance.y_left)
            shifted += list(tail.waypoints[1:])
        segments.append(segment_of(stance, fw.model, shifted))
        parts.append((stance, fw.model))
    return assemble(segments, settings.law), parts


def _angle_gap(a, b) -> float:
    d = wrapped_difference(a, b)
    return float(np.max(np.abs(d)))


# ----------------------------------------------------------------- main
def config_defaults(node_name: str, path: str | FsPath | None = None) -> dict[str, Any]:
    """Parameter values for ``node_name`` in config/fws_planner.yaml (its ``/**`` section,
    then its own), flattened to dotted names; {} if the file is missing.

    They become the declared defaults, so that ``--ros-args -p`` and a user's own
    ``--params-file`` still override them (rcl lets a node-specific file entry beat a
    ``-p`` override, so the shipped file must not be passed as an argument).
    """
    import yaml

    try:
        f = FsPath(path) if path is not None else config_dir() / CONFIG_FILE
        doc = yaml.safe_load(f.read_text()) if f.is_file() else None
    except (OSError, FileNotFoundError, yaml.YAMLError):
        return {}
    if not isinstance(doc, dict):
        return {}
    out: dict[str, Any] = {}
    for section in ("/**", node_name, f"/{node_name}"):
        params = (doc.get(section) or {}).get("ros__parameters") or {}
        out.update(_flatten(params))
    return out


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, Mapping):
            out.update(_flatten(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def typed_like(value: Any, builtin: Any) -> Any:
    """``value`` (from YAML) in the type of the built-in default (so 0 stays a double)."""
    if isinstance(builtin, bool):
        return bool(value)
    if isinstance(builtin, float):
        return float(value)
    if isinstance(builtin, int):
        return int(value)
    if isinstance(builtin, str):
        return str(value)
    if isinstance(builtin, list) and isinstance(value, list) and builtin:
        return [typed_like(v, builtin[0]) for v in value]
    return value


def spin_main(make_node: Callable[[], Node], argv: Sequence[str] | None = None,
              threads: int = 6) -> int:
    """init, spin ``make_node()`` on a multi-threaded executor until SIGINT/SIGTERM, clean up."""
    rclpy.init(args=list(sys.argv if argv is None else argv))
    node = None
    code = 0
    executor = MultiThreadedExecutor(num_threads=threads)
    try:
        node = make_node()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except FwsError as exc:
        print(f"{getattr(node, 'get_name', lambda: 'fws')()}: error: {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            if hasattr(node, "close"):
                node.close()
            executor.shutdown(timeout_sec=0.5)
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def main(argv: Sequence[str] | None = None) -> int:
    return spin_main(PlannerNode, argv, threads=EXECUTOR_THREADS)


if __name__ == "__main__":
    sys.exit(main())

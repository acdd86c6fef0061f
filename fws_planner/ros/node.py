"""The ROS 2 planner node ``fws_planner`` (``python -m fws_planner.node``, ``fws_planner_node``).

Inputs (relative names, remappable): ``stance`` (sensor_msgs/MultiDOFJointState),
``load`` (geometry_msgs/WrenchStamped), ``joint_states`` (sensor_msgs/JointState), and
latched ``~/holds`` (sensor_msgs/PointCloud2) and ``~/obstacles``
(visualization_msgs/MarkerArray, :mod:`fws_planner.ros.world`).
Services: ``~/plan`` and ``~/plan_climb`` (nav_msgs/srv/GetPlan), ``~/get_force_workspace``
(nav_msgs/srv/GetMap). Outputs: ``~/joint_trajectory``, ``~/force_workspace`` (transient
local), ``~/body_path``, ``~/markers``, ``/diagnostics``, ``~/status``. docs/ros.md
has the full table with every parameter (:mod:`fws_planner.ros.settings`).

A managed (lifecycle) node: :mod:`fws_planner.ros.transitions` says what configure,
activate, deactivate, cleanup and shutdown do; with ``autostart`` true (the default)
:func:`main` takes it to active by itself, else a lifecycle manager drives it on
``~/change_state``. A refused startup parameter ends the process with one line and exit 2.

How it works. A stance or load message that changes the stance or the load starts a
background FW build (:mod:`fws_planner.ros.worker`; the services and subscriptions run in
their own callback groups on a multi-threaded executor, so they keep answering). Every
build carries a generation number; a build finished after a newer stance or load arrived
is dropped, never served. A plan request (:mod:`fws_planner.ros.services`) waits for the
FW of the current generation up to ``build_timeout``. FWs come from
:class:`fws_planner.planning.cache.FwCache` (LRU in memory, and on disk under
``cache.directory``).

Bad input never escapes a callback: every callback catches everything, logs one line,
publishes it on ``~/status``, answers an empty plan where a plan was asked, and keeps the
last good stance, load and joint state (:mod:`fws_planner.ros.inputs` checks what the
message adapters cannot).
"""

from __future__ import annotations

import contextlib
import math
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.lifecycle import LifecycleNode
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState, MultiDOFJointState, PointCloud2
from std_msgs.msg import String

from fws_planner.core.climber import PlanarClimber
from fws_planner.exceptions import FwsError, InputError, PlanningError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.holds import HoldSet
from fws_planner.planning.stance import (
    JointReading,
    Stance,
    derive_stance,
    pose_from_joint_angles,
    q_from_reading,
)
from fws_planner.ros.inputs import (
    check_joint_names,
    check_load,
    check_loop,
    check_stance_geometry,
    held_stance,
    load_text,
    near_load,
    normalise_load,
    same_load,
    stance_key,
)
from fws_planner.ros.memory import limit_arenas
from fws_planner.ros.reporting import Reporting
from fws_planner.ros.runtime import (
    guard_lifecycle_services,
    guarded,
    leave_promptly,
    reliable,
    spin_main,
)
from fws_planner.ros.services import PlanServices
from fws_planner.ros.settings import (
    NODE_DEFAULTS,
    Settings,
    declare_parameters,
    default_values,
    node_descriptor,
    settings_from,
)
from fws_planner.ros.transitions import Transitions
from fws_planner.ros.worker import (
    Active,
    Builder,
    Job,
    build_active,
    cache_of,
    sheet_of,
)
from fws_planner.ros.world import World
from msg_adapters.contacts import contacts_from_msg
from msg_adapters.grid import OccupancyData, occupancy_to_msg
from msg_adapters.holds import holds_from_cloud
from msg_adapters.joints import joint_state_from_msg
from msg_adapters.load import load_from_msg
from msg_adapters.markers import markers_to_msg

NODE_NAME = "fws_planner"
#: Threads of the node's executor, and how many of them requests may hold while they wait
#: for a build or a first joint state (the rest keep inputs and timers running).
EXECUTOR_THREADS = 12
MAX_WAITING = EXECUTOR_THREADS - 2
#: Stances recently held, that a reading within ``stance_tolerance`` returns to.
RECENT_STANCES = 8


class PlannerNode(Transitions, Reporting, PlanServices, World, LifecycleNode):
    """The ``fws_planner`` lifecycle node: its transitions are :class:`Transitions`, its
    log lines, counters and diagnostics :class:`Reporting`, its services and plan
    publishing :class:`PlanServices`, its world (walls, obstacles) :class:`World`.
    Unconfigured it has only its parameters, ``~/status``, ``/diagnostics`` and its
    lifecycle services."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        guard_lifecycle_services(self)
        declare_parameters(self, NODE_NAME, NODE_DEFAULTS, node_descriptor)
        self.autostart = bool(self.get_parameter("autostart").value)
        self.settings: Settings = settings_from(default_values())  # until configure
        self.configure_error: Exception | None = None  # why the last configure failed
        self._cache: FwCache | None = None
        self._cv = threading.Condition()
        self._count_lock = threading.Lock()
        self._serving = False
        self._obstacles = ()  # from ~/obstacles (world's x-z plane); kept across cleanup
        self._reset_state()
        self._closing = False
        self._waiting = 0  # requests waiting in wait_active / _current_q (under _cv)
        self._released_at = -1  # the activity count at the last heap release (Reporting)
        self.counters = {"builds": 0, "cache_hits": 0, "cache_misses": 0, "stale_dropped": 0,
                         "plans_served": 0, "plans_refused": 0, "inputs_refused": 0,
                         "bugs": 0}
        self.last_build_seconds = math.nan
        self.last_failure = ""
        self._fault = ""  # the bug or failed build the diagnostics report, until a success
        self._builder: Builder | None = None
        self._group_inputs = MutuallyExclusiveCallbackGroup()
        self._group_services = ReentrantCallbackGroup()
        self._group_timers = MutuallyExclusiveCallbackGroup()
        self._map_sheet: tuple[int, str] | None = None  # (generation, sheet) of ~/force_workspace
        self._outputs: list[Any] = []
        self._diag_timer: Any = None
        # always there: the status lines and the diagnostics, in every state
        self.pub_status = self.create_publisher(String, "~/status", QoSProfile(depth=100))
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, "/diagnostics",
                                                     reliable())
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)

    def _reset_state(self) -> None:
        """Forget the stance, load, joint state and FW (at construction and cleanup), and
        the trajectory segments not sent yet."""
        with self._cv:
            for timer in getattr(self, "_segment_timers", ()):
                timer.cancel()
            self._stance: Stance | None = None
            self._recent: list[Stance] = []
            self._load: tuple[float, float, float] | None = None
            self._good_load: tuple[float, float, float] | None = None
            self._joint: JointReading | None = None
            self._pose = self.settings.pose
            self._climb_poses: dict[tuple, int] = {}
            self._generation = getattr(self, "_generation", 0) + 1
            self._active: Active | None = None
            self._build_error: tuple[int, str] | None = None
            self._holds: HoldSet | None = None  # from ~/holds; None: generated footholds
            self._holds_used: dict[int, Any] = {}  # a climb's contact places, until published
            self._segment_timers: list[threading.Timer] = []  # later segments not sent yet
            self._cv.notify_all()

    # ------------------------------------------------------------- parameters
    def _values(self, changed: Sequence[Parameter] = ()) -> dict[str, Any]:
        """Every parameter's value, with the values of ``changed`` in place."""
        values = {name: self.get_parameter(name).value for name in default_values()}
        for p in changed:
            if p.name in values:
                values[p.name] = p.value
        return values

    def _validate_parameters(self, params: list[Parameter]) -> SetParametersResult:
        if not self.configured:  # configure validates them all together
            return SetParametersResult(successful=True)
        try:
            self.world_settings(self._values(params))
        except Exception as exc:  # ParameterError, or anything else a value can cause
            self.say("warn", f"parameter change refused: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params: list[Parameter]) -> None:
        if not self.configured or self._cache is None:
            return
        try:
            with self._cv:  # not between ~/obstacles and its settings
                old = self.settings
                new = self.settings = self.world_settings(self._values(), check=False)
            names = ", ".join(p.name for p in params)
            if new.cache_key != old.cache_key:
                self._cache = cache_of(new)
            if new.robot.key() != old.robot.key():
                self._cache.invalidate()
                with self._cv:
                    pending = len(self._segment_timers)
                self.cancel_segments()  # planned for the old robot or world: not sent
                cancelled = (f"; {pending} trajectory segment(s) not sent yet cancelled"
                             if pending else "")
                self.say("info", f"robot parameters changed ({names}): FW cache "
                                 f"invalidated{cancelled}")
            if new.fw_key != old.fw_key or new.map_resolution != old.map_resolution:
                with self._cv:
                    self._request_build_locked(f"parameters changed ({names})")
            if new.diagnostics_period != old.diagnostics_period and self._diag_timer:
                self.destroy_timer(self._diag_timer)
                self._diag_timer = self.create_timer(new.diagnostics_period,
                                                     self.publish_diagnostics,
                                                     callback_group=self._group_timers)
        except Exception as exc:
            self.bug("parameters", exc)

    # ------------------------------------------------------------- inputs
    @guarded("stance")
    def on_stance(self, msg: MultiDOFJointState) -> None:
        """A stance message: a new stance starts a build (the same one changes nothing)."""
        if not self.configured:
            return
        s = self.settings
        contacts = contacts_from_msg(msg, plane_tolerance=s.plane_tolerance)
        with self._cv:
            previous = self._stance
        stance = derive_stance(contacts, s.limbs, s.robot.L, s.wall_tolerance, previous)
        check_stance_geometry(stance, s.robot)
        with self._cv:
            stance = held_stance(stance, self._stance, self._recent, s.stance_tolerance,
                                 s.stance_hysteresis)
            if stance is self._stance:
                return
            self._stance = stance
            if stance in self._recent:
                self._recent.remove(stance)
            self._recent = [*self._recent, stance][-RECENT_STANCES:]
            self._pose = self._climb_poses.get(stance_key(stance), self.settings.pose)
            self._request_build_locked(
                f"stance {stance.chart} ({stance.left} at z={stance.y_left:.4f} m, "
                f"{stance.right} at z={stance.y_right:.4f} m, h={stance.h:.4f} m)")

    @guarded("load")
    def on_load(self, msg: WrenchStamped) -> None:
        """A load message: a new load starts a build (once there is a stance)."""
        if not self.configured:
            return
        W = self.settings.robot.W
        load = normalise_load(load_from_msg(msg, plane_tolerance=self.settings.plane_tolerance),
                              W)
        check_load(load, self.settings.robot)
        s = self.settings
        with self._cv:
            if near_load(load, self._load, W, s.load_tolerance_force, s.load_tolerance_moment):
                return
            self._load = load
            if self._stance is None:  # checked by the first stance's FW
                self.say("info", f"load {load_text(load, W)} noted; waiting for a stance")
                return
            self._request_build_locked(f"load {load_text(load, W)}")

    @guarded("holds")
    def on_holds(self, msg: PointCloud2) -> None:
        """``~/holds``: the holds climbs may stand on (an empty cloud: generated footholds
        again)."""
        if not self.configured:
            return
        s = self.settings
        holds = holds_from_cloud(msg, s.robot.L, s.wall_tolerance, s.plane_tolerance)
        self.check_holds_clear(holds)
        with self._cv:
            self._holds = holds if len(holds) else None
            active = self._active
        if not len(holds):
            self.say("info", "holds: empty cloud; climbs use footholds every "
                             f"{s.climb_foothold_spacing:g} m again")
            return
        mu = [h.mu for h in holds]
        self.say("info", f"holds: {len(holds.on('left'))} on the left wall, "
                         f"{len(holds.on('right'))} on the right, mu {min(mu):g}..{max(mu):g}; "
                         "climbs stand on them")
        if active is not None:
            self.publish(self.pub_markers,
                         lambda: markers_to_msg(self.scene(active), self._header(), clear=False))

    @guarded("joint_states")
    def on_joint_states(self, msg: JointState) -> None:
        """A joint state: kept for plans from the current configuration; one that shows the
        right limb in the other pose rebuilds the FW in that pose."""
        if not self.configured:
            return
        reading = joint_state_from_msg(msg)
        check_joint_names(reading, self.settings.limbs)
        with self._cv:
            held = self._stance
        check_loop(reading, held, self.settings.robot, self.settings.loop_tolerance)
        with self._cv:
            self._joint = reading
            self._cv.notify_all()
            stance, active, shown = self._stance, self._active, self._map_sheet
        if stance is None or not all(n in reading.names for n in stance.joint_names):
            return
        if (active is not None and active.job.generation == self._generation
                and shown != (active.job.generation, self.current_sheet(active))):
            self._publish_current_map(active)  # the robot moved onto the other sheet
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
        """A new generation and its build (the caller holds ``_cv``)."""
        if self._stance is None or self._builder is None:
            return
        self._generation += 1
        self._active = None
        if not self._serving:  # inactive: built when activated
            return
        job = Job(self._generation, self._stance, self._load, self._pose, self.settings)
        self.say("info", f"{why}: building FW (P={job.pose}, depth {job.settings.depth})")
        self._builder.submit(job)

    def _build(self, job: Job) -> None:
        """The builder's work: build ``job`` and deliver it, or report why not."""
        try:
            cache = self._cache
            if cache is None:  # cleaned up under the build
                return
            active = build_active(job, cache)
        except Exception as exc:
            with self._cv:
                if job.generation == self._generation:
                    self._build_error = (job.generation, f"{type(exc).__name__}: {exc}")
                    self._fault = f"FW build for {job.stance.chart} failed: {exc}"
                    self._cv.notify_all()
            if isinstance(exc, FwsError):
                self.refuse(f"FW build for {job.stance.chart}", exc)
            else:
                self.bug(f"FW build for {job.stance.chart}", exc)
            return
        self._deliver(active)

    def _refuse_load_locked(self, job: Job, note: str) -> None:
        """Report that ``job``'s load leaves nothing feasible (the caller holds ``_cv``)."""
        W = job.settings.robot.W
        self.count("inputs_refused")
        self.last_failure = (f"load {load_text(job.load, W)} makes every "
                             f"configuration of {job.stance.chart} infeasible")
        self.say("warn", f"load refused: {self.last_failure}{note}")

    def _deliver(self, active: Active) -> None:
        """Serve a finished build, unless it is stale or its load leaves nothing feasible
        (then the last good load is restored and built)."""
        job = active.job
        with self._cv:
            self.count("builds")
            self.count("cache_hits" if active.hit else "cache_misses")
            self.last_build_seconds = active.seconds
            bad_load = active.feasible == 0 and not same_load(job.load, self._good_load)
            if job.generation != self._generation or self._closing:
                self.count("stale_dropped")
                self.say("info", f"stale FW build for {job.stance.chart} dropped (a newer "
                                 "stance, load or parameter arrived)")
                if bad_load:  # superseded, but say what it showed
                    self._refuse_load_locked(job, " (already superseded)")
                return
            if bad_load:
                self._load = self._good_load
                kept = load_text(self._good_load, job.settings.robot.W)
                self._refuse_load_locked(job, f"; keeping load {kept}")
                self._request_build_locked("restoring the last good load")
                return
            if active.feasible > 0:
                self._good_load = job.load
            self._active = active
            self._build_error = None
            self._fault = ""
            self._cv.notify_all()
        c = active.fw.stats.count
        note = "" if active.feasible else " (no feasible configuration in this stance)"
        self.say("info", f"FW ready for {job.stance.chart}: {c.get('feasible', 0)} feasible, "
                         f"{c.get('infeasible', 0)} infeasible, {c.get('mixed', 0)} mixed cells, "
                         f"{'cache hit' if active.hit else 'built'} in {active.seconds:.3f} s"
                         f"{note}")
        self._publish_fw(active)
        self.publish_diagnostics()

    def _publish_fw(self, active: Active) -> None:
        """The latched outputs of a served FW: the map of each sheet, the map of the current
        configuration's sheet and the cells as markers."""
        for sheet, pub in self.pub_sheets.items():
            self.publish(pub, lambda sheet=sheet: occupancy_to_msg(active.grids[sheet],
                                                                   self._header()))
        self._publish_current_map(active)
        self.publish(self.pub_markers,
                     lambda: markers_to_msg(self.scene(active, cells=True), self._header()))

    def current_sheet(self, active: Active) -> str:
        """The sheet the robot's configuration is on (from its latest joint state; the
        ``left_elbow`` sheet before one, or when it does not fit the stance)."""
        with self._cv:
            reading = self._joint
        if reading is not None:
            try:
                q = q_from_reading(reading, active.stance, active.model,
                                   self.settings.loop_tolerance)
                return sheet_of(q)
            except FwsError:
                pass
        return active.sheet

    def current_grid(self, active: Active) -> OccupancyData:
        """The raster of :meth:`current_sheet`: what ``~/force_workspace`` and
        ``~/get_force_workspace`` give."""
        return active.grids[self.current_sheet(active)]

    def _publish_current_map(self, active: Active) -> None:
        """``~/force_workspace``: the current configuration's sheet (again if it changed)."""
        sheet = self.current_sheet(active)
        with self._cv:
            self._map_sheet = (active.job.generation, sheet)
        self.publish(self.pub_map, lambda: occupancy_to_msg(active.grids[sheet], self._header()))

    # ------------------------------------------------------------- waiting
    def wait_active(self, timeout: float | None = None) -> Active:
        """The FW of the current stance and load, waiting for a build up to ``timeout`` s
        (``build_timeout`` if None); PlanningError if there is none by then."""
        timeout = self.settings.build_timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        with self._cv, self._waiter("the FW being built") as wait:
            while True:
                if self._closing:
                    raise PlanningError("the node is shutting down", "shutdown")
                if not self._serving:
                    raise PlanningError(f"the planner is {self.lifecycle_state}, not active: "
                                        "activate it on ~/change_state", "inactive")
                if self._active is not None and self._active.job.generation == self._generation:
                    return self._active
                if self._build_error is not None and self._build_error[0] == self._generation:
                    raise PlanningError(f"the FW build failed: {self._build_error[1]}",
                                        "build_failed")
                left = deadline - time.monotonic()
                if left <= 0:
                    raise self._no_fw(timeout)
                wait(left)

    def _no_fw(self, timeout: float) -> PlanningError:
        """Why there is no FW after ``timeout`` s: no stance yet, or still building."""
        if self._stance is None:
            return PlanningError(f"no stance received on {self.resolve_topic_name('stance')} "
                                 f"within {timeout:g} s", "no_stance")
        return PlanningError(f"the FW for {self._stance.chart} is still being built "
                             f"after {timeout:g} s", "build_timeout")

    def _current_q(self, active: Active, deadline: float) -> np.ndarray:
        """The robot's joint coordinates (rad) in the active stance from its latest joint
        state, waiting for a first one until ``deadline`` (monotonic s)."""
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
    def _waiter(self, what: str) -> Iterator[Callable[[float], None]]:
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

    def close(self) -> None:
        """Stop the builder and release waiting requests (before destroy_node)."""
        with self._cv:
            self._closing = True
            self._serving = False
            self._cv.notify_all()
        self.cancel_segments()
        if self._builder is not None:
            self._builder.stop()


def make_node() -> PlannerNode:
    """The planner node, configured and activated if its ``autostart`` parameter is true."""
    node = PlannerNode()
    if node.autostart:
        node.start()
    else:
        node.say("info", "unconfigured: waiting for a lifecycle manager on "
                         f"{node.get_fully_qualified_name()}/change_state (autostart false)")
    return node


def main(argv: Sequence[str] | None = None) -> int:
    """Run the node until SIGINT or SIGTERM; the exit status (2: a parameter refused)."""
    limit_arenas()  # before the executor's threads: a burst's freed memory is not kept
    code = spin_main(make_node, argv, threads=EXECUTOR_THREADS, name=NODE_NAME)
    return leave_promptly(code, what=NODE_NAME)  # a plan in a service thread is abandoned


if __name__ == "__main__":
    sys.exit(main())

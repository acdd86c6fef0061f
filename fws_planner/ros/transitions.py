"""The planner node's lifecycle: what each transition of the managed node does.

:class:`Transitions` is a mixin of :class:`fws_planner.ros.node.PlannerNode` (before
:class:`rclpy.lifecycle.LifecycleNode` in its bases, whose callbacks it extends):

- ``configure`` validates every parameter (:func:`fws_planner.ros.settings.settings_from`),
  opens the FW cache, starts the builder and creates the outputs, the services and the
  diagnostics timer; a refused parameter fails the transition with one line;
- ``activate`` starts serving: the lifecycle publishers publish, the services plan, a
  stance that came while inactive builds its FW (the latched map of a FW already held is
  sent again);
- ``deactivate`` stops serving: every request is answered empty with the reason, nothing
  is built or published; the inputs are still read;
- ``cleanup`` and ``shutdown`` release the builder, the cache, the timer and the held
  stance, load and FW; ``shutdown`` works from any state. Publishers, subscriptions and
  services are made at the first configure and kept for the node's life (unconfigured they
  publish nothing, ignore their input and refuse requests): see :meth:`_release`.

:meth:`Transitions.start` (configure, then activate) is what ``autostart`` does.
"""

from __future__ import annotations

from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import OccupancyGrid, Path
from nav_msgs.srv import GetMap, GetPlan
from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState, MultiDOFJointState, PointCloud2
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from fws_planner.exceptions import FwsError
from fws_planner.ros.runtime import latched, reliable, service_queue
from fws_planner.ros.worker import Builder, cache_of
from msg_adapters.grid import SHEETS


class Transitions:
    """The lifecycle transitions of the planner node (a mixin; see the module)."""

    @property
    def configured(self) -> bool:
        """Whether the node is configured (inactive or active)."""
        return self._builder is not None

    def start(self) -> None:
        """configure, then activate (what ``autostart`` does); the ParameterError that
        failed configure, if it did."""
        self._starting = True  # a refusal is raised to main(), not logged twice
        try:
            configured = self.trigger_configure()
        finally:
            self._starting = False
        if configured != TransitionCallbackReturn.SUCCESS:
            exc = self.configure_error
            raise exc if isinstance(exc, FwsError) else FwsError(f"configure failed: {exc}")
        self.trigger_activate()

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Validate the parameters, open the cache, create outputs, services and timer."""
        try:  # the obstacles held stay (the latched ~/obstacles is not delivered again)
            self.settings = self.world_settings(self._values(), check=False)
        except Exception as exc:  # ParameterError, or anything else a value can cause
            self.configure_error = exc
            if not getattr(self, "_starting", False):
                self.say("error", f"configure refused: {exc}")
            return TransitionCallbackReturn.FAILURE
        self.configure_error = None
        self._cache = cache_of(self.settings)
        self._builder = Builder(self._build)
        self._reset_state()
        if not self._outputs:  # made once, at the first configure, and kept (see the module)
            self._create_outputs()
            self._create_inputs()
        self._diag_timer = self.create_timer(self.settings.diagnostics_period,
                                             self.publish_diagnostics,
                                             callback_group=self._group_timers)
        self.say("info", f"configured (depth {self.settings.depth}, weight "
                         f"{self.settings.weight}): activate to serve")
        return super().on_configure(state)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Serve: the outputs publish, the services plan, a stance held builds its FW."""
        ret = super().on_activate(state)  # the lifecycle publishers
        with self._cv:
            self._serving = True
            active = self._active
            if active is None and self._stance is not None:  # it came while inactive
                self._request_build_locked("activate")
        if active is not None:  # what a late subscriber of the latched outputs needs
            self._publish_fw(active)
        self.say("info", f"active: waiting for a stance on {self.resolve_topic_name('stance')}"
                 if active is None else f"active: serving the FW of {active.stance.chart}")
        return ret

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop serving: requests are answered empty with the reason, nothing is built or
        published (the inputs are still read, so activate starts from the robot's state)."""
        with self._cv:
            self._serving = False
            self._cv.notify_all()
        self.cancel_segments()  # the segments of a climb not sent yet are not sent
        self.say("info", "inactive: requests refused and nothing built until activate")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Release the builder, the cache, the timer and the held state."""
        self._release()
        self.say("info", "cleaned up: unconfigured")
        return super().on_cleanup(state)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Release everything, from any state."""
        self._release()
        self.say("info", "shut down: finalized")
        return super().on_shutdown(state)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """A transition raised: release everything and go back to unconfigured."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _release(self) -> None:
        """Stop serving and the builder, drop the timer, the cache and the held state.

        Publishers, subscriptions and services stay (unconfigured, they publish nothing,
        ignore what they get and refuse requests): rclpy's multi-threaded executor can
        fail when one with QoS events is destroyed while another thread builds its wait
        set ("cannot use Destroyable because destruction was requested"), which would end
        the node."""
        with self._cv:
            self._serving = False
            self._cv.notify_all()
        self.cancel_segments()
        if self._builder is not None:
            self._builder.stop()
            self._builder = None
        if self._diag_timer is not None:  # timers have no QoS events: safe to destroy
            self.destroy_timer(self._diag_timer)
            self._diag_timer = None
        self._cache = None
        self._reset_state()

    def _create_inputs(self) -> None:
        """The subscriptions; their callbacks ignore messages while unconfigured."""
        for kind, topic, callback, qos in (
                (MultiDOFJointState, "stance", self.on_stance, reliable()),
                (WrenchStamped, "load", self.on_load, reliable()),
                # best effort receives reliable and best-effort (sensor data) publishers
                (JointState, "joint_states", self.on_joint_states, qos_profile_sensor_data),
                # the holds a perception node publishes latched, as the design note says
                (PointCloud2, "~/holds", self.on_holds, latched()),
                # the world's obstacles, latched like the holds (msg_adapters.obstacles)
                (MarkerArray, "~/obstacles", self.on_obstacles, latched())):
            self.create_subscription(kind, topic, callback, qos,
                                     callback_group=self._group_inputs)

    @property
    def lifecycle_state(self) -> str:
        """The label of the current lifecycle state (``unconfigured``, ``active``, ...)."""
        return str(self._state_machine.current_state[1])

    def _create_outputs(self) -> None:
        """The lifecycle publishers and the services of the node's interface."""
        pub = self.create_lifecycle_publisher
        self.pub_trajectory = pub(JointTrajectory, "~/joint_trajectory", reliable())
        self.pub_map = pub(OccupancyGrid, "~/force_workspace", latched())
        self.pub_body_path = pub(Path, "~/body_path", latched())
        # a late subscriber gets the FW's cells and the latest plan on top of them
        self.pub_markers = pub(MarkerArray, "~/markers", latched(4))
        # one map per sheet of the left limb; ~/force_workspace is the current one's
        self.pub_sheets = {sheet: pub(OccupancyGrid, f"~/force_workspace/{sheet}", latched())
                           for sheet in SHEETS}
        self._outputs = [self.pub_trajectory, self.pub_map, self.pub_body_path,
                         self.pub_markers, *self.pub_sheets.values()]
        requests = service_queue()
        for kind, name, handler in ((GetPlan, "~/plan", self.srv_plan),
                                    (GetPlan, "~/plan_climb", self.srv_plan_climb),
                                    (GetMap, "~/get_force_workspace", self.srv_get_map)):
            self._outputs.append(self.create_service(kind, name, handler, qos_profile=requests,
                                                     callback_group=self._group_services))


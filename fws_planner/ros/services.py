"""The planner node's services, ``~/plan``, ``~/plan_climb`` and ``~/get_force_workspace``,
and what a served plan publishes (``~/joint_trajectory``, ``~/body_path``, ``~/markers``).

:class:`PlanServices` is a mixin of :class:`fws_planner.ros.node.PlannerNode`: its methods
use the node's settings, its FW cache, the FW being served (``wait_active``), the latest
joint state (``_current_q``), its publishers and its reporting (``say``, ``refuse``,
``bug``). Every plan is re-verified with :func:`fws_planner.planning.planner.verify_path`
before it leaves, and its chain checked against the walls and the obstacles by the
independent shapely route (:mod:`fws_planner.ros.recheck`); one that fails is not sent and
is logged as a bug. A request that fails
gets an empty plan (or map), the reason on ``~/status``.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from nav_msgs.msg import Path
from nav_msgs.srv import GetMap, GetPlan

from fws_planner.core import margin
from fws_planner.core.chain_geometry import binding_reference
from fws_planner.core.params import ClimberParams
from fws_planner.core.robot import BIND_NONE
from fws_planner.exceptions import FwsError, InputError, PlanningError
from fws_planner.planning import planner
from fws_planner.planning.chart_path import (
    BodyOf,
    ChartPath,
    assemble,
    body_from_joint_angles,
    retimed,
    trajectory_segments,
    transfer_gaps,
)
from fws_planner.planning.climb import climb_path, segment_of
from fws_planner.planning.stance import WORLD, Stance, chain, q_from_reading
from fws_planner.ros.inputs import stance_key
from fws_planner.ros.recheck import clash_text, first_clash, reference_params
from fws_planner.ros.worker import Active
from fws_planner.ros.world import world_parts
from msg_adapters.grid import occupancy_to_msg
from msg_adapters.markers import MarkerScene, hold_positions, markers_to_msg
from msg_adapters.paths import (
    Endpoint,
    PlanRequest,
    body_path_to_msg,
    chart_path_to_msg,
    plan_request_from_msg,
)
from msg_adapters.stamps import nanoseconds_from_time, time_after
from msg_adapters.trajectory import trajectory_to_msg

#: Stances whose climb-chosen pose the node remembers (the oldest are forgotten first).
CLIMB_POSES = 256
#: Times a request is planned again when the stance or load changed while it was planned.
REPLANS = 2
#: How long before its start a later trajectory segment of a plan is sent (s), at most half
#: the transfer before it: the segment before has ended by then.
SEGMENT_LEAD = 0.2
#: Configurations of each climb segment whose d* is checked again by the LP route.
LP_SAMPLES = 5


class VerificationError(Exception):
    """A plan that fails its own re-verification: never sent, logged as a bug."""


class PlanServices:
    """The service handlers and plan publishing of the planner node (a mixin)."""

    # ------------------------------------------------------------- handlers
    def srv_plan(self, req: GetPlan.Request, resp: GetPlan.Response) -> GetPlan.Response:
        """``~/plan``: a plan inside the current stance."""
        return self._serve("plan", self.plan_in_stance, req, resp)

    def srv_plan_climb(self, req: GetPlan.Request, resp: GetPlan.Response) -> GetPlan.Response:
        """``~/plan_climb``: a plan through stances to a body goal above the body."""
        return self._serve("plan_climb", self.plan_climb, req, resp)

    def srv_get_map(self, req: GetMap.Request, resp: GetMap.Response) -> GetMap.Response:
        """``~/get_force_workspace``: the current FW's body-space raster."""
        try:
            active = self.wait_active()
            resp.map = occupancy_to_msg(self.current_grid(active), self._header())
        except FwsError as exc:
            self.refuse("get_force_workspace", exc)
        except Exception as exc:
            self.bug("get_force_workspace", exc)
        return resp

    def _serve(self, what: str, fn: Callable[[PlanRequest, Active], ChartPath],
               req: GetPlan.Request, resp: GetPlan.Response) -> GetPlan.Response:
        """Answer a GetPlan request with ``fn``'s plan, published; an empty plan on failure."""
        resp.plan = Path()
        resp.plan.header = self._header()
        try:
            request = plan_request_from_msg(req, plane_tolerance=self.settings.plane_tolerance)
            cp, start = self._plan_held(what, fn, request)
            resp.plan = chart_path_to_msg(cp, self._header(), start=start)
            self.count("plans_served")
            self.say("info", f"{what}: {len(cp)} waypoints in {' -> '.join(cp.charts)}, body "
                             f"travel {cp.length_body:.3f} m, min d* {cp.min_d_star:.3g} N, "
                             f"{len(cp.transfers())} transfers, {cp.duration:.2f} s")
        except FwsError as exc:
            self.refuse(what, exc)
        except Exception as exc:  # VerificationError included: a bug, never sent
            resp.plan = Path()
            resp.plan.header = self._header()
            if self.closing:  # the node shut down under the request: not a bug
                self.refuse(what, PlanningError("the node is shutting down", "shutdown"))
                return resp
            self.count("plans_refused")
            self.bug(what, exc)
        return resp

    def _plan_held(self, what: str, fn: Callable[[PlanRequest, Active], ChartPath],
                   request: PlanRequest) -> tuple[ChartPath, Time | None]:
        """``fn``'s plan on the current FW, published only if the stance, load and pose it
        was planned for still hold when it is done (checked and published under the node's
        lock, so no new stance slips in between); planned again on the new FW up to
        :data:`REPLANS` times, else PlanningError ``(stance_changed)``. Also the plan's
        start (the node clock's, :meth:`_publish_plan`)."""
        for _ in range(REPLANS + 1):
            active = self.wait_active()
            cp = fn(request, active)
            with self._cv:
                used = self._holds_used.pop(id(cp), None)
                if self._closing:
                    raise PlanningError("the node is shutting down; nothing sent", "shutdown")
                if self._active is active:
                    return cp, self._publish_plan(cp, used)
                now = self._stance.chart if self._stance is not None else "none"
            self.say("info", f"{what}: the stance, load or pose changed while planning (planned "
                             f"in {active.stance.chart} h={active.stance.h:.4f} m, generation "
                             f"{active.job.generation}; now {now}, generation "
                             f"{self._generation}): planning again on the new FW")
        raise PlanningError(f"the stance, load or pose changed while planning, "
                            f"{REPLANS + 1} times in a row; nothing sent", "stance_changed")

    # ------------------------------------------------------------- planning
    def _endpoint_q(self, active: Active, e: Endpoint, what: str) -> np.ndarray:
        """The joint coordinates (rad) of a request's start or goal in the active stance."""
        st = active.stance
        if e.is_world:
            return planner.resolve_body(active.fw, (e.x, e.y), self.settings.left_elbow,
                                        y_offset=st.y_left)
        unknown = [n for n in e.chart if n not in self.settings.limbs]
        if unknown:
            raise InputError(f"{what} frame {e.frame!r} names unknown limbs {unknown}; known "
                             f"limbs: {list(self.settings.limbs)}")
        if e.frame != st.chart:
            raise InputError(f"{what} is in chart {e.frame!r} but the current stance is "
                             f"{st.chart!r}")
        return np.array([e.x, e.y], dtype=float)

    def _start_q(self, active: Active, request: PlanRequest, deadline: float) -> np.ndarray:
        """The request's start, or the robot's configuration from its joint state."""
        if request.start is None:
            return self._current_q(active, deadline)
        return self._endpoint_q(active, request.start, "start")

    def plan_in_stance(self, request: PlanRequest, active: Active | None = None) -> ChartPath:
        """The plan of one request inside the stance of ``active`` (the current FW if None;
        raises FwsError)."""
        t0 = time.monotonic()
        active = self.wait_active() if active is None else active
        s = self.settings
        start = self._start_q(active, request, t0 + s.build_timeout)
        goal = self._endpoint_q(active, request.goal, "goal")
        path = planner.plan(active.fw, start, goal, weight=s.weight, alpha=s.alpha,
                            spacing=s.spacing, tolerance=float(request.tolerance),
                            y_offset=active.stance.y_left)
        if not path.certified:  # only plans whose every segment is proven feasible leave
            raise PlanningError(f"plan in {active.stance.chart} is not certified: a segment "
                                "leaves the cells proven feasible; not sent", "not_certified")
        qs = np.array([w.q for w in path.waypoints], dtype=float)
        self._verify(active.model, qs, active.stance.chart)
        _verify_geometry(active.job.settings.robot, active.stance, active.model, qs)
        seg = segment_of(active.stance, active.model, path.waypoints)
        cp = assemble([replace(seg, body_of=carried_body(active.model))], s.law)
        if path.goal_adjusted:
            off = path.stats.get("goal_offset_body", math.nan)
            self.say("info", f"goal adjusted to the nearest feasible one, {off:.4f} m away")
        return cp

    def _verify(self, model: Any, qs: np.ndarray, chart: str) -> float:
        """min d* (N) of the path ``qs`` (rad) afresh; VerificationError if it is not > 0."""
        d = planner.verify_path(model, qs, self.settings.verify_samples)
        if not d > 0:
            raise VerificationError(f"plan in {chart} failed re-verification (min d* "
                                    f"{d:.4g} N <= 0 on a sampled segment); not sent")
        return d

    def plan_climb(self, request: PlanRequest, active: Active | None = None) -> ChartPath:
        """A multi-stance plan to a body goal above the stance of ``active`` (the current FW
        if None; raises FwsError)."""
        active = self.wait_active() if active is None else active
        deadline = time.monotonic() + self.settings.build_timeout
        if not request.goal.is_world:
            raise InputError(f"plan_climb needs a goal in {WORLD!r} (a body position), got "
                             f"{request.goal.frame!r}")
        start = self._start_q(active, request, deadline)
        with self._cv:
            holds = self._holds
        world = active.job.settings.robot  # the world the FW was built in (walls' frame)
        cp, parts = climb_path(active.model, active.stance, start,
                               (request.goal.x, request.goal.y), request.tolerance,
                               self.settings.climb_options(), self._cache, holds=holds,
                               obstacles=world.obstacles)
        # timed again with the body the joints carry in each stance (the gait times it
        # with the waypoints' body positions only)
        cp = retimed(cp, self.settings.law, [carried_body(model) for _stance, model in parts])
        self._verify_climb(cp, parts, world)
        with self._cv:
            L = self.settings.robot.L
            self._holds_used[id(cp)] = np.unique(np.array(
                [xy for stance, _m in parts for xy in ((0.0, stance.y_left),
                                                       (L, stance.y_right))],
                dtype=float).reshape(-1, 2), axis=0)  # the places the climb stands on
            for stance, model in parts:
                self._climb_poses[stance_key(stance)] = model.pose
            while len(self._climb_poses) > CLIMB_POSES:  # bounded: the oldest go first
                self._climb_poses.pop(next(iter(self._climb_poses)))
        return cp

    def _verify_climb(self, cp: ChartPath, parts: list, world: ClimberParams) -> None:
        """Every segment of a climb in its own stance (its chain against ``world``'s walls
        and obstacles too), both sides of every transfer, and the transfers' body
        positions (VerificationError)."""
        segments = cp.segments()
        if len(segments) != len(parts):
            raise VerificationError(f"climb has {len(segments)} segments for {len(parts)} "
                                    "stances; not sent")
        for (first, last), (stance, model) in zip(segments, parts):
            qs = np.array([p.q for p in cp.points[first:last + 1]], dtype=float)
            self._verify(model, np.unwrap(qs, axis=0), stance.chart)
            _verify_lp(model, qs, stance.chart)
            _verify_geometry(world, stance, model, qs)
        for k, i in enumerate(cp.transfers()):  # both sides of each transfer, afresh
            for side, (_st, model) in ((cp.points[i], parts[k]), (cp.points[i + 1], parts[k + 1])):
                self._verify(model, np.array([side.q]), side.chart)
                _verify_lp(model, np.array([side.q]), side.chart)
        gaps = transfer_gaps(cp)
        if gaps and max(gaps) > 1e-6:
            raise VerificationError(f"climb transfers are inconsistent (body jumps "
                                    f"{max(gaps):.3g} m)")

    # ------------------------------------------------------------- publishing
    def _publish_plan(self, cp: ChartPath, holds_used: np.ndarray | None = None) -> Time:
        """A served plan's trajectory segments, body path and markers; the plan's start (the
        node clock's now): the first segment's stamp is zero (start on receipt), each next
        one's and every body-path pose's the start plus its time from the start (to the
        nanosecond). The segments carry ``effort`` only if ``trajectory_effort``; the
        markers show ``holds_used`` (planar (x, y) m: a climb's contact places)."""
        now = self.get_clock().now().to_msg()
        effort = self.settings.trajectory_effort
        self.cancel_segments()  # a new plan replaces what an older one still had to send
        segments = trajectory_segments(cp)
        for k, seg in enumerate(segments):
            stamp = Time() if k == 0 else time_after(now, seg.start)
            msg = trajectory_to_msg(seg, stamp, effort=effort)
            if k == 0:
                self.pub_trajectory.publish(msg)
                continue
            # a controller replaces its trajectory with each message it gets: a later
            # segment goes out when it is due (a little ahead), once the one before is done
            prev = segments[k - 1]
            gap = seg.start - (prev.start + float(prev.times[-1]))
            due = seg.start - min(SEGMENT_LEAD, max(gap, 0.0) / 2)  # s after ``now``
            self._schedule_segment(msg, nanoseconds_from_time(time_after(now, due)))
        self.pub_body_path.publish(body_path_to_msg(cp, self._header(), start=now))
        with self._cv:
            active = self._active
        if active is not None:
            bodies = np.array([p.body for p in cp.points], dtype=float)
            transfers = np.array([cp.points[i].body for i in cp.transfers()],
                                 dtype=float).reshape(-1, 2)
            scene = self.scene(active, path=bodies, transfers=transfers,
                               holds_used=holds_used).with_path_sheets(
                active.sheets([p.q for p in cp.points]))
            self.pub_markers.publish(markers_to_msg(scene, self._header(), clear=False))
        return now

    def _schedule_segment(self, msg: Any, due_ns: int) -> None:
        """Publish the trajectory ``msg`` on ``~/joint_trajectory`` at ``due_ns`` (the node
        clock's time, ns): the delay is taken from the clock now, so the time spent
        building the plan's other messages does not push the segment late."""
        delay = (due_ns - self.get_clock().now().nanoseconds) * 1e-9
        timer = threading.Timer(max(delay, 0.0), self._send_segment, args=(msg,))
        timer.daemon = True
        with self._cv:
            self._segment_timers.append(timer)
        timer.start()

    def _send_segment(self, msg: Any) -> None:
        with self._cv:
            me = threading.current_thread()
            self._segment_timers = [t for t in self._segment_timers if t is not me]
            if not self._serving:
                return
        self.publish(self.pub_trajectory, lambda: msg)

    def cancel_segments(self) -> None:
        """Forget the trajectory segments not sent yet (a new plan, deactivate, close)."""
        with self._cv:
            timers, self._segment_timers = self._segment_timers, []
        for t in timers:
            t.cancel()

    def scene(self, active: Active, path: np.ndarray | None = None,
              transfers: np.ndarray | None = None, cells: bool = False,
              holds_used: np.ndarray | None = None) -> MarkerScene:
        """The ~/markers scene: the FW's cells (if ``cells``), a plan's body path and
        transfer points (world, m), the robot as its joint state shows it, the holds of
        ``~/holds`` (coloured by coefficient) with those a climb uses, and the world the
        FW was built in: its solid walls and obstacles."""
        robot = np.zeros((0, 2))
        with self._cv:
            reading, holds = self._joint, self._holds
        if reading is not None:
            try:
                q = q_from_reading(reading, active.stance, active.model,
                                   self.settings.loop_tolerance)
                robot = chain(active.model, active.stance, q).polyline()
            except FwsError:
                pass
        L = self.settings.robot.L
        walls, obstacles = world_parts(active.job.settings.robot, active.stance, holds)
        return MarkerScene(cells=active.scene_cells if cells else {},
                           cell_size=active.scene_cell_size,
                           path=np.zeros((0, 2)) if path is None else path,
                           transfers=np.zeros((0, 2)) if transfers is None else transfers,
                           robot=robot,
                           holds=hold_positions(holds, L) if holds else np.zeros((0, 2)),
                           hold_mu=np.array([h.mu for h in holds]) if holds else np.zeros(0),
                           holds_used=np.zeros((0, 2)) if holds_used is None else holds_used,
                           walls=walls, obstacles=obstacles)


def carried_body(model: Any) -> BodyOf:
    """The body positions (m, stance frame) the pair's joint angles carry in ``model``'s
    stance (the time law bounds the body's speed there)."""
    p = model.params
    return body_from_joint_angles(p.a, p.b, p.L, p.h)


def lp_margin(model: Any, qs: np.ndarray, samples: int = LP_SAMPLES) -> float:
    """The smallest d* (N) at up to ``samples`` of the configurations ``qs`` (rad, evenly
    spread, the first and the last included) by the LP route
    (:func:`fws_planner.core.margin.d_star_highs`), independent of the closed form the
    planner and :func:`~fws_planner.planning.planner.verify_path` use; -inf where a
    configuration is out of reach, outside its joint ranges, or its chain touches a wall,
    an obstacle or the other limb by the shapely route
    (:func:`~fws_planner.core.chain_geometry.binding_reference`)."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    idx = np.unique(np.linspace(0, len(qs) - 1, min(samples, len(qs))).round().astype(int))
    worst = math.inf
    for q in qs[idx]:
        if not (model.reach(q) > 0 and model.joint_ok(q)):
            return -math.inf
        J1, X2, J3 = (np.asarray(v, dtype=float) for v in model.points(q))
        if binding_reference(J1, X2, J3, model.params) != BIND_NONE:
            return -math.inf
        G, R = model.rows(q)
        worst = min(worst, margin.d_star_highs(np.asarray(G, dtype=float),
                                               np.asarray(R, dtype=float)))
    return worst


def _verify_lp(model: Any, qs: np.ndarray, chart: str) -> None:
    """VerificationError if :func:`lp_margin` of ``qs`` in ``chart`` is not > 0."""
    d = lp_margin(model, qs)
    if not d > 0:
        raise VerificationError(f"plan in {chart} failed re-verification by the LP route "
                                f"(min d* {d:.4g} N <= 0 on a subsample); not sent")


def _verify_geometry(world: ClimberParams, stance: Stance, model: Any, qs: np.ndarray) -> None:
    """VerificationError if the chain of ``model`` touches a wall, an obstacle of
    ``world`` (walls' frame, moved into ``stance``'s) or the other limb at a waypoint of
    ``qs`` (rad) or the middle of a segment, by the independent shapely route
    (:func:`fws_planner.ros.recheck.first_clash`)."""
    clash = first_clash(model, reference_params(world, stance, model), qs)
    if clash is not None:
        raise VerificationError(f"plan in {stance.chart} failed the geometric re-check: "
                                f"{clash_text(clash, len(qs))}; not sent")

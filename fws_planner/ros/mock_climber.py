"""A mock climber for the planner node (``python -m fws_planner.mock_climber``).

It is the robot of the integration tests and the demo. With no arguments it reads the
shared robot and its own section of config/fws_planner.yaml (or the same values built in):
the Table 1 climber with limb1 on the left wall and limb2 on the right one at y = 0, its
body at (0.20, 0.15) m, where planning succeeds, so that ``python -m fws_planner.node`` and
``python -m fws_planner.mock_climber`` alone make a working pair.

Publishes ``stance`` (sensor_msgs/MultiDOFJointState, on start, every ``stance_period``
and at every transfer), ``load`` (geometry_msgs/WrenchStamped: its weight) and
``joint_states`` (sensor_msgs/JointState: the three joints of the active pair, at
``rate``). Subscribes to the planner's trajectory (``trajectory_topic``, by default
``fws_planner/joint_trajectory``) and executes it as a position-interface
joint_trajectory_controller does: with ``velocities``, each joint follows the cubic Hermite
curve through the points (:func:`fws_planner.planning.chart_path.hermite_at`), and the
configuration is the one those angles carry
(:func:`fws_planner.planning.stance.q_from_joint_angles`); without, the points' joint
coordinates are interpolated linearly in time. ``effort`` is ignored. A segment in another
chart is a transfer: the limb that stays keeps its links, the placed limb's contact follows
from the new joint angles (:func:`fws_planner.planning.stance.stance_after_transfer`), and
the new stance is published.

Every name is relative, so ``--ros-args -r __ns:=/robot1`` given to the planner and the
mock alike moves the pair as a whole (the mock's topics under ``/robot1``, the planner's
trajectory at ``/robot1/fws_planner/joint_trajectory``).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState, MultiDOFJointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory

from fws_planner.core.angles import wrap_angle
from fws_planner.core.climber import PlanarClimber
from fws_planner.exceptions import FwsError, InputError, ParameterError
from fws_planner.planning.chart_path import TrajectorySegment, hermite_at, unwrap
from fws_planner.planning.stance import (
    LIMBS,
    Stance,
    chain,
    parse_chart,
    pose_from_joint_angles,
    q_from_joint_angles,
    reading_of,
    stance_after_transfer,
)
from fws_planner.ros.inputs import chart_limbs
from fws_planner.ros.runtime import latched, spin_main
from fws_planner.ros.settings import ROBOT_DEFAULTS, declare_parameters, robot_params
from msg_adapters.contacts import contacts_to_msg
from msg_adapters.joints import joint_state_to_msg
from msg_adapters.load import load_to_msg
from msg_adapters.trajectory import trajectory_from_msg

NODE_NAME = "fws_mock_climber"
#: Distance (rad) between the configuration and a segment's first point beyond which the
#: mock warns, and the largest body displacement (m) of a transfer it accepts.
MAX_START_JUMP, MAX_TRANSFER_MOVE = 0.05, 1e-3

#: The mock's own parameters: name -> (default, description).
MOCK_DEFAULTS = {
    "limbs": (list(LIMBS), "names of the robot's limbs"),
    "pose": (1, "pose P of the right limb: 1 elbow-down, 2 elbow-up"),
    "left_elbow": ("down", "branch of the left limb for start_body: down or up"),
    "stance.left_limb": (LIMBS[0], "limb on the left wall at start"),
    "stance.right_limb": (LIMBS[1], "limb on the right wall at start"),
    "stance.y_left": (0.0, "height of the left contact in world (m)"),
    "stance.y_right": (0.0, "height of the right contact in world (m)"),
    "start_body": ([0.20, 0.15], "body position at start, in world (m)"),
    "rate": (25.0, "joint_states rate and execution step (Hz)"),
    "stance_period": (1.0, "period of stance and load messages (s)"),
    "trajectory_topic": ("fws_planner/joint_trajectory",
                         "the planner's trajectory topic (relative: in the mock's namespace)"),
    "loop_tolerance": (0.002, "largest loop-closure error accepted in a trajectory (m)"),
    "wall_tolerance": (0.005, "largest distance of a placed contact from its wall (m)"),
}


@dataclass
class Motion:
    """A received trajectory segment, waiting or running. ``start`` is absolute (s)."""

    start: float
    segment: TrajectorySegment
    qs: np.ndarray | None = None
    angles: np.ndarray | None = None  # the points' joint angles, continuous (rad)


class MockClimber(Node):
    """Publishes a robot's stance, load and joint state; executes trajectories."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        declare_parameters(self, NODE_NAME, MOCK_DEFAULTS)
        p = self.get_parameter
        self.robot = robot_params({k: p(f"robot.{k}").value for k in ROBOT_DEFAULTS})
        self.limbs = tuple(p("limbs").value)
        self.pose = int(p("pose").value)
        self.loop_tolerance = float(p("loop_tolerance").value)
        self.wall_tolerance = float(p("wall_tolerance").value)
        left, right = p("stance.left_limb").value, p("stance.right_limb").value
        for limb in (left, right):
            if limb not in self.limbs:
                raise ParameterError("stance", limb, f"not one of the limbs {list(self.limbs)}")
        self.stance = Stance(left, right, float(p("stance.y_left").value),
                             float(p("stance.y_right").value))
        self.model = self._model(self.stance, self.pose)
        body = [float(v) for v in p("start_body").value]
        if len(body) != 2:
            raise ParameterError("start_body", body, "give two numbers (x, y) in m")
        q = self.model.ik_body(self.stance.to_stance_frame(body), elbow=p("left_elbow").value)
        if not np.all(np.isfinite(q)) or float(self.model.reach(q)) <= 0:
            raise ParameterError("start_body", body, f"out of reach in {self.stance.chart}")
        self.q = np.asarray(q, dtype=float)
        self.queue: list[Motion] = []
        self.current: Motion | None = None
        self.transfers = 0

        self.pub_stance = self.create_publisher(MultiDOFJointState, "stance", latched())
        self.pub_load = self.create_publisher(WrenchStamped, "load", latched())
        self.pub_joints = self.create_publisher(JointState, "joint_states", 10)
        self.create_subscription(JointTrajectory, p("trajectory_topic").value,
                                 self.on_trajectory, 10)
        self.create_timer(1.0 / float(p("rate").value), self.step)
        self.create_timer(float(p("stance_period").value), self.publish_stance)
        self.publish_stance()
        self.get_logger().info(f"mock climber in {self.stance.chart}, body at "
                               f"{np.round(body, 4).tolist()} m")

    def _model(self, stance: Stance, pose: int) -> PlanarClimber:
        return PlanarClimber(stance.params_for(self.robot), pose=pose)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _header(self) -> Header:
        h = Header()
        h.stamp = self.get_clock().now().to_msg()
        return h

    # ------------------------------------------------------------- publishing
    def publish_stance(self) -> None:
        """Publish the stance (contacts in ``world``) and the load (the weight, N)."""
        try:
            self.pub_stance.publish(contacts_to_msg(self.stance.contacts(self.robot.L),
                                                    self._header()))
            self.pub_load.publish(load_to_msg(self.robot.force, self._header()))
        except Exception as exc:
            self.get_logger().error(f"cannot publish the stance: {exc}")

    def publish_joints(self) -> None:
        """Publish the joint angles (rad) of the active pair."""
        self.pub_joints.publish(joint_state_to_msg(reading_of(self.stance, self.model, self.q),
                                                   self._header()))

    # ------------------------------------------------------------- trajectories
    def on_trajectory(self, msg: JointTrajectory) -> None:
        """Queue a trajectory segment (one starting at 0 replaces what is queued)."""
        try:
            seg = trajectory_from_msg(msg)
            if chart_limbs(seg.chart, self.limbs) is None:
                raise InputError(f"trajectory in frame {seg.chart!r}, not a chart of my limbs")
            if seg.positions.shape[1] != 3:
                raise InputError("trajectory must give the three joints of the pair")
            now = self._now()
            if seg.start <= 0.0:
                self.queue = [Motion(now, seg)]
                self.current = None
            else:
                self.queue = [m for m in self.queue if m.start < seg.start]
                self.queue.append(Motion(seg.start, seg))
            self.get_logger().info(f"trajectory of {len(seg.times)} points in {seg.chart}, "
                                   f"{seg.times[-1]:.2f} s")
        except FwsError as exc:
            self.get_logger().warning(f"trajectory refused: {exc}")
        except Exception as exc:
            self.get_logger().error(f"trajectory refused (bug): {type(exc).__name__}: {exc}")

    def _begin(self, m: Motion) -> None:
        """Start a segment: checked first (InputError: dropped, nothing changed), then the
        stance of a transfer committed and published. A transfer that would move the body by
        more than MAX_TRANSFER_MOVE is refused (it is a plan for another stance than the
        mock's); a segment starting more than MAX_START_JUMP from the current configuration
        is only warned about (the planner's joint state lags the mock's by a message or
        two) and starts with a jump."""
        seg = m.segment
        left, right = parse_chart(seg.chart)
        stance, model, body = self.stance, self.model, None
        if seg.chart != self.stance.chart:
            here = chain(self.model, self.stance, self.q)
            body = here.body
            stance = stance_after_transfer(self.stance, here, left, right, seg.positions[0],
                                           self.robot.a, self.robot.b, self.robot.L,
                                           self.wall_tolerance)
            probe = self._model(stance, self.model.pose)
            pose = pose_from_joint_angles(probe, seg.positions[0], self.loop_tolerance)
            model = self._model(stance, pose or self.model.pose)
        qs = np.array([q_from_joint_angles(model, th, self.loop_tolerance)
                       for th in seg.positions])
        qs = np.unwrap(qs, axis=0)  # continuous through the +-pi seam
        start = self.q
        if body is not None:  # the same body position, now written in the new chart
            moved = float(np.hypot(*(stance.to_world(model.body_position(qs[0])) - body)))
            if moved > MAX_TRANSFER_MOVE:
                raise InputError(f"transfer to {stance.chart} would move the body by "
                                 f"{moved:.4f} m")
            start = wrap_angle(qs[0])
        qs += np.round((start - qs[0]) / (2 * np.pi)) * 2 * np.pi  # start next to here
        jump = float(np.max(np.abs(qs[0] - start)))
        if jump > MAX_START_JUMP:  # the planner's joint state lagged: jump, and say so
            self.get_logger().warning(f"trajectory starts {jump:.3f} rad from where I am")
        if body is not None:
            self.stance, self.model, self.q = stance, model, start
            self.transfers += 1
            self.publish_stance()
            self.get_logger().info(f"transfer to {stance.chart} (contacts at y = "
                                   f"{stance.y_left:.4f}, {stance.y_right:.4f} m, "
                                   f"P={self.model.pose})")
        m.qs = qs
        m.angles = unwrap(seg.positions)

    def step(self) -> None:
        """One execution step (the ``rate`` timer): start or advance a segment, publish."""
        try:
            now = self._now()
            if self.current is None and self.queue and self.queue[0].start <= now:
                m = self.queue.pop(0)
                try:
                    self._begin(m)
                    self.current = m
                except FwsError as exc:
                    self.get_logger().warning(f"trajectory segment dropped: {exc}")
                    self.queue.clear()
            if self.current is not None:
                m = self.current
                t = now - m.start
                times = m.segment.times
                if t >= times[-1]:
                    q = m.qs[-1]
                    self.current = None
                    self.get_logger().info(f"segment in {m.segment.chart} done")
                else:
                    q = self._at(m, t)
                self.q = wrap_angle(q)
            self.publish_joints()
        except Exception as exc:
            self.get_logger().error(f"step failed: {type(exc).__name__}: {exc}")


    def _at(self, m: Motion, t: float) -> np.ndarray:
        """The configuration (rad) ``t`` s into the running segment: what the joints'
        cubic Hermite curves carry (linear in q without velocities, or where the angles
        between two points do not close the loop within ``loop_tolerance``)."""
        seg = m.segment
        if seg.velocities is not None and m.angles is not None:
            th = hermite_at(seg.times, m.angles, seg.velocities, t)
            try:
                return q_from_joint_angles(self.model, th, self.loop_tolerance)
            except InputError as exc:
                self.get_logger().warning(f"interpolating linearly in q: {exc}")
        return np.array([np.interp(t, seg.times, m.qs[:, j]) for j in range(2)])


def main(argv: Sequence[str] | None = None) -> int:
    """Run the mock climber until SIGINT or SIGTERM; the exit status."""
    return spin_main(MockClimber, argv, threads=2)


if __name__ == "__main__":
    sys.exit(main())

"""The rules ros2_controllers' joint_trajectory_controller applies to an incoming
trajectory, in pure Python: a test helper, not product code.

Transcribed from ``JointTrajectoryController::validate_trajectory_msg`` and
``validate_trajectory_point_field`` (ros-controls/ros2_controllers, branch jazzy, commit
ed360c97d6e9, joint_trajectory_controller/src/joint_trajectory_controller.cpp; humble
differs only in refusing ``effort`` always and in the order of the checks). Both the topic
callback and the action's goal callback reject a trajectory these rules refuse. The
checks, in the source's order:

1. without ``allow_partial_joints_goal``: as many joint names as the controller's joints;
2. joint names not empty; 3. points not empty;
4. every joint name one of the controller's ``joints``;
5. without ``allow_nonzero_velocity_at_trajectory_end`` (jazzy default false): every
   velocity of the last point within float epsilon of zero;
6. a non-zero ``header.stamp``: stamp + the last ``time_from_start`` not before now;
7. for every point: ``time_from_start`` strictly greater than the previous point's (the
   first is not checked); ``positions`` of the joint names' size, ``velocities`` and
   ``accelerations`` empty or of that size (with ``allow_integration_in_goal_trajectories``:
   not all three empty, each given one of that size); ``effort`` empty unless the
   controller has an effort command interface.

The controller does not check for NaN or infinity, nor for a joint named twice;
:func:`sanity_violations` adds those (a controller would follow such a trajectory).

Example
-------
>>> from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
>>> msg = JointTrajectory(joint_names=["a"], points=[JointTrajectoryPoint(positions=[0.0])])
>>> violations(msg, Controller(("a", "b"), allow_partial_joints_goal=True), now_ns=0)
[]
>>> msg.points[0].effort = [1.0]
>>> for line in violations(msg, Controller(("a", "b")), now_ns=0):
...     print(line)
joints on incoming trajectory don't match the controller joints (1 of 2)
point 0: effort given but the controller has no effort command interface
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from trajectory_msgs.msg import JointTrajectory

#: std::numeric_limits<float>::epsilon(), the controller's zero end velocity.
FLOAT_EPSILON = float(np.finfo(np.float32).eps)


@dataclass(frozen=True)
class Controller:
    """The parameters of a joint_trajectory_controller that the rules read.

    Attributes
    ----------
    joints: the controller's ``joints``.
    allow_partial_joints_goal, allow_nonzero_velocity_at_trajectory_end,
    allow_integration_in_goal_trajectories: the parameters of those names (jazzy defaults).
    has_effort_command_interface: ``command_interfaces`` include ``effort``.
    """

    joints: tuple[str, ...]
    allow_partial_joints_goal: bool = False
    allow_nonzero_velocity_at_trajectory_end: bool = False
    allow_integration_in_goal_trajectories: bool = False
    has_effort_command_interface: bool = False


def _ns(d) -> int:
    """A Time or Duration in nanoseconds (rclcpp's int64)."""
    return int(d.sec) * 1_000_000_000 + int(d.nanosec)


def _field(n: int, values, name: str, i: int, allow_empty: bool) -> str | None:
    if allow_empty and len(values) == 0:
        return None
    if len(values) != n:
        return f"point {i}: mismatch between joint_names size ({n}) and {name} ({len(values)})"
    return None


def violations(msg: JointTrajectory, controller: Controller, now_ns: int) -> list[str]:
    """Why ``controller`` would refuse ``msg`` received at ``now_ns`` (its clock, ns); [] if
    it accepts it. The source returns at the first failure; all are listed here, in its
    order (the first is what the controller would log)."""
    out: list[str] = []
    names = list(msg.joint_names)
    pts = list(msg.points)
    if not controller.allow_partial_joints_goal and len(names) != len(controller.joints):
        out.append(f"joints on incoming trajectory don't match the controller joints "
                   f"({len(names)} of {len(controller.joints)})")
    if not names:
        out.append("empty joint names on incoming trajectory")
    if not pts:
        out.append("empty trajectory received")
        return out
    out += [f"incoming joint {n} doesn't match the controller's joints"
            for n in names if n not in controller.joints]
    if not controller.allow_nonzero_velocity_at_trajectory_end:
        out += [f"velocity {i} of the last point is not zero: {v!r}"
                for i, v in enumerate(pts[-1].velocities) if abs(v) > FLOAT_EPSILON]
    start = _ns(msg.header.stamp)
    if start != 0 and start + _ns(pts[-1].time_from_start) < now_ns:
        out.append(f"non-zero start time ({start} ns) that ends in the past (now {now_ns} ns)")
    previous = 0
    n = len(names)
    for i, p in enumerate(pts):
        t = _ns(p.time_from_start)
        if i > 0 and t <= previous:
            out.append(f"time between points {i - 1} and {i} is not strictly increasing "
                       f"({previous} ns, {t} ns)")
        previous = t
        if controller.allow_integration_in_goal_trajectories:
            if not (len(p.positions) or len(p.velocities) or len(p.accelerations)):
                out.append(f"point {i}: no position, velocity or acceleration")
            errors = [_field(n, v, name, i, False) for v, name in
                      ((p.positions, "positions"), (p.velocities, "velocities"),
                       (p.accelerations, "accelerations")) if len(v)]
        else:
            errors = [_field(n, p.positions, "positions", i, False),
                      _field(n, p.velocities, "velocities", i, True),
                      _field(n, p.accelerations, "accelerations", i, True)]
        out += [e for e in errors if e]
        if not controller.has_effort_command_interface and len(p.effort):
            out.append(f"point {i}: effort given but the controller has no effort command "
                       "interface")
    return out


def sanity_violations(msg: JointTrajectory) -> list[str]:
    """What the controller does not check but would follow blindly: a non-finite value in
    any point, a joint named twice."""
    out = []
    if len(set(msg.joint_names)) != len(msg.joint_names):
        out.append(f"a joint named twice: {list(msg.joint_names)}")
    for i, p in enumerate(msg.points):
        for name in ("positions", "velocities", "accelerations", "effort"):
            if not all(math.isfinite(v) for v in getattr(p, name)):
                out.append(f"point {i}: non-finite {name}")
    return out

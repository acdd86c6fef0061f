"""``~/joint_trajectory``: trajectory_msgs/JointTrajectory <-> TrajectorySegment.

One message per stance segment of a plan, made to pass ros2_controllers'
joint_trajectory_controller (``validate_trajectory_msg``) for a position-interface
controller of the robot's joints with ``allow_partial_joints_goal``: ``header.frame_id`` is
the segment's chart, ``joint_names`` the pair's joints 1..3, every point gives
``positions`` (rad, continuous along the segment) and ``velocities`` (rad/s, zero at the
first and the last point) for each joint and no ``accelerations``; ``effort`` (the torques,
N m) only when asked for (``effort=True``: a controller with an effort command interface;
any other refuses a trajectory whose points carry it). ``time_from_start`` is strictly
increasing from 0. ``header.stamp`` is zero for "start on receipt", else the absolute time
the segment starts (it ends in the future), so a multi-stance plan is a queue of segments,
each starting after the previous one and the transfer time.

Example
-------
>>> import numpy as np
>>> from fws_planner.planning.chart_path import TrajectorySegment
>>> s = TrajectorySegment("stance/limb1-limb2", ("a", "b", "c"), 0.0, np.array([0.0, 0.5]),
...                       np.zeros((2, 3)), np.ones((2, 3)), np.zeros((2, 3)))
>>> msg = trajectory_to_msg(s)
>>> list(msg.points[0].velocities), list(msg.points[0].effort)
([0.0, 0.0, 0.0], [])
>>> b = trajectory_from_msg(trajectory_to_msg(s, effort=True))
>>> b.chart, b.times.tolist(), b.efforts.tolist()
('stance/limb1-limb2', [0.0, 0.5], [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]])
"""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Duration, Time
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from fws_planner.exceptions import InputError
from fws_planner.planning.chart_path import TrajectorySegment
from msg_adapters.stamps import (
    duration_from_seconds,
    seconds_from_duration,
    seconds_from_time,
    time_from_seconds,
)

#: The largest end velocity joint_trajectory_controller takes for zero (float epsilon).
ZERO_VELOCITY = float(np.finfo(np.float32).eps)


def _nanoseconds(durations: list[Duration]) -> np.ndarray:
    """Durations in integer nanoseconds."""
    return np.array([int(d.sec) * 1_000_000_000 + int(d.nanosec) for d in durations],
                    dtype=np.int64)


def trajectory_to_msg(seg: TrajectorySegment, stamp: float | Time = 0.0,
                      effort: bool = False) -> JointTrajectory:
    """The segment as a JointTrajectory starting at absolute time ``stamp`` (s, or a Time;
    0 = on receipt); ``effort``: the points carry the torques too. InputError for a segment
    a controller would refuse: no joints, a point without one value per joint, non-finite
    values, times not strictly increasing (to the nanosecond), a non-zero last velocity."""
    n = len(seg.joint_names)
    pos = np.asarray(seg.positions, dtype=float)
    vel = None if seg.velocities is None else np.asarray(seg.velocities, dtype=float)
    eff = np.asarray(seg.efforts, dtype=float)
    if n == 0 or len(seg.times) == 0:
        raise InputError(f"trajectory segment in {seg.chart} has no joints or no points")
    shapes = [pos.shape] + ([vel.shape] if vel is not None else []) + (
        [eff.shape] if effort else [])
    if any(s != (len(seg.times), n) for s in shapes):
        raise InputError(f"trajectory segment in {seg.chart} does not give one value per "
                         f"joint at each of its {len(seg.times)} points")
    arrays = [pos, np.asarray(seg.times, dtype=float)] + ([vel] if vel is not None else []) + (
        [eff] if effort else [])
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise InputError(f"trajectory segment in {seg.chart} has non-finite values")
    stamps = [duration_from_seconds(float(t)) for t in seg.times]
    if np.any(np.diff(_nanoseconds(stamps)) <= 0):
        raise InputError(f"trajectory segment in {seg.chart} has times not strictly increasing")
    if vel is not None and np.any(np.abs(vel[-1]) > ZERO_VELOCITY):
        raise InputError(f"trajectory segment in {seg.chart} does not end at rest")
    msg = JointTrajectory()
    msg.header = Header()
    msg.header.frame_id = seg.chart
    msg.header.stamp = stamp if isinstance(stamp, Time) else time_from_seconds(stamp)
    msg.joint_names = list(seg.joint_names)
    for i, d in enumerate(stamps):
        pt = JointTrajectoryPoint()
        pt.positions = [float(v) for v in pos[i]]
        if vel is not None:
            pt.velocities = [float(v) for v in vel[i]]
        if effort:
            pt.effort = [float(v) for v in eff[i]]
        pt.time_from_start = d
        msg.points.append(pt)
    return msg


def trajectory_from_msg(msg: JointTrajectory) -> TrajectorySegment:
    """The segment of a JointTrajectory (``start`` = the header stamp in s, 0 = now;
    velocities None and efforts NaN where the points carry none); InputError on mismatched
    arrays, non-finite values or non-increasing times."""
    n = len(msg.joint_names)
    if n == 0 or not msg.points:
        raise InputError("trajectory has no joints or no points")
    pos, vel, eff, times = [], [], [], []
    for i, pt in enumerate(msg.points):
        if (len(pt.positions) != n or len(pt.effort) not in (0, n)
                or len(pt.velocities) not in (0, n)):
            raise InputError(f"trajectory point {i} does not give one value per joint")
        pos.append(list(pt.positions))
        vel.append(list(pt.velocities))
        eff.append(list(pt.effort) if len(pt.effort) else [np.nan] * n)
        times.append(seconds_from_duration(pt.time_from_start))
    positions = np.array(pos, dtype=float)
    velocities = np.array(vel, dtype=float) if all(len(v) == n for v in vel) else None
    times_a = np.array(times, dtype=float)
    if not np.all(np.isfinite(positions)) or (velocities is not None
                                              and not np.all(np.isfinite(velocities))):
        raise InputError("trajectory has non-finite positions or velocities")
    if np.any(np.diff(_nanoseconds([p.time_from_start for p in msg.points])) <= 0):
        raise InputError("trajectory times are not strictly increasing")
    return TrajectorySegment(msg.header.frame_id, tuple(msg.joint_names),
                             seconds_from_time(msg.header.stamp), times_a, positions,
                             np.array(eff, dtype=float), velocities)

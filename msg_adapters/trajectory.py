"""``~/joint_trajectory``: trajectory_msgs/JointTrajectory <-> TrajectorySegment.

One message per stance segment of a plan: ``header.frame_id`` is the segment's chart,
``joint_names`` the pair's joints 1..3, ``positions`` their angles (rad), ``effort`` the
torques (N m) and ``time_from_start`` strictly increasing. ``header.stamp`` is the absolute
time the segment starts (zero: start on receipt), so a multi-stance plan is a queue of
segments, each starting after the previous one and the transfer time.

Example
-------
>>> import numpy as np
>>> from fws_planner.planning.chart_path import TrajectorySegment
>>> s = TrajectorySegment("stance/limb1-limb2", ("a", "b", "c"), 0.0, np.array([0.0, 0.5]),
...                       np.zeros((2, 3)), np.ones((2, 3)))
>>> b = trajectory_from_msg(trajectory_to_msg(s))
>>> b.chart, b.times.tolist(), b.efforts.tolist()
('stance/limb1-limb2', [0.0, 0.5], [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]])
"""

from __future__ import annotations

import numpy as np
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


def trajectory_to_msg(seg: TrajectorySegment, stamp: float = 0.0) -> JointTrajectory:
    """The segment as a JointTrajectory starting at absolute time ``stamp`` (s; 0 = now)."""
    if not np.all(np.isfinite(seg.positions)) or not np.all(np.isfinite(seg.efforts)):
        raise InputError(f"trajectory segment in {seg.chart} has non-finite values")
    if np.any(np.diff(seg.times) <= 0):
        raise InputError(f"trajectory segment in {seg.chart} has times not strictly increasing")
    msg = JointTrajectory()
    msg.header = Header()
    msg.header.frame_id = seg.chart
    msg.header.stamp = time_from_seconds(stamp)
    msg.joint_names = list(seg.joint_names)
    for t, pos, eff in zip(seg.times, seg.positions, seg.efforts):
        pt = JointTrajectoryPoint()
        pt.positions = [float(v) for v in pos]
        pt.effort = [float(v) for v in eff]
        pt.time_from_start = duration_from_seconds(float(t))
        msg.points.append(pt)
    return msg


def trajectory_from_msg(msg: JointTrajectory) -> TrajectorySegment:
    """The segment of a JointTrajectory (``start`` = the header stamp in s, 0 = now);
    InputError on mismatched arrays, non-finite values or non-increasing times."""
    n = len(msg.joint_names)
    if n == 0 or not msg.points:
        raise InputError("trajectory has no joints or no points")
    pos, eff, times = [], [], []
    for i, pt in enumerate(msg.points):
        if len(pt.positions) != n or len(pt.effort) not in (0, n):
            raise InputError(f"trajectory point {i} does not give one value per joint")
        pos.append(list(pt.positions))
        eff.append(list(pt.effort) if len(pt.effort) else [np.nan] * n)
        times.append(seconds_from_duration(pt.time_from_start))
    positions = np.array(pos, dtype=float)
    times_a = np.array(times, dtype=float)
    if not np.all(np.isfinite(positions)):
        raise InputError("trajectory has non-finite positions")
    if np.any(np.diff(times_a) <= 0):
        raise InputError("trajectory times are not strictly increasing")
    return TrajectorySegment(msg.header.frame_id, tuple(msg.joint_names),
                             seconds_from_time(msg.header.stamp), times_a, positions,
                             np.array(eff, dtype=float))

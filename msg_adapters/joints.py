"""``joint_states`` topic: sensor_msgs/JointState <-> :class:`~.stance.JointReading`.

Positions are joint angles (rad): the three joints of the active pair, or the chart
coordinates ``q1``, ``q2`` with ``header.frame_id`` naming the chart.

Example
-------
>>> from fws_planner.planning.stance import JointReading
>>> r = JointReading(("limb1_knee", "limb1_limb2_body", "limb2_knee"), (1.0, -2.0, 0.5))
>>> joint_state_from_msg(joint_state_to_msg(r)) == r
True
"""

from __future__ import annotations

from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from fws_planner.planning.stance import JointReading


def joint_state_from_msg(msg: JointState) -> JointReading:
    """A reading of the message's names and positions (InputError if they do not match or
    are not finite); velocities and efforts are not used."""
    return JointReading(tuple(str(n) for n in msg.name),
                        tuple(float(p) for p in msg.position), msg.header.frame_id)


def joint_state_to_msg(reading: JointReading, header: Header | None = None) -> JointState:
    """A JointState of the reading (frame_id = the reading's chart, if any)."""
    msg = JointState()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = reading.frame
    msg.name = list(reading.names)
    msg.position = [float(v) for v in reading.positions]
    return msg

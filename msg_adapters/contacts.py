"""``stance`` topic: sensor_msgs/MultiDOFJointState <-> :class:`~.stance.Contact`.

``joint_names`` are the limbs in contact, ``transforms[i].translation`` their contact
points in ``world`` (m), ``wrench[i].force`` optional measured contact forces (N).

Example
-------
>>> from fws_planner.planning.stance import Contact
>>> msg = contacts_to_msg([Contact("limb1", (0.0, 0.1, 0.0)), Contact("limb2", (0.3, 0.1, 0.0))])
>>> [c.limb for c in contacts_from_msg(msg)]
['limb1', 'limb2']
"""

from __future__ import annotations

from collections.abc import Sequence

from geometry_msgs.msg import Transform, Vector3, Wrench
from sensor_msgs.msg import MultiDOFJointState
from std_msgs.msg import Header

from fws_planner.exceptions import InputError
from fws_planner.planning.stance import WORLD, Contact


def contacts_from_msg(msg: MultiDOFJointState) -> list[Contact]:
    """The contacts of a stance message; InputError if its arrays do not match or its
    frame is not ``world`` (an empty frame_id means ``world``). Finiteness and the walls
    are checked by :func:`fws_planner.planning.stance.derive_stance`."""
    frame = msg.header.frame_id
    if frame not in ("", WORLD):
        raise InputError(f"stance in frame {frame!r}; contact points must be in {WORLD!r}")
    names = list(msg.joint_names)
    if len(msg.transforms) != len(names):
        raise InputError(f"stance names {len(names)} limbs but gives "
                         f"{len(msg.transforms)} contact points")
    if len(msg.wrench) not in (0, len(names)):
        raise InputError(f"stance gives {len(msg.wrench)} wrenches for {len(names)} limbs")
    out = []
    for i, name in enumerate(names):
        t = msg.transforms[i].translation
        force = None
        if msg.wrench:
            f = msg.wrench[i].force
            force = (float(f.x), float(f.y), float(f.z))
        out.append(Contact(str(name), (float(t.x), float(t.y), float(t.z)), force))
    return out


def contacts_to_msg(contacts: Sequence[Contact], header: Header | None = None
                    ) -> MultiDOFJointState:
    """A stance message for ``contacts`` (frame ``world``); wrenches if every contact has a
    measured force."""
    msg = MultiDOFJointState()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = WORLD
    msg.joint_names = [c.limb for c in contacts]
    for c in contacts:
        tr = Transform()
        tr.translation = Vector3(x=float(c.point[0]), y=float(c.point[1]), z=float(c.point[2]))
        msg.transforms.append(tr)
    if contacts and all(c.force is not None for c in contacts):
        for c in contacts:
            w = Wrench()
            w.force = Vector3(x=float(c.force[0]), y=float(c.force[1]), z=float(c.force[2]))
            msg.wrench.append(w)
    return msg

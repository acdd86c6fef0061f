"""``stance`` topic: sensor_msgs/MultiDOFJointState <-> :class:`~.stance.Contact`.

``joint_names`` are the limbs in contact, ``transforms[i].translation`` their contact
points in ``world`` (m), ``wrench[i].force`` optional measured contact forces (N).

Frames (design note, section 7): ``world`` is REP-103, z up, and the climber lives in its
x-z plane, so a contact is (x, 0, z) with x = 0 or x = L. The library's :class:`Contact`
is planar: its point (x, y, off-plane) is world (x, z, y), and so is its force. A contact
farther than ``plane_tolerance`` from the plane (|y|) is refused; one within it is put on
the plane (the library's off-plane component is 0).

Example
-------
>>> from fws_planner.planning.stance import Contact
>>> msg = contacts_to_msg([Contact("limb1", (0.0, 0.1, 0.0)), Contact("limb2", (0.3, 0.1, 0.0))])
>>> t = msg.transforms[0].translation
>>> (t.x, t.y, t.z)
(0.0, 0.0, 0.1)
>>> [(c.limb, c.point) for c in contacts_from_msg(msg)]
[('limb1', (0.0, 0.1, 0.0)), ('limb2', (0.3, 0.1, 0.0))]
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from geometry_msgs.msg import Transform, Vector3, Wrench
from sensor_msgs.msg import MultiDOFJointState
from std_msgs.msg import Header

from fws_planner.exceptions import InputError
from fws_planner.planning.stance import WORLD, Contact


def off_plane_error(what: str, y: float, plane_tolerance: float) -> InputError:
    """The one refusal line of something at world ``y`` (m) off the x-z plane."""
    return InputError(f"{what} at y={y:.4g} m is off the climbing plane, world's x-z plane "
                      f"(plane_tolerance {plane_tolerance:g} m)")


def contacts_from_msg(msg: MultiDOFJointState, plane_tolerance: float = 0.005
                      ) -> list[Contact]:
    """The contacts of a stance message, planar.

    Parameters
    ----------
    msg : sensor_msgs.msg.MultiDOFJointState
        Contact points (m) and optional forces (N) in ``world`` (an empty frame_id means
        ``world``).
    plane_tolerance : float
        Largest |y| (m) of a contact point: its distance from world's x-z plane.

    Returns
    -------
    list of Contact
        Points (x, z, 0) and forces (fx, fz, fy) of world's (x, y, z).

    Raises
    ------
    InputError
        If the arrays do not match, the frame is not ``world``, or a point is farther than
        ``plane_tolerance`` from the plane. Finiteness and the walls are checked by
        :func:`fws_planner.planning.stance.derive_stance` (a non-finite coordinate is
        passed on as it is, so that it is refused there as such).
    """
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
        x, y, z = float(t.x), float(t.y), float(t.z)
        finite = all(math.isfinite(v) for v in (x, y, z))
        if finite and abs(y) > plane_tolerance:
            raise off_plane_error(f"contact of {name}", y, plane_tolerance)
        force = None
        if msg.wrench:
            f = msg.wrench[i].force
            force = (float(f.x), float(f.z), float(f.y))
        out.append(Contact(str(name), (x, z, 0.0 if finite else y), force))
    return out


def contacts_to_msg(contacts: Sequence[Contact], header: Header | None = None
                    ) -> MultiDOFJointState:
    """A stance message for planar ``contacts`` (frame ``world``: the point (x, y, off-plane)
    becomes (x, off-plane, y)); wrenches if every contact has a measured force."""
    msg = MultiDOFJointState()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = WORLD
    msg.joint_names = [c.limb for c in contacts]
    for c in contacts:
        tr = Transform()
        tr.translation = Vector3(x=float(c.point[0]), y=float(c.point[2]), z=float(c.point[1]))
        msg.transforms.append(tr)
    if contacts and all(c.force is not None for c in contacts):
        for c in contacts:
            w = Wrench()
            w.force = Vector3(x=float(c.force[0]), y=float(c.force[2]), z=float(c.force[1]))
            msg.wrench.append(w)
    return msg

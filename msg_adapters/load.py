"""``load`` topic: geometry_msgs/WrenchStamped <-> the planar load (Fx N, Fy N, Mz N m).

The load acts on the body in ``world``. The planar model uses force x, y and torque z;
the out-of-plane components (force z, torque x, y) are carried by the structure and are
ignored, but must still be finite.

Example
-------
>>> load_from_msg(load_to_msg((0.0, -37.81, 0.0)))
(0.0, -37.81, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from geometry_msgs.msg import Vector3, WrenchStamped
from std_msgs.msg import Header

from fws_planner.exceptions import InputError
from fws_planner.planning.stance import WORLD


def load_from_msg(msg: WrenchStamped) -> tuple[float, float, float]:
    """(Fx, Fy, Mz) of a load message; InputError on a foreign frame or a non-finite value."""
    frame = msg.header.frame_id
    if frame not in ("", WORLD):
        raise InputError(f"load in frame {frame!r}; it must be in {WORLD!r}")
    f, t = msg.wrench.force, msg.wrench.torque
    values = [f.x, f.y, f.z, t.x, t.y, t.z]
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"load has a non-finite component: {values}")
    return (float(f.x), float(f.y), float(t.z))


def load_to_msg(load: Sequence[float], header: Header | None = None) -> WrenchStamped:
    """A load message of (Fx, Fy, Mz) in ``world``."""
    msg = WrenchStamped()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = WORLD
    msg.wrench.force = Vector3(x=float(load[0]), y=float(load[1]), z=0.0)
    msg.wrench.torque = Vector3(x=0.0, y=0.0, z=float(load[2]))
    return msg

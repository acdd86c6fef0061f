"""``load`` topic: geometry_msgs/WrenchStamped <-> the planar load (Fx N, Fy N, Mz N m).

The load acts on the body in ``world``, REP-103 (z up; design note, section 7): the
climber lives in world's x-z plane, so the planar load is the force's x and z and the
moment about -y (a planar moment turns x towards the planar y, world's z):

    (Fx, Fy, Mz) = (force.x, force.z, -torque.y)

The other components leave the plane. Force y is refused beyond ``force_tolerance`` (N).
Torque about x and z is what a force in the plane makes when it acts off the plane (by
d m: torque (d fz, 0, -d fx)); it is refused beyond what a force acting
``plane_tolerance`` (m) off the plane makes, plus ``moment_tolerance`` (N m) of noise.
Every component must be finite.

Example
-------
>>> msg = load_to_msg((1.0, -37.81, 0.5))
>>> f, t = msg.wrench.force, msg.wrench.torque
>>> (f.x, f.y, f.z), (t.x, t.y, t.z)
((1.0, 0.0, -37.81), (0.0, -0.5, 0.0))
>>> load_from_msg(msg)
(1.0, -37.81, 0.5)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from geometry_msgs.msg import Vector3, WrenchStamped
from std_msgs.msg import Header

from fws_planner.exceptions import InputError
from fws_planner.planning.stance import WORLD

#: Default largest |force y| (N) of a load: the node's load_tolerance_force default.
FORCE_TOLERANCE = 0.5
#: Default noise (N m) allowed on the torque about x and z: load_tolerance_moment's default.
MOMENT_TOLERANCE = 0.05


def load_from_msg(msg: WrenchStamped, plane_tolerance: float = 0.005,
                  force_tolerance: float = FORCE_TOLERANCE,
                  moment_tolerance: float = MOMENT_TOLERANCE) -> tuple[float, float, float]:
    """(Fx, Fy, Mz) of a load message.

    Parameters
    ----------
    msg : geometry_msgs.msg.WrenchStamped
        The load on the body in ``world`` (an empty frame_id means ``world``): N, N m.
    plane_tolerance : float
        How far off world's x-z plane (m) the load's force may act.
    force_tolerance : float
        Largest |force.y| (N).
    moment_tolerance : float
        Torque about x and z (N m) allowed on top of what ``plane_tolerance`` allows.

    Returns
    -------
    tuple of float
        (force.x, force.z, -torque.y): N, N, N m.

    Raises
    ------
    InputError
        A foreign frame, a non-finite component, or a load off the plane (one line each).
    """
    frame = msg.header.frame_id
    if frame not in ("", WORLD):
        raise InputError(f"load in frame {frame!r}; it must be in {WORLD!r}")
    f, t = msg.wrench.force, msg.wrench.torque
    values = [float(v) for v in (f.x, f.y, f.z, t.x, t.y, t.z)]
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"load has a non-finite component: {values}")
    fx, fy, fz, tx, _ty, tz = values
    if abs(fy) > force_tolerance:
        raise InputError(f"load force y = {fy:.4g} N is off the climbing plane, world's x-z "
                         f"plane (force_tolerance {force_tolerance:g} N): the load is force x, "
                         "z and the torque about y")
    off, force = math.hypot(tx, tz), math.hypot(fx, fz)
    if off > plane_tolerance * force + moment_tolerance:
        where = f"its force acts {off / force:.3g} m off the plane" if force > 0 else \
            "a couple out of the plane"
        raise InputError(f"load torque about x, z ({tx:.4g}, {tz:.4g}) N m is off the climbing "
                         f"plane, world's x-z plane: {where} (plane_tolerance "
                         f"{plane_tolerance:g} m, moment_tolerance {moment_tolerance:g} N m)")
    return (fx, fz, 0.0 - values[4])


def load_to_msg(load: Sequence[float], header: Header | None = None) -> WrenchStamped:
    """A load message of the planar (Fx, Fy, Mz) in ``world``: force (Fx, 0, Fy), torque
    (0, -Mz, 0)."""
    msg = WrenchStamped()
    msg.header = header if header is not None else Header()
    msg.header.frame_id = WORLD
    msg.wrench.force = Vector3(x=float(load[0]), y=0.0, z=float(load[1]))
    msg.wrench.torque = Vector3(x=0.0, y=0.0 - float(load[2]), z=0.0)
    return msg

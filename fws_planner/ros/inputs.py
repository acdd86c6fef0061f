"""Checks and normal forms of the robot's inputs, beyond what msg_adapters already refuses.

The adapters refuse what no message of its type may carry (NaN, mismatched arrays, foreign
frames); these checks refuse what cannot describe *this* robot: a stance it cannot be in
(:func:`check_stance_geometry`), a joint state that names none of its joints or a chart of
other limbs (:func:`check_joint_names`, shared with the mock climber through
:func:`chart_limbs`), a load the robot model refuses (:func:`check_load`). Loads are
compared in a normal form (:func:`normalise_load`: the weight is None) so that the weight
and no load share one FW.

Examples
--------
>>> chart_limbs("stance/limb1-limb2", ("limb1", "limb2", "limb3"))
('limb1', 'limb2')
>>> chart_limbs("stance/limb1-limb9", ("limb1", "limb2", "limb3")) is None
True
>>> normalise_load((0.0, -37.81, 0.0), 37.81) is None
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from fws_planner.core.climber import PlanarClimber
from fws_planner.core.params import ClimberParams
from fws_planner.exceptions import InputError, ParameterError
from fws_planner.planning.stance import (
    Q_NAMES,
    WORLD,
    JointReading,
    Stance,
    parse_chart,
    q_from_reading,
)

#: Largest |height| of a contact in world (m) the node accepts.
MAX_HEIGHT = 1e6

Load = tuple[float, float, float]


def check_stance_geometry(stance: Stance, robot: ClimberParams) -> None:
    """InputError for a stance the robot cannot be in.

    That is a contact height beyond :data:`MAX_HEIGHT` (double precision would blur the
    millimetres the planner works in), or contacts farther apart than the pair spans,
    2(a + b).

    Parameters
    ----------
    stance : Stance
        The stance derived from a stance message (heights in ``world``, m).
    robot : ClimberParams
        The robot (link lengths a, b and wall separation L, m).
    """
    for limb, y in ((stance.left, stance.y_left), (stance.right, stance.y_right)):
        if abs(y) > MAX_HEIGHT:
            raise InputError(f"contact of {limb} at z={y:.4g} m is more than {MAX_HEIGHT:g} m "
                             f"from the origin of {WORLD!r}")
    gap, span = math.hypot(robot.L, stance.h), 2.0 * (robot.a + robot.b)
    if gap > span:
        raise InputError(f"contacts of {stance.left} (z={stance.y_left:.4g} m) and {stance.right} "
                         f"(z={stance.y_right:.4g} m) are {gap:.4g} m apart; the pair spans at "
                         f"most 2(a + b) = {span:.4g} m")


def robot_joint_names(limbs: Sequence[str]) -> frozenset[str]:
    """Every joint name a joint state of this robot can carry: each limb's knee, the body
    joint of each ordered pair, and the chart coordinates q1, q2.

    Examples
    --------
    >>> sorted(robot_joint_names(("a", "b")))
    ['a_b_body', 'a_knee', 'b_a_body', 'b_knee', 'q1', 'q2']
    """
    names = {f"{n}_knee" for n in limbs} | set(Q_NAMES)
    names |= {f"{a}_{b}_body" for a in limbs for b in limbs if a != b}
    return frozenset(names)


def chart_limbs(frame: str, limbs: Sequence[str]) -> tuple[str, str] | None:
    """The (left, right) limbs of the chart ``frame`` names, or None when ``frame`` is not a
    stance chart ``stance/<left>-<right>`` of two of ``limbs``."""
    chart = parse_chart(frame)
    if chart is None or any(n not in limbs for n in chart):
        return None
    return chart


def check_joint_names(reading: JointReading, limbs: Sequence[str]) -> None:
    """InputError for a joint state that cannot describe this robot.

    That is one naming none of the robot's joints, or giving q1, q2 in a frame that is not
    a chart of its limbs. (Other joints beside the robot's, e.g. a gripper's, are ignored.)

    Parameters
    ----------
    reading : JointReading
        The joint state (angles in rad).
    limbs : sequence of str
        The robot's limb names.
    """
    known = robot_joint_names(limbs)
    if not any(n in known for n in reading.names):
        shown = list(reading.names[:6]) + (["..."] if len(reading.names) > 6 else [])
        raise InputError(f"joint state names no joint of the robot: got {shown}; its joints are "
                         f"<limb>_knee, <left>_<right>_body or q1, q2 (limbs {list(limbs)})")
    if all(n in reading.names for n in Q_NAMES) and chart_limbs(reading.frame, limbs) is None:
        raise InputError(f"joint state gives q1, q2 in frame {reading.frame!r}, not a stance "
                         f"chart 'stance/<left>-<right>' of the limbs {list(limbs)}")


def check_loop(reading: JointReading, stance: Stance | None, robot: ClimberParams,
               tolerance: float) -> None:
    """InputError for a joint state whose angles of the stance's three joints do not close
    the loop between its contacts within ``tolerance`` (m) in either pose of the right limb
    (a reading that does not name those joints, or gives q1, q2, is not checked here).

    Parameters
    ----------
    reading : JointReading
        The joint state (angles in rad).
    stance : Stance or None
        The stance held (None: nothing to check against).
    robot : ClimberParams
        The robot (link lengths, m).
    tolerance : float
        ``loop_tolerance`` (m).
    """
    if stance is None or not all(n in reading.names for n in stance.joint_names):
        return
    params = stance.params_for(robot)
    errors: list[str] = []
    for pose in (1, 2):
        try:
            q_from_reading(reading, stance, PlanarClimber(params, pose=pose), tolerance)
            return
        except InputError as exc:
            errors.append(str(exc))
    loop = [e for e in errors if "close the loop" in e]
    th = [round(reading.value(n), 4) for n in stance.joint_names]
    why = loop[0] if loop else f"joint angles {th} fit neither pose of the right limb"
    raise InputError(f"{why} of {stance.chart} (loop_tolerance = {tolerance:g} m); "
                     "keeping the last good joint state")


def normalise_load(load: Load | None, W: float) -> Load | None:
    """None when ``load`` is the weight (0, -W, 0) (N, N, N m): the same FW, the same key."""
    if load is None:
        return None
    if abs(load[0]) < 1e-9 and abs(load[1] + W) < 1e-9 and abs(load[2]) < 1e-9:
        return None
    return tuple(float(v) for v in load)


def check_load(load: Load | None, robot: ClimberParams) -> None:
    """InputError for a load the robot model refuses outright (a component beyond
    :data:`fws_planner.core.params.MAX_MAGNITUDE`): no FW is built for it.

    Parameters
    ----------
    load : (float, float, float) or None
        Force Fx, Fy (N) and moment Mz (N m) on the body; None is the weight.
    robot : ClimberParams
        The robot the load is put on.
    """
    if load is None:
        return
    try:
        replace(robot, load=load)
    except ParameterError as exc:
        raise InputError(f"load {load_text(load, robot.W)} is beyond the robot model: "
                         f"{exc.reason}") from exc


def same_load(a: Load | None, b: Load | None) -> bool:
    """Two normalised loads equal to a relative 1e-9 (None is the weight)."""
    if a is None or b is None:
        return a is None and b is None
    return all(abs(x - y) <= 1e-9 * max(1.0, abs(x), abs(y)) for x, y in zip(a, b))


def near_load(a: Load | None, b: Load | None, W: float, force: float, moment: float) -> bool:
    """``a`` within ``force`` (N) of ``b`` in Fx and Fy and within ``moment`` (N m) in Mz
    (None is the weight (0, -W, 0)): the same load, so sensor noise builds no new FW.

    Examples
    --------
    >>> near_load((0.1, -37.6, 0.0), None, 37.81, 0.5, 0.05)
    True
    >>> near_load((0.0, -30.0, 0.0), None, 37.81, 0.5, 0.05)
    False
    """
    wa = (0.0, -W, 0.0) if a is None else a
    wb = (0.0, -W, 0.0) if b is None else b
    if force == 0.0 and moment == 0.0:
        return same_load(a, b)
    return (abs(wa[0] - wb[0]) <= force and abs(wa[1] - wb[1]) <= force
            and abs(wa[2] - wb[2]) <= moment)


def held_stance(reading: Stance, held: Stance | None, recent: Sequence[Stance],
                tolerance: float, hysteresis: float) -> Stance:
    """The stance to hold for a stance ``reading`` (heights in m): ``held`` while every
    contact is within ``tolerance + hysteresis`` of it; else the most recent of ``recent``
    within ``tolerance`` of the reading (the same object: its FW is the one cached); else
    the reading itself. Leaving a stance takes more than returning to one, so contacts
    jittering about a boundary do not flap between stances.

    Examples
    --------
    >>> a = Stance("l", "r", 0.0, 0.0); b = Stance("l", "r", 0.0012, 0.0)
    >>> held_stance(b, a, [a], 1e-3, 5e-4) is a
    True
    >>> c = held_stance(Stance("l", "r", 0.002, 0.0), a, [a], 1e-3, 5e-4); c.y_left
    0.002
    >>> held_stance(Stance("l", "r", 0.0008, 0.0), c, [a, c], 1e-3, 5e-4) is c
    True
    >>> held_stance(Stance("l", "r", 0.0005, 0.0), c, [a, c], 1e-3, 1e-4) is a
    True
    """
    if reading.same_as(held, tolerance + hysteresis):
        return held  # type: ignore[return-value]
    for s in reversed(recent):
        if reading.same_as(s, tolerance):
            return s
    return reading


def load_text(load: Load | None, W: float) -> str:
    """A load for the log: its components (N, N, N m), or the weight ``W`` (N)."""
    if load is None:
        return f"(0, {-W:g} N, 0) (the weight)"
    return f"(Fx {load[0]:g} N, Fy {load[1]:g} N, Mz {load[2]:g} N m)"


def stance_key(s: Stance) -> tuple:
    """A stance's limbs and contact heights to 0.1 mm, as a dictionary key."""
    return (s.left, s.right, round(s.y_left, 4), round(s.y_right, 4))

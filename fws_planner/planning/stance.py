"""Stances from contact points, and the physical joints of a stance (pure: no ROS).

A stance (design note, section 6) is which limb touches which wall at which height. The
node receives contacts as points in ``world`` (walls at x = 0 and x = L) and derives the
stance from them: the limb on the left wall becomes limb 1 of the model (C_L), the limb
on the right wall limb 2 (C_R), h = y_R - y_L, and the stance's shifted frame is
``world`` translated by (0, y_L).

Charts. Joint coordinates q = (q1, q2) (rad) are written in the chart of their stance,
named ``stance/<left limb>-<right limb>`` (design note, section 7).

Physical joints. The active pair has three joints: the left limb's knee (joint 1), the
joint between the two limbs at the body (joint 2) and the right limb's knee (joint 3),
named ``<left>_knee``, ``<left>_<right>_body``, ``<right>_knee``. Their angles are the
relative angles of :func:`fws_planner.core.kinematics.joint_angles`. From the three angles and
the contacts, q follows in closed form (:func:`q_from_joint_angles`): writing the chain in
a frame turned by q2,

    C_R - C_L = R(q2) v,   v = a u(-theta1) + b u(0) + b u(theta2) + a u(theta2 + theta3),

so q2 = angle(C_R - C_L) - angle(v) and q1 = q2 - theta1; |v| = |C_R - C_L| is the loop
closure, checked against a tolerance.

Example
-------
>>> s = derive_stance([Contact("limb1", (0.0, 0.5, 0.0)), Contact("limb2", (0.304, 0.5, 0.0))],
...                   limbs=("limb1", "limb2", "limb3"), wall_gap=0.304)
>>> s.chart, s.h, s.joint_names
('stance/limb1-limb2', 0.0, ('limb1_knee', 'limb1_limb2_body', 'limb2_knee'))
>>> import numpy as np
>>> from fws_planner.core.climber import PlanarClimber
>>> from fws_planner.core.params import ClimberParams
>>> m = PlanarClimber(s.params_for(ClimberParams.from_name("table1")), pose=1)
>>> q = np.array([-0.4, 0.9])
>>> th = joint_angles(m, q)
>>> [round(float(v), 9) for v in q_from_joint_angles(m, th)]
[-0.4, 0.9]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from fws_planner.core import kinematics as kin
from fws_planner.core.angles import wrap_angle
from fws_planner.core.climber import PlanarClimber
from fws_planner.core.obstacles import relevant, shifted
from fws_planner.core.params import ClimberParams
from fws_planner.exceptions import InputError

#: Prefix of every chart name.
CHART_PREFIX = "stance/"
#: Frame of body positions and contact points.
WORLD = "world"


@dataclass(frozen=True)
class Contact:
    """One limb touching a wall.

    Attributes
    ----------
    limb: the limb's name.
    point: contact point (x, y, z) in ``world`` (m); z is out of the climbing plane.
    force: measured contact force (fx, fy, fz) on the robot (N), or None if not measured.
    """

    limb: str
    point: tuple[float, float, float]
    force: tuple[float, float, float] | None = None


#: Names of the climber's three identical limbs: the one set of limb names of the package
#: (the node's ``limbs`` parameter defaults to it; joints are ``<limb>_knee`` etc.).
LIMBS = ("limb1", "limb2", "limb3")


@dataclass(frozen=True)
class Stance:
    """The active pair: which limb touches which wall where.

    Attributes
    ----------
    left, right : str
        The limb on the wall x = 0 and the limb on the wall x = L (see :data:`LIMBS`).
    y_left, y_right : float
        Contact heights in ``world`` (m).
    pose : int
        P of the right limb (1 elbow-down, 2 elbow-up).
    mu_left, mu_right : float, optional
        Friction coefficients (-) of the holds under the two limbs; None: the robot's
        (``ClimberParams.mu_left`` / ``mu_right``).
    hold_left, hold_right : int, optional
        Indices of those holds in the climb's hold set (labels only: not compared).

    Examples
    --------
    >>> s = Stance("limb3", "limb2", 0.8, 0.4)
    >>> s.h, s.chart, s.to_dict()["left"]
    (-0.4, 'stance/limb3-limb2', {'limb': 'limb3', 'y': 0.8})
    >>> t = Stance("limb1", "limb2", 0.0, 0.4, 1, 0.3, 0.8, hold_left=0, hold_right=5)
    >>> t.to_dict()["left"], t.params_for(ClimberParams.from_name("table3")).mu_left
    ({'limb': 'limb1', 'y': 0.0, 'hold': 0, 'mu': 0.3}, 0.3)
    """

    left: str
    right: str
    y_left: float
    y_right: float
    pose: int = 1
    mu_left: float | None = None
    mu_right: float | None = None
    hold_left: int | None = field(default=None, compare=False)
    hold_right: int | None = field(default=None, compare=False)

    @property
    def h(self) -> float:
        """Height of the right contact above the left one (m), rounded to 1 nm so that
        stances at other heights share one FW key (translation invariance)."""
        return round(self.y_right - self.y_left, 9)

    @property
    def chart(self) -> str:
        """Name of this stance's coordinate chart."""
        return chart_name(self.left, self.right)

    @property
    def joint_names(self) -> tuple[str, str, str]:
        """Names of joints 1, 2, 3 of the active pair."""
        return stance_joint_names(self.left, self.right)

    def params_for(self, base: ClimberParams) -> ClimberParams:
        """The robot parameters of this stance: ``base`` with h = y_right - y_left (m), the
        holds' coefficients where the stance has them, and ``base``'s obstacles (walls'
        frame) moved into the stance frame, keeping those its limbs can reach (so that
        stances far from every obstacle share one FW)."""
        mus = {k: v for k, v in (("mu_left", self.mu_left), ("mu_right", self.mu_right))
               if v is not None}
        obstacles = base.obstacles
        if obstacles:
            reach = base.a + base.b + base.link_radius
            obstacles = relevant(shifted(obstacles, self.y_left),
                                 ((0.0, 0.0), (base.L, self.h)), reach)
        return replace(base, h=self.h, obstacles=obstacles, **mus)

    def model(self, base: ClimberParams) -> PlanarClimber:
        """The two-limb model of this stance in its own frame (left contact at the origin)."""
        return PlanarClimber(self.params_for(base), pose=self.pose)

    def to_dict(self) -> dict[str, Any]:
        """JSON form: ``{"left": {"limb", "y"}, "right": {"limb", "y"}, "pose"}`` (m); each
        side also has ``"hold"`` and ``"mu"`` when the stance stands on known holds."""
        out: dict[str, Any] = {}
        for side, limb, y, hold, mu in (
                ("left", self.left, self.y_left, self.hold_left, self.mu_left),
                ("right", self.right, self.y_right, self.hold_right, self.mu_right)):
            out[side] = {"limb": limb, "y": float(y)}
            if hold is not None:
                out[side]["hold"] = int(hold)
            if mu is not None:
                out[side]["mu"] = float(mu)
        out["pose"] = int(self.pose)
        return out

    def to_stance_frame(self, body_world: Sequence[float]) -> np.ndarray:
        """A body position in ``world`` (m) in this stance's shifted frame."""
        return np.array([float(body_world[0]), float(body_world[1]) - self.y_left])

    def to_world(self, body_stance: Sequence[float]) -> np.ndarray:
        """A body position in the stance's shifted frame (m) in ``world``."""
        return np.array([float(body_stance[0]), float(body_stance[1]) + self.y_left])

    def contacts(self, wall_gap: float) -> tuple[Contact, Contact]:
        """The two contacts of this stance (left, right) in ``world`` (walls ``wall_gap`` m
        apart)."""
        return (Contact(self.left, (0.0, self.y_left, 0.0)),
                Contact(self.right, (float(wall_gap), self.y_right, 0.0)))

    def same_as(self, other: Stance | None, tol: float = 1e-6) -> bool:
        """Same limbs on the same walls at the same heights (within ``tol`` m)."""
        return (other is not None and self.left == other.left and self.right == other.right
                and abs(self.y_left - other.y_left) <= tol
                and abs(self.y_right - other.y_right) <= tol)


def chart_name(left: str, right: str) -> str:
    """``stance/<left>-<right>``.

    >>> chart_name("limb1", "limb2")
    'stance/limb1-limb2'
    """
    return f"{CHART_PREFIX}{left}-{right}"


def parse_chart(frame_id: str) -> tuple[str, str] | None:
    """(left, right) of a chart name, or None if ``frame_id`` is not a chart.

    >>> parse_chart("stance/limb3-limb2"), parse_chart("world")
    (('limb3', 'limb2'), None)
    """
    if not frame_id.startswith(CHART_PREFIX):
        return None
    parts = frame_id[len(CHART_PREFIX):].split("-")
    if len(parts) != 2 or not all(parts):
        return None
    return parts[0], parts[1]


def stance_joint_names(left: str, right: str) -> tuple[str, str, str]:
    """Names of joints 1, 2, 3 of the pair (left knee, body joint, right knee)."""
    return (f"{left}_knee", f"{left}_{right}_body", f"{right}_knee")


def _finite_point(values: Sequence[float], what: str) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not all(math.isfinite(v) for v in out):
        raise InputError(f"{what} has a non-finite number: {out}")
    return out


def derive_stance(
    contacts: Sequence[Contact],
    limbs: Sequence[str],
    wall_gap: float,
    tolerance: float = 0.005,
    previous: Stance | None = None,
) -> Stance:
    """The stance described by ``contacts`` (points in ``world``), or InputError.

    Refused: fewer than two contacts, a limb not in ``limbs`` or named twice, a
    non-finite number, a contact farther than ``tolerance`` (m) from both walls or from
    the climbing plane z = 0, no contact on one of the walls. With two contacts on one
    wall (a limb just placed), the loaded one is the one carrying the larger normal force
    if forces are given, else the one in the ``previous`` stance, else the lower one.

    >>> derive_stance([Contact("limb1", (0.0, 0.0, 0.0))], ("limb1",), 0.3)
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.InputError: stance needs at least two contacts, got 1
    """
    if len(contacts) < 2:
        raise InputError(f"stance needs at least two contacts, got {len(contacts)}")
    known = set(limbs)
    seen: set[str] = set()
    left: list[tuple[Contact, tuple[float, ...]]] = []
    right: list[tuple[Contact, tuple[float, ...]]] = []
    for c in contacts:
        if c.limb not in known:
            raise InputError(f"unknown limb {c.limb!r} in stance; known limbs: {sorted(known)}")
        if c.limb in seen:
            raise InputError(f"limb {c.limb!r} appears twice in stance")
        seen.add(c.limb)
        p = _finite_point(c.point, f"contact of {c.limb}")
        if c.force is not None:
            _finite_point(c.force, f"contact force of {c.limb}")
        if abs(p[2]) > tolerance:
            raise InputError(f"contact of {c.limb} at z={p[2]:.4g} m is off the climbing "
                             f"plane (tolerance {tolerance} m)")
        if abs(p[0]) <= tolerance:
            left.append((c, p))
        elif abs(p[0] - wall_gap) <= tolerance:
            right.append((c, p))
        else:
            raise InputError(f"contact of {c.limb} at x={p[0]:.4g} m is on neither wall "
                             f"(x=0 or x={wall_gap:g} m, tolerance {tolerance} m)")
    if not left or not right:
        wall = "left" if left else "right"
        raise InputError(f"all contacts are on the {wall} wall; a stance needs one on each")
    lc = _pick_loaded(left, previous.left if previous else None)
    rc = _pick_loaded(right, previous.right if previous else None)
    return Stance(lc[0].limb, rc[0].limb, lc[1][1], rc[1][1])


def _pick_loaded(cands, previous_limb):
    if len(cands) == 1:
        return cands[0]
    if all(c.force is not None for c, _ in cands):
        return max(cands, key=lambda cp: abs(cp[0].force[0]))
    for cp in cands:
        if cp[0].limb == previous_limb:
            return cp
    return min(cands, key=lambda cp: cp[1][1])


# ----------------------------------------------------------------- physical joints
def joint_angles(model: PlanarClimber, q: np.ndarray) -> np.ndarray:
    """Angles (rad, wrapped to [-pi, pi)) of joints 1, 2, 3 at q (..., 2): shape (..., 3)."""
    q = np.asarray(q, dtype=float)
    J1, X2, J3 = model.points(q)
    th = kin.joint_angles(q[..., 0], q[..., 1], J1, X2, J3, model.contact_right)
    return np.stack([wrap_angle(t) for t in th], axis=-1)


def _loop_vector(th: np.ndarray, a: float, b: float) -> np.ndarray:
    t1, t2, t3 = th[..., 0], th[..., 1], th[..., 2]
    vx = a * np.cos(-t1) + b + b * np.cos(t2) + a * np.cos(t2 + t3)
    vy = a * np.sin(-t1) + b * np.sin(t2) + a * np.sin(t2 + t3)
    return np.stack([vx, vy], axis=-1)


def _chain_from_angles(model, th: np.ndarray, tolerance: float):
    """q and limb 2's knee (from the angles) of joint angles th; InputError if the loop does
    not close within ``tolerance`` (m)."""
    if th.shape != (3,) or not np.all(np.isfinite(th)):
        raise InputError(f"need three finite joint angles, got {th.tolist()}")
    p = model.params
    v = _loop_vector(th, p.a, p.b)
    gap = math.hypot(p.L, p.h)
    residual = abs(float(np.hypot(v[0], v[1])) - gap)
    if residual > tolerance:
        raise InputError(f"joint angles {np.round(th, 4).tolist()} do not close the loop "
                         f"between the contacts (off by {residual:.4g} m)")
    q2 = math.atan2(p.h, p.L) - math.atan2(v[1], v[0])
    q = wrap_angle(np.array([q2 - th[0], q2]))
    x2 = model.body_position(q)
    knee = (float(x2[0]) + p.b * math.cos(q2 + th[1]), float(x2[1]) + p.b * math.sin(q2 + th[1]))
    return q, x2, knee


def _knee_offsets(model, x2, knee) -> dict[int, float]:
    p = model.params
    out = {}
    for pose, sigma in kin.POSE_SIGMA.items():
        with np.errstate(invalid="ignore"):
            j3 = kin.limb2_knee((float(x2[0]), float(x2[1])), (p.L, p.h), p.a, p.b, sigma)
        out[pose] = math.hypot(knee[0] - float(j3[0]), knee[1] - float(j3[1]))
    return out


def q_from_joint_angles(model: PlanarClimber, th: Sequence[float],
                        tolerance: float = 1e-3) -> np.ndarray:
    """Joint coordinates q (rad) of the configuration with joint angles ``th`` (rad).

    Raises InputError if the angles do not close the loop between the two contacts
    within ``tolerance`` (m), or put limb 2's knee on the other side than the model's
    pose P (the FW is built for one pose).
    """
    th = np.asarray(th, dtype=float)
    q, x2, knee = _chain_from_angles(model, th, tolerance)
    off = _knee_offsets(model, x2, knee)
    mine = off[model.pose]
    if not math.isfinite(mine) or mine > 10 * max(tolerance, 1e-6):
        raise InputError(f"joint angles {np.round(th, 4).tolist()} put limb 2 in the other "
                         f"pose than P={model.pose}")
    return q


def pose_from_joint_angles(model: PlanarClimber, th: Sequence[float],
                           tolerance: float = 1e-3) -> int | None:
    """The pose P (1 or 2) of limb 2 that joint angles ``th`` show, or None when the loop
    does not close or limb 2 is too close to straight to tell (knees within ``tolerance``,
    m).

    >>> from fws_planner.core.climber import PlanarClimber
    >>> from fws_planner.core.params import ClimberParams
    >>> m1 = PlanarClimber(ClimberParams.from_name("table1"), pose=1)
    >>> m2 = PlanarClimber(ClimberParams.from_name("table1"), pose=2)
    >>> q = np.array([0.2, 1.4])
    >>> th2 = joint_angles(m2, q)
    >>> pose_from_joint_angles(m1, th2), pose_from_joint_angles(m1, joint_angles(m1, q))
    (2, 1)
    """
    try:
        _q, x2, knee = _chain_from_angles(model, np.asarray(th, dtype=float), tolerance)
    except InputError:
        return None
    off = _knee_offsets(model, x2, knee)
    if not all(math.isfinite(v) for v in off.values()) or abs(off[1] - off[2]) < tolerance:
        return None
    best = min(off, key=off.get)
    return best if off[best] <= 10 * max(tolerance, 1e-6) else None


@dataclass(frozen=True)
class Chain:
    """The active pair's points in ``world`` (m): contacts, knees, body."""

    c_left: np.ndarray
    j1: np.ndarray
    body: np.ndarray
    j3: np.ndarray
    c_right: np.ndarray

    def polyline(self) -> np.ndarray:
        """(5, 2) points C_L, J1, X2, J3, C_R."""
        return np.stack([self.c_left, self.j1, self.body, self.j3, self.c_right])


def chain(model: PlanarClimber, stance: Stance, q: Sequence[float]) -> Chain:
    """World positions (m) of the pair's points at q (one configuration, rad)."""
    J1, X2, J3 = model.points(np.asarray(q, dtype=float))
    off = np.array([0.0, stance.y_left])

    def pt(v: kin.Vec) -> np.ndarray:
        return np.array([float(v[0]), float(v[1])]) + off

    return Chain(off.copy(), pt(J1), pt(X2), pt(J3), np.array([model.params.L, stance.y_right]))


def stance_after_transfer(
    old: Stance, old_chain: Chain, new_left: str, new_right: str, th_new: Sequence[float],
    a: float, b: float, wall_gap: float, tolerance: float = 0.005,
) -> Stance:
    """The stance after a transfer, from the physical chain before it and the new chart's
    joint angles: one limb keeps its contact (and its links); the new limb's contact
    follows from the new angles. Raises InputError if the placed contact is off its wall.

    >>> s = Stance("limb1", "limb2", 0.0, 0.0)
    >>> from fws_planner.core.climber import PlanarClimber
    >>> from fws_planner.core.params import ClimberParams
    >>> m = PlanarClimber(ClimberParams.from_name("table1"))
    >>> c = chain(m, s, [-0.5, 0.6])
    >>> t = stance_after_transfer(s, c, "limb1", "limb2", joint_angles(m, [-0.5, 0.6]),
    ...                           0.152, 0.152, 0.304)
    >>> t.same_as(s)
    True
    """
    th = np.asarray(th_new, dtype=float)
    x2 = old_chain.body
    if new_right == old.right:
        phi_b2 = math.atan2(old_chain.j3[1] - x2[1], old_chain.j3[0] - x2[0])
        q2 = phi_b2 - th[1]
        q1 = q2 - th[0]
        c_left = x2 - b * np.array([math.cos(q2), math.sin(q2)]) \
            - a * np.array([math.cos(q1), math.sin(q1)])
        c_right = old_chain.c_right
    elif new_left == old.left:
        j1 = old_chain.j1
        q2 = math.atan2(x2[1] - j1[1], x2[0] - j1[0])
        c_left = old_chain.c_left
        j3 = x2 + b * np.array([math.cos(q2 + th[1]), math.sin(q2 + th[1])])
        c_right = j3 + a * np.array([math.cos(q2 + th[1] + th[2]), math.sin(q2 + th[1] + th[2])])
    else:
        raise InputError(f"transfer from {old.chart} to {chart_name(new_left, new_right)} "
                         "keeps neither contact")
    if abs(c_left[0]) > tolerance or abs(c_right[0] - wall_gap) > tolerance:
        raise InputError(f"transfer to {chart_name(new_left, new_right)} puts the contacts at "
                         f"x={c_left[0]:.4g}, {c_right[0]:.4g} m, not on the walls")
    return Stance(new_left, new_right, float(c_left[1]), float(c_right[1]))


# ----------------------------------------------------------------- joint readings
#: Names of the chart coordinates when a joint reading gives q directly.
Q_NAMES = ("q1", "q2")


@dataclass(frozen=True)
class JointReading:
    """A joint state as received: names and positions (rad); ``frame`` is the chart when the
    positions are the chart coordinates q1, q2, else empty."""

    names: tuple[str, ...]
    positions: tuple[float, ...]
    frame: str = ""

    def __post_init__(self) -> None:
        if len(self.names) != len(self.positions):
            raise InputError(f"joint state names {len(self.names)} joints but gives "
                             f"{len(self.positions)} positions")
        if len(set(self.names)) != len(self.names):
            raise InputError(f"joint state names a joint twice: {list(self.names)}")
        if not all(math.isfinite(v) for v in self.positions):
            raise InputError(f"joint state has a non-finite position: {list(self.positions)}")

    def value(self, name: str) -> float | None:
        return self.positions[self.names.index(name)] if name in self.names else None


def q_from_reading(reading: JointReading, stance: Stance, model: PlanarClimber | None,
                   tolerance: float = 1e-3) -> np.ndarray:
    """q (rad) in ``stance``'s chart from a joint reading that gives either q1, q2 (with
    ``frame`` = the chart) or the angles of the pair's three joints (rad; ``model`` is only
    needed for those, ``tolerance`` in m).

    >>> s = Stance("limb1", "limb2", 0.0, 0.0)
    >>> q_from_reading(JointReading(("q1", "q2"), (0.1, 0.2), s.chart), s, None).tolist()
    [0.1, 0.2]
    """
    if all(n in reading.names for n in Q_NAMES):
        if reading.frame != stance.chart:
            raise InputError(f"joint state gives q1, q2 in chart {reading.frame!r} but the "
                             f"current stance is {stance.chart!r}")
        return np.array([reading.value(n) for n in Q_NAMES], dtype=float)
    if all(n in reading.names for n in stance.joint_names):
        th = [reading.value(n) for n in stance.joint_names]
        return q_from_joint_angles(model, th, tolerance)
    raise InputError(f"joint state does not name the joints of {stance.chart}: need "
                     f"{list(stance.joint_names)} (or q1, q2 with frame_id {stance.chart!r}), "
                     f"got {list(reading.names)}")


def reading_of(stance: Stance, model: PlanarClimber, q: Sequence[float]) -> JointReading:
    """The joint reading (three joint angles, rad) of configuration q (rad) in ``stance``."""
    th = joint_angles(model, np.asarray(q, dtype=float))
    return JointReading(stance.joint_names, tuple(float(v) for v in th))

"""Kinematics of the planar two-limb climber (design note, section 2).

Stance frame: left contact C_L = (0, 0), right contact C_R = (L, h); x across the gap,
y up; lengths in metres, angles in radians, counter-clockwise from +x.

Every function works elementwise on numpy arrays *and* on :class:`~.interval.Interval`
operands (then it returns enclosures), so the point evaluation and the cell tests share
one formula.

Example
-------
>>> import numpy as np
>>> J1, X2 = limb1_points(np.array(0.0), np.array(np.pi / 2), 0.5, 0.5)
>>> [float(v) for v in X2]
[0.5, 0.5]
>>> J3 = limb2_knee(X2, (1.0, 0.0), 0.5, 0.5, sigma=-1.0)
>>> [round(float(v), 12) for v in J3]
[0.5, 0.0]
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Union

import numpy as np

from fws_planner.core import interval as iv

if TYPE_CHECKING:
    from fws_planner.core.dual import Dual

Vec = tuple  # (x, y) of arrays or Intervals
#: An operand of the formulas: a number or array, an Interval (enclosures) or a Dual
#: (forward-mode derivatives, possibly of Intervals).
Value = Union[np.ndarray, iv.Interval, "Dual", float]

#: sigma of the knee of limb 2 for each pose P: P = 1 elbow-down (clockwise of X2 -> C_R).
POSE_SIGMA = {1: -1.0, 2: 1.0}
#: sigma of the knee of limb 1 for the left elbow: "down" = clockwise of C_L -> X2.
ELBOW_SIGMA = {"down": -1.0, "up": 1.0}


def limb1_points(q1: Value, q2: Value, a: float, b: float) -> tuple[Vec, Vec]:
    """Knee J1 and body X2 (m) of limb 1 from the absolute link angles q1, q2 (rad); link
    lengths a, b (m)."""
    J1 = (a * iv.cos(q1), a * iv.sin(q1))
    X2 = (J1[0] + b * iv.cos(q2), J1[1] + b * iv.sin(q2))
    return J1, X2


def knee_of_two_link(base: Vec, tip: Vec, l_base: float, l_tip: float, sigma: float) -> Vec:
    """Knee K of a two-link chain with |K - base| = l_base and |tip - K| = l_tip (m).

    ``sigma = -1`` puts K clockwise of the direction base -> tip, ``+1`` counter-clockwise.
    Uses K = base + alpha D + sigma beta D_perp with D = tip - base, written so that each
    operand appears once where possible (tight enclosures for intervals). Only valid
    where the tip is reachable (|l_base - l_tip| <= |D| <= l_base + l_tip).
    """
    Dx, Dy = tip[0] - base[0], tip[1] - base[1]
    d2 = iv.sq(Dx) + iv.sq(Dy)
    inv_d2 = 1.0 / d2
    alpha = 0.5 + (0.5 * (l_base**2 - l_tip**2)) * inv_d2
    beta = iv.sqrt(l_base**2 * inv_d2 - iv.sq(alpha))
    return (
        base[0] + alpha * Dx - sigma * beta * Dy,
        base[1] + alpha * Dy + sigma * beta * Dx,
    )


def limb2_knee(X2: Vec, C_R: Vec, a: float, b: float, sigma: float) -> Vec:
    """Knee J3 of limb 2 (X2 --b--> J3 --a--> C_R, all in m); sigma from :data:`POSE_SIGMA`.

    J3 is clockwise of X2 -> C_R for sigma = -1 (elbow-down when X2 is left of C_R).
    Written through angles, J3 = C_R - a u(psi) with psi = phi - sigma gamma, phi the
    direction of D = C_R - X2 and gamma the angle at C_R (law of cosines), because the
    interval enclosure of this form is far tighter than the algebraic one: each of phi,
    |D| and gamma is bounded almost exactly over a box.
    """
    psi = limb2_link_a_angle(X2, C_R, a, b, sigma)
    return (C_R[0] - a * iv.cos(psi), C_R[1] - a * iv.sin(psi))


def limb2_link_a_angle(X2: Vec, C_R: Vec, a: float, b: float, sigma: float) -> Value:
    """Angle psi (rad) of the vector C_R - J3 (limb 2's link a, pointing at the wall)."""
    Dx, Dy = C_R[0] - X2[0], C_R[1] - X2[1]
    phi = iv.angle(Dx, Dy)
    d = iv.sqrt(iv.sq(Dx) + iv.sq(Dy))
    cos_gamma = (0.5 / a) * d + (0.5 * (a * a - b * b) / a) / d
    gamma = iv.arccos(cos_gamma)
    return phi - sigma * gamma


def reach_margin(X2: Vec, C_R: Vec, a: float, b: float) -> np.ndarray:
    """Signed distance (m) from X2 to the annulus limb 2 can reach: > 0 inside."""
    d = np.hypot(C_R[0] - X2[0], C_R[1] - X2[1])
    return np.minimum(d - abs(a - b), (a + b) - d)


def ik_limb1(X: np.ndarray, a: float, b: float, elbow: str = "down") -> np.ndarray:
    """Joint coordinates (q1, q2) (rad) that put the body at ``X`` (..., 2) (m) with the left elbow
    ``"down"`` (knee clockwise of C_L -> X) or ``"up"``. NaN where X is out of reach.

    >>> import numpy as np
    >>> q = ik_limb1(np.array([0.5, 0.5]), 0.5, 0.5)
    >>> [round(float(v), 12) for v in q]
    [0.0, 1.570796326795]
    """
    X = np.asarray(X, dtype=float)
    x, y = X[..., 0], X[..., 1]
    r = np.hypot(x, y)
    ok = (r <= a + b) & (r >= abs(a - b)) & (r > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        J1 = knee_of_two_link((0.0 * x, 0.0 * y), (x, y), a, b, ELBOW_SIGMA[elbow])
    q1 = np.arctan2(J1[1], J1[0])
    q2 = np.arctan2(y - J1[1], x - J1[0])
    q = np.stack([q1, q2], axis=-1)
    return np.where(ok[..., None], q, np.nan)


def joint_angles(q1: Value, q2: Value, J1: Vec, X2: Vec, J3: Vec,
                 C_R: Vec) -> tuple[Value, Value, Value]:
    """Relative joint angles (rad), unwrapped: knee 1, body joint 2, knee 3.

    theta1 = q2 - q1 (link b of limb 1 relative to link a), theta2 = angle(J3 - X2) - q2
    (limb 2's link b relative to limb 1's), theta3 = angle(C_R - J3) - angle(J3 - X2).
    """
    phi_b2 = iv.angle(J3[0] - X2[0], J3[1] - X2[1])
    phi_a2 = iv.angle(C_R[0] - J3[0], C_R[1] - J3[1])
    return q2 - q1, phi_b2 - q2, phi_a2 - phi_b2

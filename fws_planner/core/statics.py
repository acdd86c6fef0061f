"""Statics of the planar climber: equilibrium, null space, torques and constraint rows.

Unknowns are the wall forces on the robot c = (fLx, fLy, fRx, fRy) (N). The load
F = (Fx, Fy, Mz) acts at the body X2. Equilibrium of the whole robot, forces and moments
about X2 (design note, section 2):

    fL + fR + F = 0,    (C_L - X2) x fL + (C_R - X2) x fR + Mz = 0      i.e.  A(q) c = -F.

Joint torques (N m) are linear in c: tau1 = (C_L - J1) x fL, tau2 = (C_L - X2) x fL,
tau3 = (C_R - J3) x fR. Constraints (all linear in c):

    |fLy| <= mu_L fLx,   |fRy| <= -mu_R fRx,   tau_min_i <= tau_i <= tau_max_i.

Two routes give the same rows G lam <= R in the null-space coordinate lam (N):

* :func:`reference_rows` - obviously correct: A, pinv(A), scipy's null_space, one
  configuration at a time. Used by the LP routes and the tests.
* :func:`closed_form_rows` - the analytic parametrisation used for speed and for the
  cell tests' interval bounds. The null space of A is the squeeze along C_L C_R, the
  unit vector e = (L, h)/|(L, h)|, whatever q is: c = c0(q) + lam (e, -e)/sqrt(2). The
  particular solution c0 puts fL = t e_perp with t = (Mz - (C_R - X2) x F)/ell (the
  moment balance fixes fL's component across e). Any particular solution gives the same
  d*, since d* is a half-width.

Both accept numpy arrays and (closed form only) :class:`~fws_planner.core.interval.Interval`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import scipy.linalg

if TYPE_CHECKING:
    from fws_planner.core.kinematics import Value, Vec

#: Names of the ten force rows, in order.
ROW_NAMES = (
    "friction_left", "friction_left", "friction_right", "friction_right",
    "actuator_1", "actuator_1", "actuator_2", "actuator_2", "actuator_3", "actuator_3",
)

_S2 = 1.0 / math.sqrt(2.0)


def cross(ax: Value, ay: Value, bx: Value, by: Value) -> Value:
    """z-component of the planar cross product a x b."""
    return ax * by - ay * bx


def equilibrium(X2: Sequence[float], C_R: Sequence[float],
                force: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """A (3, 4) and right-hand side -F (3,) at one configuration (body at X2, floats, m;
    F = (Fx, Fy, Mz) in N, N, N m)."""
    rL = (-X2[0], -X2[1])
    rR = (C_R[0] - X2[0], C_R[1] - X2[1])
    A = np.array([
        [1.0, 0.0, 1.0, 0.0],
        [0.0, 1.0, 0.0, 1.0],
        [-rL[1], rL[0], -rR[1], rR[0]],
    ])
    return A, -np.asarray(force, dtype=float)


def torque_matrix(J1: Sequence[float], X2: Sequence[float], J3: Sequence[float],
                  C_R: Sequence[float]) -> np.ndarray:
    """T (3, 4) with tau = T c (N m), one configuration (points J1, X2, J3, C_R in m)."""
    m1 = (-J1[0], -J1[1])
    m2 = (-X2[0], -X2[1])
    m3 = (C_R[0] - J3[0], C_R[1] - J3[1])
    return np.array([
        [-m1[1], m1[0], 0.0, 0.0],
        [-m2[1], m2[0], 0.0, 0.0],
        [0.0, 0.0, -m3[1], m3[0]],
    ])


def constraint_matrix(T: np.ndarray, mu_left: float, mu_right: float, tau_min: Sequence[float],
                      tau_max: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """H (10, 4), k (10,) with H c <= k, rows in the order of :data:`ROW_NAMES`; torque
    limits ``tau_min``, ``tau_max`` per joint (N m)."""
    H = np.zeros((10, 4))
    k = np.zeros(10)
    H[0] = (-mu_left, 1.0, 0.0, 0.0)    # fLy - mu_L fLx <= 0
    H[1] = (-mu_left, -1.0, 0.0, 0.0)   # -fLy - mu_L fLx <= 0
    H[2] = (0.0, 0.0, mu_right, 1.0)    # fRy + mu_R fRx <= 0
    H[3] = (0.0, 0.0, mu_right, -1.0)   # -fRy + mu_R fRx <= 0
    for i in range(3):
        H[4 + 2 * i] = T[i]
        k[4 + 2 * i] = tau_max[i]
        H[5 + 2 * i] = -T[i]
        k[5 + 2 * i] = -tau_min[i]
    return H, k


def reference_rows(A: np.ndarray, rhs: np.ndarray, H: np.ndarray,
                   k: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows g (10, dim null) and r (10,) of H c <= k with c = c0 + N lam.

    Returns (g, r, c0, N): c0 = pinv(A) rhs (minimum norm), N = orthonormal null basis.
    """
    c0 = np.linalg.pinv(A) @ rhs
    N = scipy.linalg.null_space(A)
    return H @ N, k - H @ c0, c0, N


def squeeze_frame(L: float, h: float) -> tuple[tuple[float, float], tuple[float, float], float]:
    """Unit vector e along C_L C_R, e_perp (e rotated +90 deg), and ell = |C_R - C_L| (m)."""
    ell = math.hypot(L, h)
    e = (L / ell, h / ell)
    return e, (-e[1], e[0]), ell


def transverse_force(X2: Vec, L: float, h: float, force: Sequence[float]) -> Value:
    """t (N): fL's component along e_perp, fixed by the moment balance about X2 (m)."""
    _, _, ell = squeeze_frame(L, h)
    Fx, Fy, Mz = force
    Dx, Dy = L - X2[0], h - X2[1]
    return (Mz - (Dx * Fy - Dy * Fx)) * (1.0 / ell)


def closed_form_rows(J1: Vec, X2: Vec, J3: Vec, L: float, h: float, force: Sequence[float],
                     mu_left: float, mu_right: float, tau_min: Sequence[float],
                     tau_max: Sequence[float]) -> tuple[list[Value], list[Value]]:
    """The ten rows (G, R) of G lam <= R, as lists of arrays or Intervals (points J1, X2,
    J3 and L, h in m; load in N, N m; torque limits in N m).

    lam is the coordinate along the orthonormal null vector (e, -e)/sqrt(2), so that
    fL = t e_perp + lam e / sqrt(2) and fR = -F - fL.
    """
    e, ep, _ = squeeze_frame(L, h)
    Fx, Fy, _ = force
    t = transverse_force(X2, L, h, force)
    G: list[Value] = []
    R: list[Value] = []

    def left(hx: Value, hy: Value, k: float) -> None:
        # h . fL <= k with fL = t ep + lam e/sqrt2
        G.append((hx * e[0] + hy * e[1]) * _S2)
        R.append(k - t * (hx * ep[0] + hy * ep[1]))

    def right(hx: Value, hy: Value, k: float) -> None:
        # h . fR <= k with fR = -F - t ep - lam e/sqrt2
        G.append(-(hx * e[0] + hy * e[1]) * _S2)
        R.append(k + (hx * Fx + hy * Fy) + t * (hx * ep[0] + hy * ep[1]))

    left(-mu_left, 1.0, 0.0)
    left(-mu_left, -1.0, 0.0)
    right(mu_right, 1.0, 0.0)
    right(mu_right, -1.0, 0.0)
    # torque rows: tau = m x f = (-m_y) f_x + m_x f_y
    levers = ((0.0 - J1[0], 0.0 - J1[1]), (0.0 - X2[0], 0.0 - X2[1]), (L - J3[0], h - J3[1]))
    for i, (m, side) in enumerate(zip(levers, (left, left, right))):
        side(-m[1], m[0], tau_max[i])
        side(m[1], -m[0], -tau_min[i])
    return G, R


def contact_forces(X2: Vec, lam: np.ndarray, L: float, h: float,
                   force: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Wall forces (fL, fR) (N) as (..., 2) arrays at squeeze lam (N), closed form."""
    e, ep, _ = squeeze_frame(L, h)
    t = transverse_force(X2, L, h, force)
    fL = np.stack([t * ep[0] + lam * e[0] * _S2, t * ep[1] + lam * e[1] * _S2], axis=-1)
    fR = -np.asarray(force[:2]) - fL
    return fL, fR


def torques(J1: Vec, X2: Vec, J3: Vec, fL: np.ndarray, fR: np.ndarray, L: float,
            h: float) -> np.ndarray:
    """Joint torques (..., 3) (N m) from the wall forces (N)."""
    t1 = cross(-J1[0], -J1[1], fL[..., 0], fL[..., 1])
    t2 = cross(-X2[0], -X2[1], fL[..., 0], fL[..., 1])
    t3 = cross(L - J3[0], h - J3[1], fR[..., 0], fR[..., 1])
    return np.stack([t1, t2, t3], axis=-1)


def friction_ratios(fL: np.ndarray, fR: np.ndarray) -> np.ndarray:
    """Tangential / normal force at (left, right) contact (..., 2) from the wall forces fL, fR
    (N); inf if not pushing."""
    with np.errstate(divide="ignore", invalid="ignore"):
        left = np.where(fL[..., 0] > 0, np.abs(fL[..., 1]) / fL[..., 0], np.inf)
        right = np.where(fR[..., 0] < 0, np.abs(fR[..., 1]) / -fR[..., 0], np.inf)
    return np.stack([left, right], axis=-1)

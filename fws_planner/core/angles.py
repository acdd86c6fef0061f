"""Angles of periodic axes: the one ±π wrap of the package.

Every angle the package wraps goes through :func:`wrap_angle` (to [-π, π)) or
:func:`wrapped_difference`; :func:`fws_planner.core.tree.wrap_into` wraps into a model's
own box, which for the climber is the same [-π, π).

Examples
--------
>>> import numpy as np
>>> float(wrap_angle(3 * np.pi / 2))
-1.5707963267948966
>>> round(float(wrapped_difference(np.pi - 0.1, -np.pi + 0.1)), 12)
-0.2
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike


def wrap_angle(t: ArrayLike) -> np.ndarray:
    """Angles ``t`` (rad) wrapped to [-π, π), elementwise.

    Parameters
    ----------
    t : array_like
        Angles in radians, any shape.

    Returns
    -------
    numpy.ndarray
        The same angles (rad) in [-π, π).

    Examples
    --------
    >>> float(wrap_angle(np.pi))
    -3.141592653589793
    """
    return (np.asarray(t, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def wrapped_difference(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """The shortest signed difference ``a - b`` (rad) of two angles, in [-π, π).

    Parameters
    ----------
    a, b : array_like
        Angles in radians (broadcast together).

    Returns
    -------
    numpy.ndarray
        ``a - b`` wrapped to [-π, π) (rad).

    Examples
    --------
    >>> round(float(wrapped_difference(0.1, 2 * np.pi)), 12)
    0.1
    """
    return wrap_angle(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))


def wrap_into(model: Any, q: ArrayLike) -> np.ndarray:
    """Configurations ``q`` (..., n) with their periodic axes wrapped into the model's box
    [lower, upper) (rad); other axes unchanged.

    Parameters
    ----------
    model : RobotModel
        Supplies ``lower``, ``upper`` (rad) and ``periodic`` per axis.
    q : array_like
        Configurations, last axis of size n.

    Returns
    -------
    numpy.ndarray
        A wrapped copy of ``q``.
    """
    q = np.array(q, dtype=float, copy=True)
    span = model.upper - model.lower
    for j, per in enumerate(model.periodic):
        if per:
            q[..., j] = model.lower[j] + np.mod(q[..., j] - model.lower[j], span[j])
    return q


def nearest_image(model: Any, q: ArrayLike, ref: ArrayLike) -> np.ndarray:
    """The copy of ``q`` (shifted by whole periods on periodic axes) nearest to ``ref``.

    Parameters
    ----------
    model : RobotModel
        Supplies ``lower``, ``upper`` (rad) and ``periodic`` per axis.
    q, ref : array_like
        Configurations (..., n), broadcast together.

    Returns
    -------
    numpy.ndarray
        ``ref + d`` with d = q - ref reduced to (-period/2, period/2] on periodic axes.
    """
    q, ref = np.asarray(q, dtype=float), np.asarray(ref, dtype=float)
    span = model.upper - model.lower
    d = q - ref
    per = np.asarray(model.periodic, dtype=bool)
    d = np.where(per, d - span * np.round(d / span), d)
    return ref + d

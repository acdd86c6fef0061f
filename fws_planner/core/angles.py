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

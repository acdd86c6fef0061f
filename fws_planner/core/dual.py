"""Forward-mode derivatives over numpy arrays or intervals, for mean-value enclosures.

A :class:`Dual` carries a value and its gradient with respect to the n box coordinates.
With interval values and interval gradients evaluated over a box, the gradient enclosure
bounds every partial derivative over the whole box, which gives the *mean-value form*

    f(box) ⊆ f(c) + sum_j f_j'(box) * [-w_j, w_j]      (c the centre, w the half-widths)

whose overestimation shrinks with the square of the box size, against linearly for the
plain interval extension. The cell tests intersect both enclosures.

The elementary functions of :mod:`fws_planner.core.interval` (cos, sin, sqrt, arccos, angle,
sq) accept a Dual, so the kinematics and statics formulas run unchanged.

Example
-------
>>> import numpy as np
>>> from fws_planner.core import interval as iv
>>> x = Dual(np.array([0.5]), (np.array([1.0]),))
>>> y = x * iv.cos(x)                      # d/dx x cos x = cos x - x sin x
>>> round(float(y.grad[0][0]), 6) == round(float(np.cos(0.5) - 0.5 * np.sin(0.5)), 6)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from fws_planner.core.interval import Interval


def _zero_like(g: Any) -> Any:
    return 0.0


@dataclass(frozen=True)
class Dual:
    """Value ``val`` and gradient ``grad`` (a tuple of n entries) of one quantity."""

    val: Any
    grad: tuple

    def _lift(self, other: Any) -> Dual:
        if isinstance(other, Dual):
            return other
        return Dual(other, tuple(0.0 for _ in self.grad))

    def __add__(self, other: Any) -> Dual:
        o = self._lift(other)
        return Dual(self.val + o.val, tuple(a + b for a, b in zip(self.grad, o.grad)))

    __radd__ = __add__

    def __neg__(self) -> Dual:
        return Dual(-self.val, tuple(-g for g in self.grad))

    def __sub__(self, other: Any) -> Dual:
        return self + (-self._lift(other))

    def __rsub__(self, other: Any) -> Dual:
        return self._lift(other) - self

    def __mul__(self, other: Any) -> Dual:
        if not isinstance(other, Dual):
            return Dual(self.val * other, tuple(g * other for g in self.grad))
        return Dual(
            self.val * other.val,
            tuple(ga * other.val + self.val * gb for ga, gb in zip(self.grad, other.grad)),
        )

    __rmul__ = __mul__

    def reciprocal(self) -> Dual:
        inv = _recip(self.val)
        inv2 = -(inv * inv) if not isinstance(inv, Interval) else -(inv.sq())
        return Dual(inv, tuple(inv2 * g for g in self.grad))

    def __truediv__(self, other: Any) -> Dual:
        if not isinstance(other, Dual):
            return self * _recip(other)
        return self * other.reciprocal()

    def __rtruediv__(self, other: Any) -> Dual:
        return self.reciprocal() * other


def _recip(x: Any) -> Any:
    if isinstance(x, Interval):
        return x.reciprocal()
    with np.errstate(divide="ignore"):
        return 1.0 / np.asarray(x, dtype=float)


def seed(values: list[Any]) -> list[Dual]:
    """Independent variables: the j-th gets gradient e_j."""
    n = len(values)
    return [Dual(v, tuple(1.0 if k == j else 0.0 for k in range(n))) for j, v in
            enumerate(values)]


def mean_value(centre_value: np.ndarray, d: Dual, half_width: np.ndarray) -> Interval:
    """Mean-value enclosure f(c) + sum_j f_j'(box) [-w_j, w_j]; NaN parts become unbounded.

    ``half_width`` has shape (M, n); ``d.grad`` entries are Intervals (or scalars) over the box.
    """
    radius = np.zeros_like(np.asarray(centre_value, dtype=float))
    for j, g in enumerate(d.grad):
        if isinstance(g, Interval):
            m = np.maximum(np.abs(g.lo), np.abs(g.hi))
        else:
            m = np.abs(np.asarray(g, dtype=float))
        m = np.where(np.isnan(m), np.inf, m)
        with np.errstate(invalid="ignore"):
            radius = radius + np.where(m == 0.0, 0.0, m * half_width[:, j])
    return Interval(centre_value - radius, centre_value + radius)

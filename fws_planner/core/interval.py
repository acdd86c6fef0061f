"""Vectorised interval arithmetic on numpy arrays, for the cell tests' rigorous bounds.

An :class:`Interval` holds elementwise lower and upper bounds ``lo <= x <= hi``. Every
operation returns an enclosure of all values the exact expression takes when its operands
range over their intervals (the natural interval extension). Enclosures can be wider than
the true range (the dependency problem) but never narrower, so a test built on them can
answer "mixed" too often but never mislabels a cell. Rounding is not directed; the cell
tests add a relative safety slack (:data:`SLACK`) before deciding.

Example
-------
>>> import numpy as np
>>> x = Interval(np.array([-1.0]), np.array([2.0]))
>>> (x * x).lo, (x * x).hi
(array([-2.]), array([4.]))
>>> x.sq().lo, x.sq().hi
(array([0.]), array([4.]))
>>> c = cos(Interval(np.array([-0.5]), np.array([0.5])))
>>> float(c.hi[0])
1.0
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

import numpy as np

#: Relative widening applied to interval bounds before a decision, against rounding.
SLACK = 1e-9

Num = Union["Interval", np.ndarray, float]


@dataclass(frozen=True)
class Interval:
    """Elementwise interval ``[lo, hi]`` over numpy arrays (any shape, same for both)."""

    lo: np.ndarray
    hi: np.ndarray

    @staticmethod
    def point(x: np.ndarray | float) -> Interval:
        a = np.asarray(x, dtype=float)
        return Interval(a, a)

    @property
    def mid(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    @property
    def width(self) -> np.ndarray:
        return self.hi - self.lo

    def __add__(self, other: Num) -> Interval:
        o = _as_interval(other)
        return Interval(self.lo + o.lo, self.hi + o.hi)

    __radd__ = __add__

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other: Num) -> Interval:
        o = _as_interval(other)
        return Interval(self.lo - o.hi, self.hi - o.lo)

    def __rsub__(self, other: Num) -> Interval:
        return _as_interval(other) - self

    def __mul__(self, other: Num) -> Interval:
        if not isinstance(other, Interval):
            k = np.asarray(other, dtype=float)
            a, b = _times(((self.lo, k), (self.hi, k)))
            return Interval(np.minimum(a, b), np.maximum(a, b))
        p = _times(((self.lo, other.lo), (self.lo, other.hi),
                    (self.hi, other.lo), (self.hi, other.hi)))
        return Interval(
            np.minimum(np.minimum(p[0], p[1]), np.minimum(p[2], p[3])),
            np.maximum(np.maximum(p[0], p[1]), np.maximum(p[2], p[3])),
        )

    __rmul__ = __mul__

    def reciprocal(self) -> Interval:
        """1/x; where the interval contains 0 the result is (-inf, inf)."""
        straddle = (self.lo <= 0.0) & (self.hi >= 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = np.where(straddle, -np.inf, 1.0 / self.hi)
            hi = np.where(straddle, np.inf, 1.0 / self.lo)
        return Interval(lo, hi)

    def __truediv__(self, other: Num) -> Interval:
        return self * _as_interval(other).reciprocal()

    def __rtruediv__(self, other: Num) -> Interval:
        return _as_interval(other) * self.reciprocal()

    def sq(self) -> Interval:
        """x**2, tighter than x*x (the two factors are the same variable)."""
        a, b = self.lo * self.lo, self.hi * self.hi
        lo = np.where((self.lo <= 0.0) & (self.hi >= 0.0), 0.0, np.minimum(a, b))
        return Interval(lo, np.maximum(a, b))

    def clip_below(self, floor: float) -> Interval:
        """Intersect with [floor, inf): valid when the exact value is known to be >= floor."""
        return Interval(np.maximum(self.lo, floor), np.maximum(self.hi, floor))


def _times(pairs: tuple[tuple[np.ndarray, np.ndarray], ...]) -> list[np.ndarray]:
    """The products a * b of the ``pairs``, with 0 * inf = 0 (an exact zero factor, e.g. a
    constant's derivative). One NaN check for all of them (their sum is NaN wherever one
    is): this runs thousands of times per build, on small arrays."""
    with np.errstate(invalid="ignore"):
        out = [a * b for a, b in pairs]
        total = out[0] + out[1] if len(out) == 2 else sum(out[1:], out[0])
    if np.isnan(total).any():
        out = [np.where(np.isnan(p) & ((a == 0.0) | (b == 0.0)), 0.0, p)
               for p, (a, b) in zip(out, pairs)]
    return out


def _as_interval(x: Num) -> Interval:
    return x if isinstance(x, Interval) else Interval.point(x)


def _dual(x: object) -> bool:
    return type(x).__name__ == "Dual"


def sqrt(x: Num) -> Num:
    """Square root; an interval's negative part is clipped (callers know the value >= 0)."""
    if _dual(x):
        r = sqrt(x.val)
        k = 0.5 / r if not isinstance(r, Interval) else r.reciprocal() * 0.5
        return type(x)(r, tuple(k * g for g in x.grad))
    if isinstance(x, Interval):
        return Interval(np.sqrt(np.maximum(x.lo, 0.0)), np.sqrt(np.maximum(x.hi, 0.0)))
    return np.sqrt(np.maximum(x, 0.0))


def cos(x: Num) -> Num:
    """Cosine; for an interval the exact range (extrema at multiples of pi included)."""
    if _dual(x):
        k = -sin(x.val)
        return type(x)(cos(x.val), tuple(k * g for g in x.grad))
    if not isinstance(x, Interval):
        return np.cos(x)
    lo, hi = x.lo, x.hi
    c_lo, c_hi = np.cos(lo), np.cos(hi)
    out_lo = np.minimum(c_lo, c_hi)
    out_hi = np.maximum(c_lo, c_hi)
    # contains 2k*pi -> max 1; contains (2k+1)*pi -> min -1
    k_max = np.ceil(lo / (2 * np.pi))
    has_max = 2 * np.pi * k_max <= hi
    k_min = np.ceil((lo - np.pi) / (2 * np.pi))
    has_min = 2 * np.pi * k_min + np.pi <= hi
    out_hi = np.where(has_max, 1.0, out_hi)
    out_lo = np.where(has_min, -1.0, out_lo)
    return Interval(out_lo, out_hi)


def sin(x: Num) -> Num:
    """Sine, as cos(x - pi/2)."""
    if _dual(x):
        k = cos(x.val)
        return type(x)(sin(x.val), tuple(k * g for g in x.grad))
    if not isinstance(x, Interval):
        return np.sin(x)
    return cos(x - np.pi / 2)


def arccos(x: Num) -> Num:
    """arccos, arguments clipped to [-1, 1] (decreasing, so the bounds swap)."""
    if _dual(x):
        s1 = sqrt(1.0 - sq(x.val))
        k = -(s1.reciprocal() if isinstance(s1, Interval) else 1.0 / s1)
        return type(x)(arccos(x.val), tuple(k * g for g in x.grad))
    if isinstance(x, Interval):
        lo = np.clip(x.lo, -1.0, 1.0)
        hi = np.clip(x.hi, -1.0, 1.0)
        return Interval(np.arccos(hi), np.arccos(lo))
    return np.arccos(np.clip(x, -1.0, 1.0))


def sq(x: Num) -> Num:
    """Square of a number, an interval or a Dual."""
    if _dual(x):
        return type(x)(sq(x.val), tuple(2.0 * x.val * g for g in x.grad))
    return x.sq() if isinstance(x, Interval) else x * x


def angle(x: Num, y: Num) -> Num:
    """atan2(y, x); for an interval vector (a box not containing the origin) an enclosure
    of the angle, unwrapped around the angle of the box centre. Boxes that contain the
    origin get (-inf, inf)."""
    if _dual(x) or _dual(y):
        D = type(x) if _dual(x) else type(y)
        xd = x if _dual(x) else D(x, tuple(0.0 for _ in y.grad))
        yd = y if _dual(y) else D(y, tuple(0.0 for _ in x.grad))
        r2 = sq(xd.val) + sq(yd.val)
        inv = r2.reciprocal() if isinstance(r2, Interval) else 1.0 / r2
        grad = tuple((xd.val * gy - yd.val * gx) * inv for gx, gy in zip(xd.grad, yd.grad))
        return D(angle(xd.val, yd.val), grad)
    if not isinstance(x, Interval) and not isinstance(y, Interval):
        return np.arctan2(y, x)
    xi, yi = _as_interval(x), _as_interval(y)
    ref = np.arctan2(yi.mid, xi.mid)
    corners = [
        np.arctan2(yy, xx) for xx in (xi.lo, xi.hi) for yy in (yi.lo, yi.hi)
    ]
    rel = [np.angle(np.exp(1j * (c - ref))) for c in corners]
    lo = ref + np.minimum.reduce(rel)
    hi = ref + np.maximum.reduce(rel)
    contains_origin = (xi.lo <= 0) & (xi.hi >= 0) & (yi.lo <= 0) & (yi.hi >= 0)
    # a box straddling the negative x-axis far from the origin is handled by unwrapping;
    # the corner extremes are exact for a box that does not contain the origin.
    return Interval(np.where(contains_origin, -np.inf, lo), np.where(contains_origin, np.inf, hi))

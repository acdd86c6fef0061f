"""An analytic test model in any dimension n, to show the tree is generic in n.

C-space: q in [-pi, pi)^n, every axis periodic. Kinematic workspace: the ball
|q| < ``reach_radius`` (rad). One squeeze lam with two rows:

    lam <= |q - centre|^2 - radius^2        (upper bound: an obstacle ball)
    -lam <= 0                               (lower bound: push only)

so d* = (|q - centre|^2 - radius^2) / 2, feasible outside the obstacle ball. Everything
has exact interval bounds, so the model also checks the tree's bookkeeping exactly.

Example
-------
>>> import numpy as np
>>> m = BallModel(dim=3)
>>> round(float(m.rows(np.zeros(3))[1][0]), 12)
0.36
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fws_planner.core.interval import Interval
from fws_planner.core.robot import FEASIBLE


@dataclass(frozen=True)
class BallModel:
    """Reach ball of radius ``reach_radius`` with an obstacle ball (all in rad).

    Examples
    --------
    >>> from fws_planner import BallModel, build_force_workspace
    >>> fw = build_force_workspace(BallModel(dim=3), depth=3)
    >>> fw.model.dim, fw.n_leaves > 0
    (3, True)
    """

    dim: int = 3
    reach_radius: float = 2.5
    radius: float = 0.8
    offset: float = 1.0
    force_scale: float = 1.0
    row_names: tuple[str, ...] = ("obstacle", "push")
    lower: np.ndarray = field(init=False, repr=False)
    upper: np.ndarray = field(init=False, repr=False)
    periodic: tuple[bool, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "lower", np.full(self.dim, -np.pi))
        object.__setattr__(self, "upper", np.full(self.dim, np.pi))
        object.__setattr__(self, "periodic", (True,) * self.dim)

    @property
    def centre(self) -> np.ndarray:
        c = np.zeros(self.dim)
        c[0] = self.offset
        return c

    def key(self) -> str:
        return f"ball-{self.dim}-{self.reach_radius}-{self.radius}-{self.offset}"

    def body_position(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        return q[..., :2] if self.dim >= 2 else np.stack([q[..., 0], 0 * q[..., 0]], -1)

    def reach(self, q: np.ndarray) -> np.ndarray:
        return self.reach_radius - np.linalg.norm(np.asarray(q, dtype=float), axis=-1)

    def reach_box(self, lo: np.ndarray, hi: np.ndarray) -> Interval:
        near = np.clip(0.0, lo, hi)
        far = np.where(np.abs(lo) > np.abs(hi), lo, hi)
        return Interval(self.reach(far), self.reach(near))

    def joint_ok(self, q: np.ndarray) -> np.ndarray:
        return np.ones(np.asarray(q).shape[:-1], dtype=bool)

    def joint_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        return np.full(lo.shape[0], FEASIBLE, dtype=np.int8)

    def rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=float)
        r = np.sum((q - self.centre) ** 2, axis=-1) - self.radius**2
        G = np.broadcast_to(np.array([1.0, -1.0]), q.shape[:-1] + (2,))
        return G, np.stack([r, np.zeros_like(r)], axis=-1)

    def rows_box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[Interval, Interval]:
        c = self.centre
        near = np.clip(c, lo, hi) - c
        far = np.maximum(np.abs(lo - c), np.abs(hi - c))
        r_lo = np.sum(near**2, axis=-1) - self.radius**2
        r_hi = np.sum(far**2, axis=-1) - self.radius**2
        n = lo.shape[0]
        G = Interval(np.tile([1.0, -1.0], (n, 1)), np.tile([1.0, -1.0], (n, 1)))
        zeros = np.zeros(n)
        return G, Interval(np.stack([r_lo, zeros], -1), np.stack([r_hi, zeros], -1))

    def lp_rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        G, R = self.rows(np.asarray(q, dtype=float))
        return np.asarray(G)[:, None], np.asarray(R)

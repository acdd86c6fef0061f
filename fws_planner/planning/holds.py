"""Holds: the places on the two walls where a foot can push, each with its own friction.

A :class:`Hold` is a wall (``"left"``, x = 0, or ``"right"``, x = L), a height y in
``world`` (m) and a Coulomb friction coefficient mu (-). A climb (design note, section 6)
stands on a pair of holds at a time: the stance's FW is the two-limb FW with
h = y_right - y_left and mu_left, mu_right the holds' coefficients.

A :class:`HoldSet` is a validated, bounded collection (no duplicates, at most
:data:`MAX_HOLDS`); :func:`load_holds` reads one from a YAML file (``holds:``, a list of
``{wall: left|right, y: METRES, mu: COEFFICIENT}``), :func:`generated_holds` makes the
evenly spaced footholds of an ideal wall (the case without a hold file: one code path),
and :func:`holds_from_points` turns contact points in ``world`` (for example a point
cloud) into holds. Every refusal is one :class:`~fws_planner.exceptions.InputError` line
naming the hold, the value and why.

Examples
--------
>>> hs = HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.4, 0.5), Hold("left", 0.8, 0.3)])
>>> hs.heights("left").tolist(), [h.mu for h in hs.on("left")]
([0.0, 0.8], [0.8, 0.3])
>>> hs.find("right", 0.4)
1
>>> HoldSet([Hold("left", 0.0, 0.8), Hold("left", 0.0, 0.5)])
Traceback (most recent call last):
...
fws_planner.exceptions.InputError: holds 0 and 1 are both at y = 0 m on the left wall
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from fws_planner.core.params import load_yaml_file
from fws_planner.exceptions import InputError, ParameterError

#: The two walls: x = 0 and x = L.
WALLS = ("left", "right")
#: Most holds a climb may be given or generate (checked before any work).
MAX_HOLDS = 1000
#: Largest body rise (m) of one climb (checked before any work).
MAX_CLIMB = 100.0
#: Two holds on one wall closer than this (m) are the same hold.
DUPLICATE_TOLERANCE = 1e-6
#: Keys of one hold in a hold file.
HOLD_KEYS = ("wall", "y", "mu")


@dataclass(frozen=True)
class Hold:
    """A place on a wall where a foot can push.

    Attributes
    ----------
    wall : str
        ``"left"`` (x = 0) or ``"right"`` (x = L).
    y : float
        Height in ``world`` (m).
    mu : float
        Coulomb friction coefficient of the hold (-), >= 0.

    Examples
    --------
    >>> Hold("right", 1.2, 0.3).to_dict()
    {'wall': 'right', 'y': 1.2, 'mu': 0.3}
    >>> Hold("middle", 1.0, 0.5)
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.InputError: hold wall 'middle' is neither 'left' nor 'right'
    """

    wall: str
    y: float
    mu: float

    def __post_init__(self) -> None:
        if self.wall not in WALLS:
            raise InputError(f"hold wall {self.wall!r} is neither 'left' nor 'right'")
        for key in ("y", "mu"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise InputError(f"hold {key} {value!r} is not a number")
            if not math.isfinite(float(value)):
                raise InputError(f"hold {key} = {value} is not a finite number")
            object.__setattr__(self, key, float(value))
        if self.mu < 0:
            raise InputError(f"hold friction coefficient mu = {self.mu:g} is negative")

    def to_dict(self) -> dict[str, Any]:
        """JSON form ``{"wall", "y", "mu"}`` (m, -)."""
        return {"wall": self.wall, "y": self.y, "mu": self.mu}


class HoldSet:
    """A validated collection of holds, indexed as given.

    Parameters
    ----------
    holds : iterable of Hold
        The holds; their order gives their indices (``hold`` in a gait's JSON).

    Raises
    ------
    InputError
        If there are more than :data:`MAX_HOLDS` holds, or two on one wall at the same
        height (within :data:`DUPLICATE_TOLERANCE`).

    Examples
    --------
    >>> hs = HoldSet([Hold("right", 0.9, 0.5), Hold("right", 0.4, 0.8)])
    >>> len(hs), hs.indices("right").tolist(), hs.indices("left").tolist()
    (2, [1, 0], [])
    """

    def __init__(self, holds: Iterable[Hold]) -> None:
        items = tuple(holds)
        if len(items) > MAX_HOLDS:
            raise InputError(f"{len(items)} holds is more than the limit of {MAX_HOLDS}")
        for h in items:
            if not isinstance(h, Hold):
                raise InputError(f"a hold must be a Hold, got {type(h).__name__}")
        self.holds = items
        self.y = np.array([h.y for h in items], dtype=float)
        self.mu = np.array([h.mu for h in items], dtype=float)
        self._by_wall: dict[str, np.ndarray] = {}
        for wall in WALLS:
            idx = np.array([i for i, h in enumerate(items) if h.wall == wall], dtype=np.int64)
            idx = idx[np.argsort(self.y[idx], kind="stable")]
            gaps = np.diff(self.y[idx])
            close = np.nonzero(gaps <= DUPLICATE_TOLERANCE)[0]
            if close.size:
                i, j = sorted((int(idx[close[0]]), int(idx[close[0] + 1])))
                raise InputError(f"holds {i} and {j} are both at y = {self.y[i]:g} m on the "
                                 f"{wall} wall")
            self._by_wall[wall] = idx

    def __len__(self) -> int:
        return len(self.holds)

    def __iter__(self) -> Iterator[Hold]:
        return iter(self.holds)

    def __getitem__(self, i: int) -> Hold:
        return self.holds[i]

    def __repr__(self) -> str:
        return (f"HoldSet({len(self.indices('left'))} left, {len(self.indices('right'))} "
                f"right)")

    def indices(self, wall: str) -> np.ndarray:
        """Indices of the holds on ``wall``, lowest first."""
        return self._by_wall[wall]

    def heights(self, wall: str) -> np.ndarray:
        """Heights (m) of the holds on ``wall``, lowest first."""
        return self.y[self._by_wall[wall]]

    def on(self, wall: str) -> list[Hold]:
        """The holds on ``wall``, lowest first."""
        return [self.holds[i] for i in self._by_wall[wall]]

    def find(self, wall: str, y: float, tolerance: float = DUPLICATE_TOLERANCE) -> int | None:
        """Index of the hold on ``wall`` at height ``y`` (within ``tolerance`` m), or None."""
        idx = self._by_wall[wall]
        if idx.size == 0:
            return None
        k = int(np.argmin(np.abs(self.y[idx] - y)))
        return int(idx[k]) if abs(self.y[idx[k]] - y) <= tolerance else None

    def with_holds(self, extra: Sequence[Hold]) -> tuple[HoldSet, list[int]]:
        """This set with ``extra`` holds appended where no hold is at their place yet, and
        the index of each extra hold's place in the new set."""
        items = list(self.holds)
        where = []
        for h in extra:
            i = HoldSet(items).find(h.wall, h.y)
            if i is None:
                items.append(h)
                i = len(items) - 1
            where.append(i)
        return HoldSet(items), where

    def to_list(self) -> list[dict[str, Any]]:
        """JSON form: the holds in index order."""
        return [h.to_dict() for h in self.holds]


def start_holds(holds: HoldSet, names: tuple[float, float] | None = None) -> tuple[int, int]:
    """The start stance's holds: the lowest on each wall, or the holds at the heights
    ``names`` = (y_left, y_right) (m); InputError if a wall has none, a named hold is not
    in the set, or no hold lies above the start on either wall.

    >>> hs = HoldSet([Hold("left", 0.0, 0.8), Hold("right", 0.4, 0.8), Hold("left", 0.8, 0.8)])
    >>> start_holds(hs), start_holds(hs, (0.0, 0.4))
    ((0, 1), (0, 1))
    >>> start_holds(hs, (0.8, 0.4))
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.InputError: no hold above the start stance (left 0.8 m, right 0.4 m) ...
    """
    chosen = []
    for k, wall in enumerate(WALLS):
        idx = holds.indices(wall)
        if idx.size == 0:
            raise InputError(f"no hold on the {wall} wall; a stance needs one on each")
        if names is None:
            chosen.append(int(idx[0]))
            continue
        i = holds.find(wall, float(names[k]), tolerance=1e-6)
        if i is None:
            raise InputError(f"start hold: no hold at y = {names[k]:g} m on the {wall} wall")
        chosen.append(i)
    il, ir = chosen
    if holds.y[holds.indices("left")].max() <= holds.y[il] and \
            holds.y[holds.indices("right")].max() <= holds.y[ir]:
        raise InputError(f"no hold above the start stance (left {holds.y[il]:g} m, right "
                         f"{holds.y[ir]:g} m) on either wall")
    return il, ir


# --------------------------------------------------------------------------- sources
def load_holds(path: str | Path) -> HoldSet:
    """The holds of a YAML file: ``holds:``, a list of ``{wall, y, mu}``.

    Heights are measured from the ground (y >= 0, m); coefficients are >= 0.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    HoldSet

    Raises
    ------
    InputError
        One line naming the file, the hold and what is wrong: a missing or unreadable
        file, no ``holds:`` list, an entry with an unknown or missing key, a hold on
        neither wall, a negative or non-finite height or coefficient, a duplicate, too
        many holds.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "holds.yaml"
    >>> _ = f.write_text("holds:\\n  - {wall: left, y: 0.0, mu: 0.8}\\n"
    ...                  "  - {wall: right, y: -0.2, mu: 0.8}\\n")
    >>> load_holds(f)
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.InputError: holds file ...: hold 1: height y = -0.2 m is below ...
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"holds file {p}: no such file")
    try:  # the one YAML loader of parameter files: a size limit, no key given twice
        data = load_yaml_file(p, what="holds")
    except ParameterError as exc:
        reason = exc.reason.splitlines()[0]
        if reason.startswith("not valid YAML: "):
            reason = f"not readable YAML ({reason.removeprefix('not valid YAML: ')})"
        elif exc.key != "holds":  # a key given twice
            reason = f"key {exc.key!r} {reason}"
        raise InputError(f"holds file {p}: {reason}") from None
    if not isinstance(data, dict) or not isinstance(data.get("holds"), list):
        raise InputError(f"holds file {p}: expected a mapping with a 'holds:' list")
    if len(data["holds"]) > MAX_HOLDS:
        raise InputError(f"holds file {p}: {len(data['holds'])} holds is more than the limit "
                         f"of {MAX_HOLDS}")
    holds = []
    for k, entry in enumerate(data["holds"]):
        try:
            holds.append(_hold_entry(entry))
        except InputError as exc:
            raise InputError(f"holds file {p}: hold {k}: {exc}") from None
    try:
        return HoldSet(holds)
    except InputError as exc:
        raise InputError(f"holds file {p}: {exc}") from None


def _hold_entry(entry: Any) -> Hold:
    if not isinstance(entry, dict):
        raise InputError(f"expected a mapping {{wall, y, mu}}, got {entry!r}")
    unknown = sorted(set(map(str, entry)) - set(HOLD_KEYS))
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r}; a hold has {', '.join(HOLD_KEYS)}")
    missing = [k for k in HOLD_KEYS if k not in entry]
    if missing:
        raise InputError(f"missing key {missing[0]!r}")
    hold = Hold(str(entry["wall"]), entry["y"], entry["mu"])
    if hold.y < 0:
        raise InputError(f"height y = {hold.y:g} m is below the ground (y >= 0)")
    return hold


def generated_count(climb: float, spacing: float, reach: float) -> int:
    """How many holds :func:`generated_holds` makes for a climb of ``climb`` (m) with
    holds ``spacing`` (m) apart and limbs of ``reach`` (m) (an upper bound, computed
    without making them)."""
    per_wall = math.floor((float(climb) + 2.0 * float(reach)) / float(spacing) + 1e-9) + 2
    return 2 * per_wall


def generated_holds(y_left: float, y_right: float, top: float, spacing: float,
                    mu_left: float, mu_right: float) -> HoldSet:
    """Evenly spaced footholds on an ideal wall: ``y_left + m * spacing`` on the left wall
    and ``y_right + m * spacing`` on the right, m = 0, 1, ... up to ``top`` (m), with the
    walls' coefficients.

    Parameters
    ----------
    y_left, y_right : float
        The start contacts (m, ``world``): the lowest hold of each wall.
    top : float
        Highest useful hold height (m).
    spacing : float
        Distance between holds (m, > 0).
    mu_left, mu_right : float
        Friction coefficients of the walls (-).

    Returns
    -------
    HoldSet
        Left holds first, each wall lowest first.

    Raises
    ------
    ParameterError
        If ``spacing`` is not positive and finite, or the holds would be more than
        :data:`MAX_HOLDS` (checked before any is made).

    Examples
    --------
    >>> hs = generated_holds(0.0, 0.4, 0.9, 0.25, 0.8, 0.8)
    >>> hs.heights("left").tolist(), hs.heights("right").tolist()
    ([0.0, 0.25, 0.5, 0.75], [0.4, 0.65, 0.9])
    """
    if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0):
        raise ParameterError("foothold_spacing", spacing, "must be a positive number")
    counts = [max(0, math.floor((top - y) / spacing + 1e-9)) + 1 for y in (y_left, y_right)]
    if sum(counts) > MAX_HOLDS:
        raise ParameterError("foothold_spacing", spacing,
                             f"would generate {sum(counts)} holds up to y = {top:.4g} m, more "
                             f"than the limit of {MAX_HOLDS}")
    holds = []
    for wall, y0, mu, n in (("left", y_left, mu_left, counts[0]),
                            ("right", y_right, mu_right, counts[1])):
        holds += [Hold(wall, round(y0 + m * spacing, 9), mu) for m in range(n)]
    return HoldSet(holds)


def holds_from_points(points: npt.ArrayLike, mu: npt.ArrayLike, wall_gap: float,
                      tolerance: float = 0.005) -> HoldSet:
    """Holds from contact points in ``world`` (x, y[, z]) (m) and their coefficients.

    A point within ``tolerance`` (m) of x = 0 is a left-wall hold, of x = ``wall_gap`` a
    right-wall hold; any other point is refused (a hold off both walls), as are non-finite
    numbers, negative coefficients and duplicates.

    Examples
    --------
    >>> hs = holds_from_points([[0.0, 0.1], [0.304, 0.3]], [0.8, 0.5], 0.304)
    >>> [(h.wall, h.y, h.mu) for h in hs]
    [('left', 0.1, 0.8), ('right', 0.3, 0.5)]
    >>> holds_from_points([[0.15, 0.1]], [0.8], 0.304)
    Traceback (most recent call last):
    ...
    fws_planner.exceptions.InputError: hold 0 at x = 0.15 m is off both walls (x = 0 or ...
    """
    pts = np.asarray(points, dtype=float)
    mus = np.asarray(mu, dtype=float).reshape(-1)
    if pts.ndim != 2 or pts.shape[1] < 2 or pts.shape[0] != mus.shape[0]:
        raise InputError(f"holds need one (x, y) point and one mu each, got points of shape "
                         f"{pts.shape} and {mus.shape[0]} coefficients")
    if pts.shape[0] > MAX_HOLDS:
        raise InputError(f"{pts.shape[0]} holds is more than the limit of {MAX_HOLDS}")
    holds = []
    for k, (p, m) in enumerate(zip(pts, mus)):
        if not np.all(np.isfinite(p)):
            raise InputError(f"hold {k} has a non-finite coordinate: {p.tolist()}")
        if abs(p[0]) <= tolerance:
            wall = "left"
        elif abs(p[0] - wall_gap) <= tolerance:
            wall = "right"
        else:
            raise InputError(f"hold {k} at x = {p[0]:g} m is off both walls (x = 0 or "
                             f"x = {wall_gap:g} m, tolerance {tolerance:g} m)")
        try:
            holds.append(Hold(wall, float(p[1]), float(m)))
        except InputError as exc:
            raise InputError(f"hold {k}: {exc}") from None
    return HoldSet(holds)

"""What a climb returns: its stances, the motion in each, the transfers (JSON forms).

:class:`GaitPlan` is the result of :func:`~fws_planner.planning.gait.climb_through_holds`
(and :func:`~fws_planner.planning.gait.plan_climb`); :class:`Footholds` names the holds of
an ideal wall. Re-exported by :mod:`fws_planner.planning.gait`.

Example
-------
>>> Transfer(0, 1, (0.5, 0.4), (0.1, 0.2), (0.1, 0.2), "limb3", "limb1").to_dict()["placed"]
'limb3'
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from fws_planner.planning.holds import HoldSet
from fws_planner.planning.planner import PlannedPath
from fws_planner.planning.stance import Stance

if TYPE_CHECKING:
    from fws_planner.core.tree import ForceWorkspace

#: Default distance between candidate foothold heights (m).
DEFAULT_FOOTHOLD_SPACING = 0.1


@dataclass(frozen=True)
class Transfer:
    """A change of stance at a standstill.

    Attributes
    ----------
    from_index, to_index: stance indices.
    body: body position in ``world`` (m).
    q_from: the configuration in the chart of stance ``from_index`` (rad).
    q_to: the same physical configuration in the chart of stance ``to_index`` (rad).
    placed: the limb brought into contact; lifted: the limb taken off.
    d_star_from, d_star_to: margins (N) at the transfer in both stances.
    """

    from_index: int
    to_index: int
    body: tuple[float, float]
    q_from: tuple[float, ...]
    q_to: tuple[float, ...]
    placed: str
    lifted: str
    d_star_from: float = math.nan
    d_star_to: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        return {
            "from": int(self.from_index), "to": int(self.to_index),
            "body": [float(v) for v in self.body],
            "q_from": [float(v) for v in self.q_from],
            "q_to": [float(v) for v in self.q_to],
            "placed": self.placed, "lifted": self.lifted,
        }


@dataclass(frozen=True)
class Segment:
    """The motion inside one stance: ``path`` waypoints in that stance's chart."""

    stance: int
    path: PlannedPath

    def to_dict(self) -> dict[str, Any]:
        return {"stance": int(self.stance),
                "waypoints": [w.to_dict() for w in self.path.waypoints]}


@dataclass(frozen=True)
class GaitPlan:
    """A whole climb (or, with ``reached`` False, the best partial one).

    Attributes
    ----------
    stances: the successive stances.
    segments: one per stance, the waypoints in that stance's chart.
    transfers: between consecutive segments.
    climbed: rise of the body from the start to the end (m).
    stats: counts and timing (steps, FW builds, cache hits, stance graph, seconds, ...).
    fws: the FW of each stance (not serialised).
    regions: per transfer, the body positions (k, 2) of its transfer region in ``world``
        (raster points, not serialised).
    reached: the requested height was reached.
    reason: when not, how high the body can get and what stops it.
    holds: the holds the climb was searched over (``hold`` indices refer to them).

    Examples
    --------
    >>> from fws_planner import ClimberParams, plan_climb
    >>> g = plan_climb(ClimberParams.from_name("table3"), climb=0.2, depth=6)
    >>> sorted(g.to_dict()), len(g.segments) == len(g.stances) == len(g.transfers) + 1
    (['climbed', 'holds', 'reached', 'segments', 'stances', 'transfers'], True)
    """

    stances: tuple[Stance, ...]
    segments: tuple[Segment, ...]
    transfers: tuple[Transfer, ...]
    climbed: float
    stats: dict[str, Any] = field(default_factory=dict)
    fws: tuple[ForceWorkspace, ...] = field(default=(), compare=False, repr=False)
    regions: tuple[np.ndarray, ...] = field(default=(), compare=False, repr=False)
    reached: bool = True
    reason: str = ""
    holds: HoldSet | None = field(default=None, compare=False, repr=False)

    def __repr__(self) -> str:
        return (f"GaitPlan(stances={len(self.stances)}, transfers={len(self.transfers)}, "
                f"climbed={self.climbed:.4g} m{'' if self.reached else ', not reached'})")

    def to_dict(self) -> dict[str, Any]:
        out = {
            "stances": [s.to_dict() for s in self.stances],
            "segments": [s.to_dict() for s in self.segments],
            "transfers": [t.to_dict() for t in self.transfers],
            "climbed": float(self.climbed),
            "reached": bool(self.reached),
        }
        if not self.reached:
            out["reason"] = self.reason
        if self.holds is not None:
            out["holds"] = self.holds.to_list()
        return out


@dataclass(frozen=True)
class Footholds:
    """Holds of an ideal wall: ``y + m * spacing`` (m) on each wall from the start
    contacts, with the robot's coefficients (:func:`~.holds.generated_holds`)."""

    spacing: float = DEFAULT_FOOTHOLD_SPACING

"""Gaits of the three-limb climber: two-limb pull-ups across successive stances.

The robot of the paper has three identical limbs (links a and b, a knee actuator each,
the body at their common joint 2). A :class:`Stance` names the limb on the left wall, the
limb on the right wall, their contact heights in ``world`` and the pose P of the right
limb; the third limb is free. The stance's FW is the two-limb FW of the design note with
h = y_right - y_left, translated by y_left (section 6): one FW per (h, P), served by a
:class:`~fws_planner.planning.cache.FwCache`, covers every stance of a climb.

A climb (:func:`plan_climb`) repeats, from the start stance:

1. if a body position at the requested height is feasible and connected to the current
   configuration, plan to it and stop;
2. otherwise lift the lower contact's limb: the free limb is placed ahead, on the same
   wall, at one of the discretised heights ``base + m * foothold_spacing`` above the
   contact it replaces (the highest first);
3. the transfer region is the set of body positions (a raster in ``world``, where both
   FWs live) feasible and connected in the current FW and feasible in the next one;
   the transfer point is the raster point with the largest min(d*) of the two stances
   (d* at the cell centres to rank, then afresh at the best points). The first foothold,
   from the highest down, whose transfer point has min(d*)/W >= ``min_margin`` is taken
   (else the best one);
4. plan the motion to the transfer point in the current FW (:func:`~.planner.plan`),
   place the free limb, transfer, lift the unloaded limb, continue in the next stance.

Charts: every stance's waypoints are the angles (q1, q2) of *its* left limb in its own
frame (left contact at the origin). At a transfer the same body position is written in
both charts: if the left limb stays, q is unchanged; if a new limb is placed on the left
wall, its elbow branch is chosen for margin. The right limb's pose P is kept when it
stays and chosen for margin when a new limb is placed on the right wall.

Example
-------
>>> from fws_planner import ClimberParams
>>> from fws_planner.planning.stance import Stance
>>> s = Stance("limb3", "limb2", 0.8, 0.4, pose=1)
>>> s.h, s.to_dict()["left"]
(-0.4, {'limb': 'limb3', 'y': 0.8})
>>> s.model(ClimberParams.from_name("table3")).key() == Stance("limb1", "limb3", 1.2, 0.8).model(
...     ClimberParams.from_name("table3")).key()    # translation invariance: one FW
True

(``plan_climb(ClimberParams.from_name("table3"), climb=2.0)`` plans the climb of Figure 15.)
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from fws_planner.core import margin
from fws_planner.core.progress import progress_bar
from fws_planner.core.robot import FEASIBLE
from fws_planner.exceptions import InputError, ParameterError, PlanningError
from fws_planner.planning.cache import FwCache
from fws_planner.planning.cells import planner_cells
from fws_planner.planning.graph import components
from fws_planner.planning.planner import (
    DEFAULT_SPACING,
    PlannedPath,
    attach,
    plan,
)
from fws_planner.planning.stance import LIMBS, Stance

if TYPE_CHECKING:
    from fws_planner.core.climber import PlanarClimber
    from fws_planner.core.params import ClimberParams
    from fws_planner.core.tree import ForceWorkspace

#: Default distance between candidate foothold heights (m).
DEFAULT_FOOTHOLD_SPACING = 0.1
#: Default body-space raster for transfer regions (m).
DEFAULT_RESOLUTION = 0.02
#: Footholds are screened on every SCREEN-th raster point; those scoring at least
#: SCREEN_SLACK * min_margin there are evaluated on the full raster and their FW.
SCREEN, SCREEN_SLACK = 4, 1.0


# --------------------------------------------------------------------------- results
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
    """A whole climb.

    Attributes
    ----------
    stances: the successive stances.
    segments: one per stance, the waypoints in that stance's chart.
    transfers: between consecutive segments.
    climbed: rise of the body from the start to the end (m).
    stats: counts and timing (steps, FW builds, cache hits, seconds, ...).
    fws: the FW of each stance (not serialised).
    regions: per transfer, the body positions (k, 2) of its transfer region in ``world``
        (raster cell centres, not serialised).

    Examples
    --------
    >>> from fws_planner import ClimberParams, plan_climb
    >>> g = plan_climb(ClimberParams.from_name("table3"), climb=0.2, depth=6)
    >>> sorted(g.to_dict()), len(g.segments) == len(g.stances) == len(g.transfers) + 1
    (['climbed', 'segments', 'stances', 'transfers'], True)
    """

    stances: tuple[Stance, ...]
    segments: tuple[Segment, ...]
    transfers: tuple[Transfer, ...]
    climbed: float
    stats: dict[str, Any] = field(default_factory=dict)
    fws: tuple[ForceWorkspace, ...] = field(default=(), compare=False, repr=False)
    regions: tuple[np.ndarray, ...] = field(default=(), compare=False, repr=False)

    def __repr__(self) -> str:
        return (f"GaitPlan(stances={len(self.stances)}, transfers={len(self.transfers)}, "
                f"climbed={self.climbed:.4g} m)")

    def to_dict(self) -> dict[str, Any]:
        return {
            "stances": [s.to_dict() for s in self.stances],
            "segments": [s.to_dict() for s in self.segments],
            "transfers": [t.to_dict() for t in self.transfers],
            "climbed": float(self.climbed),
        }


# --------------------------------------------------------------------------- body rasters
@dataclass
class _Points:
    """Body positions (world) with, per point, the chart configuration and leaf."""

    body: np.ndarray      # (m, 2)
    q: np.ndarray         # (m, 2)
    leaf: np.ndarray      # (m,)
    up: np.ndarray        # (m,) left elbow up

    def subset(self, mask: np.ndarray) -> _Points:
        return _Points(self.body[mask], self.q[mask], self.leaf[mask], self.up[mask])


def left_elbow_up(model: PlanarClimber, q: np.ndarray) -> np.ndarray:
    """True where the left limb's knee is counter-clockwise of C_L -> body (elbow up), at
    configurations q (..., 2) (rad)."""
    q = np.asarray(q, dtype=float)
    J1 = np.stack([np.cos(q[..., 0]), np.sin(q[..., 0])], axis=-1)
    X = model.body_position(q)
    return X[..., 0] * J1[..., 1] - X[..., 1] * J1[..., 0] > 0


def _raster(params, y_lo: float, y_hi: float, res: float) -> np.ndarray:
    """World points strictly between the walls on a grid aligned to multiples of res."""
    nx_ = max(1, round(params.L / res))
    xs = (np.arange(nx_) + 0.5) * (params.L / nx_)
    j0, j1 = math.floor(y_lo / res), math.ceil(y_hi / res)
    ys = (np.arange(j0, j1) + 0.5) * res
    X, Y = np.meshgrid(xs, ys)
    return np.stack([X.ravel(), Y.ravel()], axis=-1)


def _in_fw(fw, pts_world: np.ndarray, y_off: float, elbows=("down", "up"),
           component: int | None = None) -> _Points:
    """Points of ``pts_world`` that are in a feasible leaf of ``fw`` (stance frame at
    height y_off), one row per (point, elbow) that qualifies."""
    model = fw.model
    cells = planner_cells(fw)
    comp = components(fw) if component is not None else None
    local = pts_world - np.array([0.0, y_off])
    bodies, qs, leaves, ups = [], [], [], []
    for elbow in elbows:
        q = model.ik_body(local, elbow=elbow)
        ok = np.all(np.isfinite(q), axis=-1)
        idx = np.nonzero(ok)[0]
        leaf = cells.leaf(fw, q[idx])
        good = cells.feasible[leaf]
        if comp is not None:
            good &= comp[leaf] == component
        bodies.append(pts_world[idx[good]])
        qs.append(q[idx[good]])
        leaves.append(leaf[good])
        ups.append(np.full(int(good.sum()), elbow == "up"))
    return _Points(np.concatenate(bodies), np.concatenate(qs), np.concatenate(leaves),
                   np.concatenate(ups))


# --------------------------------------------------------------------------- climbing
@dataclass
class _Option:
    stance: Stance
    fw: Any
    score: float
    body: np.ndarray     # transfer point in world
    q_from: np.ndarray   # in the current chart
    q_to: np.ndarray
    d_from: float
    d_to: float
    region: np.ndarray


def plan_climb(params: ClimberParams, climb: float, depth: int = 7,
               spacing: float = DEFAULT_SPACING,
               foothold_spacing: float = DEFAULT_FOOTHOLD_SPACING, cache: FwCache | None = None,
               start_body: npt.ArrayLike | None = None, weight: str = "distance",
               alpha: float = 5.0, pose: int = 1,
               resolution: float = DEFAULT_RESOLUTION, min_margin: float = 0.5,
               max_steps: int | None = None, progress: bool = False,
               limbs: tuple[str, str, str] = LIMBS) -> GaitPlan:
    """Plan a climb between the two walls: motions in each stance and the transfers.

    See the module docstring for the method (repeated two-limb pull-ups, one FW per
    relative contact height, shared through the cache).

    Parameters
    ----------
    params : ClimberParams
        The climber; its ``h`` is the right contact's height in the start stance (m; the
        left contact is the origin).
    climb : float
        Requested body rise (m, > 0).
    depth : int
        Tree depth of every stance's FW.
    spacing : float
        Waypoint spacing inside a stance (rad, joint space).
    foothold_spacing : float
        Distance between candidate foothold heights on a wall (m).
    cache : FwCache, optional
        FW cache to use (a private one if None).
    start_body : sequence of float, optional
        Start body position in ``world`` (m); default: the largest-margin cell.
    weight : str
        Edge weight of the motions inside a stance (see :func:`~.planner.plan`).
    alpha : float
        Exponent of the margin weight (-).
    pose : int
        P of the right limb in the start stance (1 elbow-down, 2 elbow-up).
    resolution : float
        Body-space raster of the transfer regions (m).
    min_margin : float
        min(d*)/W (-) a transfer must reach for a higher foothold to be preferred.
    max_steps : int, optional
        Give up after this many transfers (default from the climb and spacing).
    progress : bool
        Show a progress bar (stderr) over the climbed height.
    limbs : tuple of str
        The three limb names: the start stance's left and right limb, then the free one
        (default :data:`~fws_planner.planning.stance.LIMBS`).

    Returns
    -------
    GaitPlan
        Stances, one path segment per stance, the transfers and the height climbed (m).

    Raises
    ------
    ParameterError
        If a numeric argument is not a positive finite number.
    PlanningError
        If a stance has no feasible body position, no foothold gives a transfer region,
        or the climb stalls (``reason`` ``no_connection``).

    Examples
    --------
    >>> from fws_planner import ClimberParams, plan_climb
    >>> g = plan_climb(ClimberParams.from_name("table3"), climb=0.3, depth=6)
    >>> g
    GaitPlan(stances=..., transfers=..., climbed=... m)
    >>> g.climbed >= 0.3
    True
    """
    t0 = time.perf_counter()
    _check_climb_arguments(climb, foothold_spacing, resolution, spacing, min_margin)
    cache = cache if cache is not None else FwCache(capacity=32)
    before = cache.stats
    s_ = float(foothold_spacing)
    reach = params.a + params.b
    max_steps = max_steps or math.ceil(climb / s_) * 2 + 8

    def fw_of(stance: Stance) -> ForceWorkspace:
        return cache.get_or_build(stance.model(params), depth)[0]

    stance = Stance(limbs[0], limbs[1], 0.0, round(params.h, 9), pose)
    ml = mr = 0  # foothold indices on the left / right wall
    fw = fw_of(stance)
    q = _start_configuration(fw, start_body)
    comp = int(components(fw)[fw.locate(q)]) if fw.label_at(q[None])[0] == FEASIBLE else \
        int(components(fw)[attach(fw, planner_cells(fw), q, components(fw))[0]])
    y_start = float(fw.model.body_position(q)[1]) + stance.y_left
    target = y_start + float(climb)

    stances, segments, transfers, fws, regions = [stance], [], [], [fw], []
    bar = _bar(climb, progress)
    for _step in range(max_steps + 1):
        pts = _in_fw(fw, _raster(params, stance.y_left - reach, stance.y_left + reach,
                                 resolution), stance.y_left, component=comp)
        if pts.body.shape[0] == 0:
            raise PlanningError(f"stance {len(stances) - 1} has no feasible body position "
                                f"connected to the current one at depth {depth}",
                                "no_connection")
        # prefer motions that keep the left knee on its side (no flip through a straight limb)
        same = pts.up == bool(left_elbow_up(fw.model, q))
        high = pts.body[:, 1] >= target
        if (high & same).any():
            high &= same
        if high.any():
            goal = _final_goal(fw, pts, high, target, s_)
            path = plan(fw, q, goal, weight=weight, alpha=alpha, spacing=spacing,
                        y_offset=stance.y_left)
            segments.append(Segment(len(stances) - 1, path))
            break
        if len(transfers) >= max_steps:
            raise PlanningError(f"the climb stalls after {len(transfers)} steps at body height "
                                f"{float(pts.body[:, 1].max()):.3f} m (target {target:.3f} m)",
                                "no_connection")
        lift_left = stance.y_left <= stance.y_right
        free = next(limb for limb in limbs if limb not in (stance.left, stance.right))
        option = _next_option(params, stance, free, lift_left, ml, mr, s_, pts, same, fw, fw_of,
                              min_margin)
        if option is None:
            side = "left" if lift_left else "right"
            raise PlanningError(
                f"no foothold on the {side} wall gives a transfer region from stance "
                f"{len(stances) - 1} (contacts at {stance.y_left:g} m / {stance.y_right:g} m) "
                f"at depth {depth}", "no_connection")
        q_from = option.q_from
        path = plan(fw, q, q_from, weight=weight, alpha=alpha, spacing=spacing,
                    y_offset=stance.y_left)
        segments.append(Segment(len(stances) - 1, path))
        new = option.stance
        if lift_left:
            ml = round(new.y_left / s_)
            placed, lifted = new.left, stance.left
        else:
            mr = round((new.y_right - round(params.h, 9)) / s_)
            placed, lifted = new.right, stance.right
        body = option.body
        q_last = np.array(path.waypoints[-1].q)
        transfers.append(Transfer(
            len(stances) - 1, len(stances), (float(body[0]), float(body[1])),
            tuple(float(v) for v in q_last), tuple(float(v) for v in option.q_to),
            placed, lifted, option.d_from, option.d_to))
        regions.append(option.region)
        stance, fw, q = new, option.fw, np.array(option.q_to, dtype=float)
        comp = int(components(fw)[planner_cells(fw).leaf(fw, q[None])[0]])
        stances.append(stance)
        fws.append(fw)
        if bar is not None:
            bar.update(max(0.0, min(climb, float(body[1]) - y_start) - bar.n))
    else:  # pragma: no cover - the loop always breaks or raises
        raise PlanningError("the climb did not finish", "no_connection")
    if bar is not None:
        bar.close()
    end = segments[-1].path.waypoints[-1].body[1]
    after = cache.stats
    stats = {
        "steps": len(transfers),
        "target_height": target,
        "start_body": list(segments[0].path.waypoints[0].body),
        "length_body": float(sum(s.path.length_body for s in segments)),
        "min_d_star": float(min(s.path.min_d_star for s in segments)),
        "min_transfer_d_star": float(min((min(t.d_star_from, t.d_star_to) for t in transfers),
                                         default=math.nan)),
        "fw_builds": after.builds - before.builds,
        "fw_cache_hits": (after.hits + after.disk_hits) - (before.hits + before.disk_hits),
        "distinct_fws": len({id(f) for f in fws}),
        "depth": depth,
        "foothold_spacing": s_,
        "seconds": time.perf_counter() - t0,
    }
    return GaitPlan(tuple(stances), tuple(segments), tuple(transfers), float(end - y_start),
                    stats, tuple(fws), tuple(regions))


def _check_climb_arguments(climb: float, foothold_spacing: float, resolution: float,
                           spacing: float, min_margin: float) -> None:
    for key, val in (("climb", climb), ("foothold_spacing", foothold_spacing),
                     ("resolution", resolution), ("spacing", spacing)):
        if not isinstance(val, (int, float)) or not math.isfinite(val) or val <= 0:
            raise ParameterError(key, val, "must be a positive number")
    if not isinstance(min_margin, (int, float)) or not math.isfinite(min_margin):
        raise ParameterError("min_margin", min_margin, "must be a finite number")


def _next_option(params, stance: Stance, free: str, lift_left: bool, ml: int, mr: int,
                 s_: float, pts: _Points, same: np.ndarray, fw, fw_of,
                 min_margin: float) -> _Option | None:
    """The next stance: first among body positions that keep the left knee on its side
    (``same``), then among all of them if that gives none reaching ``min_margin``."""
    W = params.W
    option = None
    if same.any() and not same.all():
        option = _best_foothold(params, stance, free, lift_left, ml, mr, s_, pts.subset(same),
                                fw, fw_of, W, min_margin)
    if option is None or option.score < min_margin:
        other = _best_foothold(params, stance, free, lift_left, ml, mr, s_, pts, fw, fw_of,
                               W, min_margin)
        if other is not None and (option is None or other.score > option.score):
            option = other
    return option


def _start_configuration(fw, start_body) -> np.ndarray:
    from fws_planner.planning.planner import resolve_body

    if start_body is None:
        feas = np.nonzero(fw.label == FEASIBLE)[0]
        body = fw.model.body_position(fw.centres[feas])
        between = (body[:, 0] > 0) & (body[:, 0] < fw.model.params.L)
        feas = feas[between] if between.any() else feas
        if feas.size == 0:
            raise PlanningError("the start stance has no feasible configuration at this "
                                "resolution", "start_infeasible")
        return fw.centres[feas[np.nanargmax(fw.d_star[feas])]]
    errors = []
    for elbow in ("down", "up"):
        try:
            q = resolve_body(fw, start_body, elbow=elbow)
        except InputError as exc:
            errors.append(str(exc))
            continue
        if attach(fw, planner_cells(fw), q, components(fw)) is not None:
            return q
    if errors:
        raise InputError(f"start body position: {errors[0]}")
    from fws_planner.planning.planner import blocking_constraints

    q = resolve_body(fw, start_body)
    raise PlanningError(f"start is infeasible: {blocking_constraints(fw.model, q)} binds there",
                        "start_infeasible")


def _final_goal(fw, pts: _Points, high: np.ndarray, target: float, band: float) -> np.ndarray:
    """Largest-margin point at or just above the target height."""
    near = high & (pts.body[:, 1] <= target + band)
    pick = np.nonzero(near if near.any() else high)[0]
    d = margin.evaluate(fw.model, pts.q[pick]).d_star
    return pts.q[pick[int(np.nanargmax(d))]]


def _best_foothold(params, stance: Stance, free: str, lift_left: bool, ml: int, mr: int,
                   s_: float, pts: _Points, fw, fw_of, W: float,
                   min_margin: float) -> _Option | None:
    """Choose the next stance. Candidates (footholds from the highest down, and the pose of
    a new right limb) are first ranked by the pointwise transfer score, max over body
    positions of min(d*) of the two stances, which needs no FW; only then is the FW of a
    candidate fetched (or built) and its transfer region taken from the feasible cells."""
    reach = params.a + params.b
    base = 0.0 if lift_left else round(params.h, 9)
    wall_x = 0.0 if lift_left else params.L
    lifted_y = stance.y_left if lift_left else stance.y_right
    keep_y = stance.y_right if lift_left else stance.y_left
    # a new contact must lie within reach of some currently reachable body position
    dx = np.abs(pts.body[:, 0] - wall_x)
    rise = np.sqrt(np.maximum(0.0, reach**2 - dx**2))
    top = float(np.max(pts.body[:, 1] + rise))
    h_max = math.sqrt(max(0.0, (2 * reach) ** 2 - params.L**2))
    top = min(top, keep_y + h_max)
    m_cur = ml if lift_left else mr
    m_top = math.floor((top - base) / s_ + 1e-9)
    # screen on every SCREEN-th point (a coarser raster): a ranking, refined below
    screen = pts.subset(np.arange(pts.body.shape[0]) % SCREEN == 0)
    d_cur = None
    # the gait repeats itself (translation invariance): remember screening scores per FW,
    # keyed by the screened points and the candidate relative to the current left contact
    rel = np.round(screen.body - np.array([0.0, stance.y_left]), 9)
    memo = _score_memo(fw)
    tag = (hashlib.sha1(rel.tobytes() + screen.up.tobytes()).hexdigest(),
           params.with_overrides({"h": 0.0}).key(), lift_left)
    best: _Option | None = None
    screened = []
    for m in range(m_top, m_cur, -1):  # highest foothold first
        y_new = round(base + m * s_, 9)
        if y_new <= lifted_y:
            break
        if lift_left:
            cands = [Stance(free, stance.right, y_new, stance.y_right, stance.pose)]
        else:
            cands = [Stance(stance.left, free, stance.y_left, y_new, p) for p in (1, 2)]
        for cand in cands:
            key = (tag, round(cand.y_left - stance.y_left, 9),
                   round(cand.y_right - stance.y_left, 9), cand.pose)
            score = memo.get(key)
            if score is None:
                if d_cur is None:
                    d_cur = margin.evaluate(fw.model, screen.q).d_star
                score = _pointwise_score(params, cand, lift_left, screen, d_cur) / W
                memo[key] = score
            if not score > 0:
                continue
            screened.append((cand, score))
            if score < SCREEN_SLACK * min_margin:
                continue
            opt = _transfer_option(cand, fw_of(cand), lift_left, pts, fw, W)
            if opt is not None and (best is None or opt.score > best.score):
                best = opt
        if best is not None and best.score >= min_margin:
            return best
    # nothing reaches min_margin: the best few by pointwise score
    for cand, _score in sorted(screened, key=lambda cs: -cs[1])[:3]:
        opt = _transfer_option(cand, fw_of(cand), lift_left, pts, fw, W)
        if opt is not None and (best is None or opt.score > best.score):
            best = opt
    return best


def _score_memo(fw) -> dict:
    """Screening scores of candidate footholds computed on ``fw`` (kept with the FW)."""
    return fw.derived("gait_scores", lambda _fw: {})


def _next_chart(model, cand: Stance, lift_left: bool, pts: _Points):
    """Configurations of the body positions ``pts`` in the chart of ``cand``: one array per
    possible branch (the new left limb's elbow; the same q when the left limb stays)."""
    if not lift_left:
        return [pts.q]
    local = pts.body - np.array([0.0, cand.y_left])
    return [model.ik_body(local, elbow=e) for e in ("down", "up")]


def _pointwise_score(params, cand: Stance, lift_left: bool, pts: _Points,
                     d_cur: np.ndarray) -> float:
    """max over pts of min(d* now, d* in cand) (N), d* evaluated pointwise; -inf if none."""
    model = cand.model(params)
    # the new limb must reach its contact: |X - C_new| in [|a - b|, a + b]
    contact = (0.0, cand.y_left) if lift_left else (params.L, cand.y_right)
    dist = np.hypot(pts.body[:, 0] - contact[0], pts.body[:, 1] - contact[1])
    near = (dist <= params.a + params.b) & (dist >= abs(params.a - params.b))
    if not near.any():
        return -np.inf
    pts = pts.subset(near)
    charts = _next_chart(model, cand, lift_left, pts)
    qn = np.concatenate(charts)  # every branch in one batch
    d_now = np.tile(d_cur[near], len(charts))
    ok = np.all(np.isfinite(qn), axis=-1)
    ok[ok] = model.reach(qn[ok]) > 0
    if not ok.any():
        return -np.inf
    q_ok = qn[ok]
    d_new = margin.evaluate(model, q_ok).d_star
    good = model.joint_ok(q_ok) & (d_new > 0)
    if not good.any():
        return -np.inf
    return float(np.max(np.minimum(d_now[ok], d_new)[good]))


def _transfer_option(cand: Stance, fw_new, lift_left: bool, pts: _Points, fw, W: float,
                     top_k: int = 24) -> _Option | None:
    """The transfer region (points of pts in feasible cells of fw_new) and its best point."""
    if not (fw_new.label == FEASIBLE).any():
        return None
    cells = planner_cells(fw_new)
    model = fw_new.model
    best_q = np.full(pts.q.shape, np.nan)
    best_d = np.full(pts.q.shape[0], -np.inf)
    for qn in _next_chart(model, cand, lift_left, pts):
        ok = np.all(np.isfinite(qn), axis=-1)
        d = np.full(ok.shape, -np.inf)
        leaf = cells.leaf(fw_new, qn[ok])
        d[ok] = np.where(cells.feasible[leaf], fw_new.d_star[leaf], -np.inf)
        better = d > best_d
        best_q[better] = qn[better]
        best_d[better] = d[better]
    both = np.isfinite(best_d) & (best_d > 0)
    if not both.any():
        return None
    score = np.where(both, np.minimum(fw.d_star[pts.leaf], best_d), -np.inf)
    top = np.argsort(-score)[:top_k]
    top = top[both[top]]
    d_from = margin.evaluate(fw.model, pts.q[top]).d_star
    d_to = margin.evaluate(model, best_q[top]).d_star
    ok = margin.feasible(fw.model, pts.q[top]) & margin.feasible(model, best_q[top])
    exact = np.where(ok, np.minimum(d_from, d_to), -np.inf)
    if not np.isfinite(exact).any():
        return None
    k = int(np.argmax(exact))
    i = int(top[k])
    return _Option(cand, fw_new, float(exact[k]) / W, pts.body[i], pts.q[i], best_q[i],
                   float(d_from[k]), float(d_to[k]), pts.body[both])


def _bar(total: float, enabled: bool):
    return progress_bar(float(total), enabled=enabled, desc="climb", unit="m", delay=1.0,
                bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} m [{elapsed}]")

"""Joint-space plans written in stance charts, timed, and split for a controller (pure).

A plan that leaves the node is a :class:`ChartPath`: a list of points, each in the chart
of its stance (design note, section 7), with its time from the start. A stance transfer
is two consecutive points in different charts: the same physical configuration written
in both, the second one ``transfer_duration`` later (the time to place a limb).

Time law (:class:`TimeLaw`). A controller given ``positions`` and ``velocities`` moves each
joint along the cubic Hermite curve through consecutive points (ros2_controllers'
joint_trajectory_controller does); the law times a segment so that this motion keeps every
commanded coordinate (the pair's three joint angles, or q1, q2 where they are unknown)
within ``joint_speed`` (rad/s) at every instant, not only between points, and the body
within ``body_speed`` (m/s): given the stance's kinematics (:attr:`Segment.body_of`), the
body those joint motions carry, else the body interpolated the same way through its
positions at the points. The velocity at a point
(:func:`hermite_velocities`) is the second-order finite difference of the points, one
vector for all joints (the joints of the closed chain move together), zero at the first
and the last point of every segment. Each step lasts at least ``min_step`` (s), so times
are strictly increasing, as a trajectory controller demands.

For the controller the plan becomes one :class:`TrajectorySegment` per stance: the three
joints of the pair, their angles (rad, continuous along the segment), velocities (rad/s)
and torques (N m), times from the segment's start.

Example
-------
>>> from fws_planner.planning.waypoint import Waypoint
>>> law = TimeLaw(body_speed=0.1, joint_speed=1.0, transfer_duration=0.5, min_step=0.01)
>>> p = assemble([Segment("stance/limb1-limb2", [
...     Waypoint((0.0, 1.0), (0.1, -0.1)), Waypoint((0.0, 1.2), (0.12, -0.1))])], law)
>>> [round(pt.t, 3) for pt in p.points]  # 0.2 rad from rest to rest: 1.5 x 0.2 s
[0.0, 0.3]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from fws_planner.core.angles import wrapped_difference
from fws_planner.planning.waypoint import Waypoint

#: Rounds of the local re-timing of :meth:`TimeLaw.durations` (a last uniform stretch
#: makes the bound hold whatever they reach).
RETIME_ROUNDS = 60
#: The rounds stop once every step's peak is within this fraction of its limit (or the
#: step is at its chord time and below it); the uniform stretch then costs at most that.
RETIME_TOLERANCE = 1e-3
#: Instants per step at which the body the joints carry is checked against ``body_speed``
#: (:func:`carried_body_ratios`).
BODY_SUBSTEPS = 32

#: Body positions (M, 2) (m) that joint angles (M, 3) (rad) carry.
BodyOf = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class TimeLaw:
    """How fast a plan is executed.

    Attributes
    ----------
    body_speed: largest body speed (m/s).
    joint_speed: largest speed of a commanded joint (rad/s): each of the pair's three
        joint angles (q1, q2 for points whose joint angles are unknown).
    transfer_duration: time between the two points of a transfer (s).
    min_step: shortest time between two points (s).
    """

    body_speed: float = 0.05
    joint_speed: float = 0.5
    transfer_duration: float = 1.0
    min_step: float = 0.01

    def step(self, q0: Sequence[float], q1: Sequence[float], b0: Sequence[float],
             b1: Sequence[float]) -> float:
        """Shortest duration (s) of the move from (q0, b0) to (q1, b1): every coordinate of
        q (rad, wrapped differences) at most ``joint_speed``, the body (m) at most
        ``body_speed`` on average over the move, and at least ``min_step``. A lower bound of
        :meth:`durations` (a move's speed averages at most its peak)."""
        dq = np.abs(wrapped_difference(np.asarray(q1, float), np.asarray(q0, float)))
        db = math.hypot(b1[0] - b0[0], b1[1] - b0[1])
        t = max(float(np.max(dq)) / self.joint_speed, db / self.body_speed)
        return t if math.isfinite(t) and t > self.min_step else self.min_step

    def durations(self, coords: np.ndarray, bodies: np.ndarray | None = None,
                  body_of: BodyOf | None = None) -> np.ndarray:
        """Durations (s) of the N - 1 moves of one segment from rest to rest.

        Parameters
        ----------
        coords : (N, k) array
            The commanded coordinates at the points (rad; angles, unwrapped here).
        bodies : (N, 2) array, optional
            Body positions (m); not bounded if None or not all finite.
        body_of : callable, optional
            The body positions (M, 2) (m) the joint angles (M, 3) = ``coords`` carry
            (:func:`body_from_joint_angles`). Given, the body is bounded where the joints
            carry it (:func:`carried_body_ratios`, at :data:`BODY_SUBSTEPS` instants per
            step); else along its own cubic Hermite curve through ``bodies``.

        Returns
        -------
        (N - 1,) array
            Durations, each at least ``min_step``, such that the cubic Hermite motion
            through the points with :func:`hermite_velocities` keeps every coordinate
            within ``joint_speed`` at every instant and the body within ``body_speed``
            (:func:`peak_ratios` <= 1).

        Each move starts at its chord time (:meth:`step`, a lower bound) and is re-timed by
        its own peak-to-limit ratio, never below that bound, until every ratio is within
        :data:`RETIME_TOLERANCE` of 1 (at most :data:`RETIME_ROUNDS` rounds; about five on
        the node's plans); the velocities at the points depend on both neighbours, so a
        last uniform stretch (which scales every velocity by the same factor and keeps the
        curve in space) makes the bound exact whatever the rounds reached.
        """
        x = unwrap(np.asarray(coords, dtype=float))
        n = len(x)
        if n < 2:
            return np.zeros(0)
        body = None if bodies is None else np.asarray(bodies, dtype=float).reshape(n, 2)
        if body is not None and not np.all(np.isfinite(body)):
            body = None
        floor = np.max(np.abs(np.diff(x, axis=0)), axis=1) / self.joint_speed
        if body is not None:
            floor = np.maximum(floor, np.hypot(*np.diff(body, axis=0).T) / self.body_speed)
        floor = np.where(np.isfinite(floor), np.maximum(floor, self.min_step), self.min_step)

        def ratios(h: np.ndarray) -> np.ndarray:
            if body_of is None:
                return peak_ratios(h, x, body, self.joint_speed, self.body_speed)
            r = peak_ratios(h, x, None, self.joint_speed, self.body_speed)
            return np.maximum(r, carried_body_ratios(h, x, body_of, self.body_speed))

        h = floor.copy()
        for _ in range(RETIME_ROUNDS):
            r = ratios(h)
            if np.all((np.abs(r - 1.0) <= RETIME_TOLERANCE) | ((h <= floor) & (r <= 1.0))):
                break
            h = np.maximum(floor, h * r)
        worst = float(np.max(ratios(h)))
        if worst > 1.0:  # every speed scales by 1 / stretch; the curve in space stays
            h = h * (worst * (1.0 + 1e-12))
        return h


def unwrap(angles: np.ndarray) -> np.ndarray:
    """Angles (N, k) (rad) made continuous along the first axis: the first row as given,
    each next one the previous plus the wrapped difference."""
    a = np.asarray(angles, dtype=float)
    if len(a) < 2:
        return a.copy()
    steps = wrapped_difference(a[1:], a[:-1])
    return np.concatenate([a[:1], a[:1] + np.cumsum(steps, axis=0)])


def hermite_velocities(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Velocities (N, k) at the points of a motion from rest to rest through ``values``
    (N, k) at ``times`` (N,) (s, strictly increasing): zero at the first and the last
    point; inside, the second-order finite difference (the derivative at the point of the
    parabola through it and its two neighbours, ``numpy.gradient``'s), one vector for all
    columns, so that it keeps the direction the path moves in (the joints of a closed
    chain move together: a velocity off that direction would open the loop). Scaled down
    (direction kept) where its largest component exceeds three times the largest of either
    neighbouring secant, so a slow step next to a fast one does not overshoot."""
    t = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float).reshape(len(t), -1)
    v = np.zeros_like(y)
    if len(t) < 3:
        return v
    h = np.diff(t)[:, None]
    d = np.diff(y, axis=0) / h
    hl, hr = h[:-1], h[1:]
    m = (hr * d[:-1] + hl * d[1:]) / (hl + hr)
    size = np.max(np.abs(m), axis=1, keepdims=True)
    cap = 3.0 * np.minimum(np.max(np.abs(d[:-1]), axis=1, keepdims=True),
                           np.max(np.abs(d[1:]), axis=1, keepdims=True))
    with np.errstate(divide="ignore", invalid="ignore"):
        v[1:-1] = np.where(size > cap, m * (cap / size), m)
    return v


def peak_speeds(times: np.ndarray, values: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """Largest speed (N - 1, k) of each column on each step of the cubic Hermite curve
    through ``values`` (N, k) with ``velocities`` (N, k) at ``times`` (N,), exactly: on a
    step of duration h with secant slope s and end velocities m0, m1 the speed is the
    quadratic m0 (1 - 4u + 3u^2) + m1 (3u^2 - 2u) + 6 s (u - u^2) of u = (t - t0) / h,
    largest at u = 0, u = 1 or its vertex."""
    t = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float).reshape(len(t), -1)
    v = np.asarray(velocities, dtype=float).reshape(y.shape)
    s = np.diff(y, axis=0) / np.diff(t)[:, None]
    m0, m1 = v[:-1], v[1:]
    b = 6.0 * s - 4.0 * m0 - 2.0 * m1
    c = 3.0 * (m0 + m1) - 6.0 * s
    peak = np.maximum(np.abs(m0), np.abs(m1))
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(c != 0.0, -b / (2.0 * c), -1.0)
    inside = (u > 0.0) & (u < 1.0)
    vertex = np.abs(m0 + b * u + c * u * u)
    return np.where(inside, np.maximum(peak, vertex), peak)


def hermite_at(times: np.ndarray, values: np.ndarray, velocities: np.ndarray,
               t: float) -> np.ndarray:
    """The cubic Hermite curve through ``values`` (N, k) with ``velocities`` (N, k) at
    ``times`` (N,) (s) at time ``t`` (s): (k,) values, the first before ``times[0]``, the
    last after ``times[-1]``."""
    tt = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float).reshape(len(tt), -1)
    v = np.asarray(velocities, dtype=float).reshape(y.shape)
    if len(tt) == 1 or t <= tt[0]:
        return y[0].copy()
    if t >= tt[-1]:
        return y[-1].copy()
    i = int(np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 2))
    h = tt[i + 1] - tt[i]
    u = (t - tt[i]) / h
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
    return h00 * y[i] + h10 * h * v[i] + h01 * y[i + 1] + h11 * h * v[i + 1]


def hermite_points(times: np.ndarray, values: np.ndarray, velocities: np.ndarray,
                   u: np.ndarray, derivative: bool = False) -> np.ndarray:
    """The cubic Hermite curve through ``values`` (N, k) with ``velocities`` (N, k) at
    ``times`` (N,) (s) at the fractions ``u`` (M,) of every step: (N - 1, M, k); its time
    derivative if ``derivative``."""
    tt = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float).reshape(len(tt), -1)
    v = np.asarray(velocities, dtype=float).reshape(y.shape)
    u = np.asarray(u, dtype=float)[None, :, None]
    h = np.diff(tt)[:, None, None]
    if derivative:
        h00, h10 = (6 * u**2 - 6 * u) / h, 3 * u**2 - 4 * u + 1
        h01, h11 = (6 * u - 6 * u**2) / h, 3 * u**2 - 2 * u
        h = np.ones_like(h)
    else:
        h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
        h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
    y0, y1, v0, v1 = y[:-1, None], y[1:, None], v[:-1, None], v[1:, None]
    return h00 * y0 + h10 * h * v0 + h01 * y1 + h11 * h * v1


def carried_body_ratios(h: np.ndarray, coords: np.ndarray, body_of: BodyOf,
                        body_speed: float, substeps: int = BODY_SUBSTEPS) -> np.ndarray:
    """Largest body speed over ``body_speed`` (N - 1,) on each step of durations ``h`` (s)
    where the joints carry it: the joint angles ``coords`` (N, 3, rad, continuous) move
    along their cubic Hermite curve (:func:`hermite_velocities`), ``body_of`` turns them
    into body positions at ``substeps`` + 1 instants of every step, both ends included;
    the speed is the larger of the chords between them and the body's velocity at them
    (``body_of``'s derivative along the joints' velocity, by central differences)."""
    t = np.concatenate([[0.0], np.cumsum(h)])
    x = np.asarray(coords, dtype=float)
    v = hermite_velocities(t, x)
    u = np.linspace(0.0, 1.0, substeps + 1)
    k = x.shape[1]
    pts = hermite_points(t, x, v, u).reshape(-1, k)
    rate = hermite_points(t, x, v, u, derivative=True).reshape(-1, k)
    eps = 1e-6  # s
    ahead = np.asarray(body_of(pts + eps * rate), dtype=float)
    behind = np.asarray(body_of(pts - eps * rate), dtype=float)
    at = np.hypot(*((ahead - behind) / (2 * eps)).T).reshape(len(h), substeps + 1)
    b = np.asarray(body_of(pts), dtype=float).reshape(len(h), substeps + 1, 2)
    chords = np.hypot(*np.moveaxis(np.diff(b, axis=1), -1, 0))
    chords = chords * substeps / np.asarray(h, dtype=float)[:, None]
    return np.maximum(np.max(chords, axis=1), np.max(at, axis=1)) / body_speed


def body_from_joint_angles(a: float, b: float, L: float, h: float) -> BodyOf:
    """The body positions (M, 2) (m, in the stance frame: left contact at the origin,
    right contact at (L, h)) that joint angles (M, 3) (rad) of the pair carry, links a
    (wall side) and b (body side) (m): the loop vector v = a u(-th1) + b u(0) + b u(th2) +
    a u(th2 + th3) turned onto C_R - C_L gives q2, q1 = q2 - th1 (as
    :func:`fws_planner.planning.stance.q_from_joint_angles`, without its loop check, so
    angles between two closed configurations still carry a body).

    >>> f = body_from_joint_angles(0.152, 0.152, 0.304, 0.0)  # q = (pi/3, -pi/3), P = 1
    >>> [round(float(v), 6) for v in f(np.array([[-2 * np.pi / 3, 0.0, 2 * np.pi / 3]]))[0]]
    [0.152, 0.0]
    """

    def body_of(th: np.ndarray) -> np.ndarray:
        th = np.asarray(th, dtype=float).reshape(-1, 3)
        t1, t2, t3 = th[:, 0], th[:, 1], th[:, 2]
        vx = a * np.cos(-t1) + b + b * np.cos(t2) + a * np.cos(t2 + t3)
        vy = a * np.sin(-t1) + b * np.sin(t2) + a * np.sin(t2 + t3)
        q2 = math.atan2(h, L) - np.arctan2(vy, vx)
        q1 = q2 - t1
        return np.stack([a * np.cos(q1) + b * np.cos(q2), a * np.sin(q1) + b * np.sin(q2)],
                        axis=-1)
    return body_of


def peak_ratios(h: np.ndarray, coords: np.ndarray, bodies: np.ndarray | None,
                joint_speed: float, body_speed: float) -> np.ndarray:
    """Largest speed over its limit (N - 1,) on each step of durations ``h`` (s): every
    coordinate of ``coords`` (N, k, rad, continuous) against ``joint_speed`` and, if given,
    the body (``bodies`` (N, 2), m) against ``body_speed``, both moving along the cubic
    Hermite curve with :func:`hermite_velocities`. The body's speed is bounded by the norm
    of its two components' peaks (at least its largest speed; equal to it on a straight
    step)."""
    t = np.concatenate([[0.0], np.cumsum(h)])
    x = np.asarray(coords, dtype=float)
    r = np.max(peak_speeds(t, x, hermite_velocities(t, x)), axis=1) / joint_speed
    if bodies is not None:
        pb = peak_speeds(t, bodies, hermite_velocities(t, bodies))
        r = np.maximum(r, np.hypot(pb[:, 0], pb[:, 1]) / body_speed)
    return r


def coordinates(points: Sequence[Waypoint]) -> np.ndarray:
    """The commanded coordinates (N, k) of the points of one chart (rad): their joint angles
    if all are known, else q; continuous along the points (:func:`unwrap`)."""
    th = np.array([p.joint_angles for p in points], dtype=float)
    if len(th) and th.ndim == 2 and np.all(np.isfinite(th)):
        return unwrap(th)
    return unwrap(np.array([p.q for p in points], dtype=float).reshape(len(points), -1))


@dataclass(frozen=True)
class Segment:
    """Waypoints that all lie in one chart (their own ``chart`` and ``t`` are not set yet)."""

    chart: str
    samples: list[Waypoint]
    joint_names: tuple[str, str, str] = ("", "", "")
    #: the body positions the samples' joint angles carry (see :meth:`TimeLaw.durations`)
    body_of: BodyOf | None = field(default=None, compare=False)


@dataclass(frozen=True)
class ChartPath:
    """A timed plan over one or more stances."""

    points: tuple[Waypoint, ...]
    joint_names: dict[str, tuple[str, str, str]] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.points)

    @property
    def charts(self) -> list[str]:
        """Charts in the order the plan visits them."""
        out: list[str] = []
        for p in self.points:
            if not out or out[-1] != p.chart:
                out.append(p.chart)
        return out

    def transfers(self) -> list[int]:
        """Indices i where points i and i + 1 are the two sides of a transfer."""
        return [i for i in range(len(self.points) - 1)
                if self.points[i].chart != self.points[i + 1].chart]

    def segments(self) -> list[tuple[int, int]]:
        """(first, last) point index of each run of one chart."""
        cuts = [-1, *self.transfers(), len(self.points) - 1]
        return [(cuts[k] + 1, cuts[k + 1]) for k in range(len(cuts) - 1)]

    @property
    def duration(self) -> float:
        return self.points[-1].t if self.points else 0.0

    @property
    def length_body(self) -> float:
        """Body travel (m)."""
        b = np.array([p.body for p in self.points], dtype=float).reshape(-1, 2)
        return float(np.sum(np.hypot(*np.diff(b, axis=0).T))) if len(b) > 1 else 0.0

    @property
    def min_d_star(self) -> float:
        d = [p.d_star for p in self.points if math.isfinite(p.d_star)]
        return min(d) if d else math.nan


def assemble(segments: Sequence[Segment], law: TimeLaw) -> ChartPath:
    """Time the samples of consecutive segments into one :class:`ChartPath`.

    Each segment is timed by ``law.durations`` (rest to rest, the commanded coordinates of
    :func:`coordinates` and the body within their speeds). The last sample of a segment and
    the first of the next are the two sides of a transfer; the second is
    ``law.transfer_duration`` later.
    """
    points: list[Waypoint] = []
    names: dict[str, tuple[str, str, str]] = {}
    t = 0.0
    for k, seg in enumerate(segments):
        names[seg.chart] = seg.joint_names
        if not seg.samples:
            continue
        if k > 0 and points:
            t += law.transfer_duration
        bodies = np.array([s.body for s in seg.samples], dtype=float).reshape(-1, 2)
        th = np.array([p.joint_angles for p in seg.samples], dtype=float)
        carried = seg.body_of if np.all(np.isfinite(th)) else None
        steps = law.durations(coordinates(seg.samples), bodies, carried)
        times = t + np.concatenate([[0.0], np.cumsum(steps)])
        for s, ts in zip(seg.samples, times):
            points.append(replace(s, q=tuple(float(v) for v in s.q),
                                  body=tuple(float(v) for v in s.body), chart=seg.chart,
                                  t=float(ts)))
        t = float(times[-1])
    return ChartPath(tuple(points), names)


def retimed(path: ChartPath, law: TimeLaw,
            body_of: Sequence[BodyOf | None] | None = None) -> ChartPath:
    """``path`` timed again by ``law`` (:func:`assemble`), its k-th run of one chart with the
    body map ``body_of[k]`` (None: the body along its own curve). Charts can repeat in a
    climb (the same limbs at other heights), hence one map per run, not per chart."""
    runs = path.segments() if path.points else []
    maps = list(body_of) if body_of is not None else [None] * len(runs)
    if len(maps) != len(runs):
        raise ValueError(f"{len(maps)} body maps for {len(runs)} segments")
    segs = [Segment(path.points[a].chart, list(path.points[a:b + 1]),
                    path.joint_names.get(path.points[a].chart, ("", "", "")), body_of=f)
            for (a, b), f in zip(runs, maps)]
    return assemble(segs, law)


@dataclass(frozen=True)
class TrajectorySegment:
    """What a joint trajectory controller receives for one stance.

    Attributes
    ----------
    chart: the stance chart.
    joint_names: the pair's joints 1..3.
    start: time (s) of the segment's start from the plan's start.
    times: (N,) time of each point from the segment's start (s), strictly increasing.
    positions: (N, 3) joint angles (rad), continuous along the segment.
    efforts: (N, 3) joint torques (N m) (NaN where unknown).
    velocities: (N, 3) joint velocities (rad/s), zero at the first and the last point;
        None if not given (a controller then interpolates the positions linearly).
    """

    chart: str
    joint_names: tuple[str, ...]
    start: float
    times: np.ndarray
    positions: np.ndarray
    efforts: np.ndarray
    velocities: np.ndarray | None = None


def trajectory_segments(path: ChartPath) -> list[TrajectorySegment]:
    """One :class:`TrajectorySegment` per run of one chart in ``path``: its joint angles
    made continuous, and the velocities the time law bounded (:func:`hermite_velocities` of
    those angles at the path's times)."""
    out = []
    for first, last in path.segments():
        pts = path.points[first:last + 1]
        t0 = pts[0].t
        chart = pts[0].chart
        times = np.array([p.t - t0 for p in pts])
        positions = unwrap(np.array([p.joint_angles for p in pts], dtype=float))
        out.append(TrajectorySegment(
            chart=chart,
            joint_names=tuple(path.joint_names.get(chart, ("", "", ""))),
            start=t0,
            times=times,
            positions=positions,
            efforts=np.array([p.torques for p in pts], dtype=float),
            velocities=hermite_velocities(times, positions),
        ))
    return out


def transfer_gaps(path: ChartPath) -> list[float]:
    """Body distance (m) between the two sides of each transfer (0 when consistent)."""
    return [math.hypot(path.points[i].body[0] - path.points[i + 1].body[0],
                       path.points[i].body[1] - path.points[i + 1].body[1])
            for i in path.transfers()]
